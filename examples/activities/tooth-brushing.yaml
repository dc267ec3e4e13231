# A short activity (five steps) for trying the learners on an activity other than tea-making
# (docs/personalization.md, "Other activities"). No demonstrations: run it with the
# activity's own answer as proposer (compare-learners, personalize --proposer oracle).
name: tooth-brushing
description: Brush teeth, five steps.
behaviors:
  - {id: invite, name: Invite to brush teeth}
  - {id: instruct, name: Instruct next step}
  - {id: reengage, name: Re-engage}
  - {id: remind, name: Remind}
  - {id: correct, name: Correct}
  - {id: motivate, name: Motivate}
steps:
  - {id: start, behavior: invite, action: brush your teeth, objects: [brush]}
  - {id: paste, behavior: instruct, action: put paste on the brush, objects: [paste, brush]}
  - {id: brush, behavior: instruct, action: brush your teeth, objects: [brush, teeth]}
  - {id: rinse, behavior: instruct, action: rinse your mouth, objects: [water, cup]}
  - {id: tidy, behavior: instruct, action: put the brush away, objects: [brush, cup]}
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
