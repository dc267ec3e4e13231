# A long activity (twenty steps) for trying the learners on an activity other than tea-making
# (docs/personalization.md, "Other activities"). No demonstrations: run it with the
# activity's own answer as proposer (compare-learners, personalize --proposer oracle).
name: dressing-long
description: Get dressed, twenty steps.
behaviors:
  - {id: invite, name: Invite to get dressed}
  - {id: instruct, name: Instruct next step}
  - {id: reengage, name: Re-engage}
  - {id: remind, name: Remind}
  - {id: correct, name: Correct}
  - {id: motivate, name: Motivate}
steps:
  - {id: start, behavior: invite, action: get dressed, objects: [clothes]}
  - {id: s01, behavior: instruct, action: put on item 1, objects: [item]}
  - {id: s02, behavior: instruct, action: put on item 2, objects: [item]}
  - {id: s03, behavior: instruct, action: put on item 3, objects: [item]}
  - {id: s04, behavior: instruct, action: put on item 4, objects: [item]}
  - {id: s05, behavior: instruct, action: put on item 5, objects: [item]}
  - {id: s06, behavior: instruct, action: put on item 6, objects: [item]}
  - {id: s07, behavior: instruct, action: put on item 7, objects: [item]}
  - {id: s08, behavior: instruct, action: put on item 8, objects: [item]}
  - {id: s09, behavior: instruct, action: put on item 9, objects: [item]}
  - {id: s10, behavior: instruct, action: put on item 10, objects: [item]}
  - {id: s11, behavior: instruct, action: put on item 11, objects: [item]}
  - {id: s12, behavior: instruct, action: put on item 12, objects: [item]}
  - {id: s13, behavior: instruct, action: put on item 13, objects: [item]}
  - {id: s14, behavior: instruct, action: put on item 14, objects: [item]}
  - {id: s15, behavior: instruct, action: put on item 15, objects: [item]}
  - {id: s16, behavior: instruct, action: put on item 16, objects: [item]}
  - {id: s17, behavior: instruct, action: put on item 17, objects: [item]}
  - {id: s18, behavior: instruct, action: put on item 18, objects: [item]}
  - {id: s19, behavior: instruct, action: put on item 19, objects: [item]}
assistance:
  - when: {functioning: distracted}
    behavior: reengage
  - when: {functioning: memory_lapse}
    behavior: remind
  - when: {functioning: misjudgment}
    behavior: correct
  - when: {functioning: apathetic}
    behavior: motivate
  - when: {functioning: focused}
    behavior: step
start: {step: start, functioning: focused, activity: idle}
