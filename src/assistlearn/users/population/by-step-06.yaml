name: by-step-06
kind: by-step
description: User 6 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
overrides:
- when:
    step: [fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk]
  preferred: {speech: assertive, movement: medium}
- when:
    step: [add_milk, teabag]
  preferred: {speech: other, movement: low}
- when:
    step: [pour_water, stir]
  preferred: {speech: assertive, movement: high}
compliance: 1.0
seed: 411459822
noise: 0.2406
persistence: 0.6624
lapse: {distracted: 0.345, memory_lapse: 0.3129, misjudgment: 0.2012, apathetic: 0.1409}
