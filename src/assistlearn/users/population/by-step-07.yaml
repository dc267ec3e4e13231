name: by-step-07
kind: by-step
description: User 7 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
overrides:
- when:
    step: [kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water]
  preferred: {speech: assertive, movement: high}
- when:
    step: [stir]
  preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 1178303013
noise: 0.1341
persistence: 0.6028
lapse: {distracted: 0.4829, memory_lapse: 0.1575, misjudgment: 0.2126, apathetic: 0.147}
