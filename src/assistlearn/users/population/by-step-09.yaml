name: by-step-09
kind: by-step
description: User 9 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    step: [fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 2075117016
noise: 0.2407
persistence: 0.5041
lapse: {distracted: 0.016, memory_lapse: 0.6556, misjudgment: 0.0754, apathetic: 0.253}
