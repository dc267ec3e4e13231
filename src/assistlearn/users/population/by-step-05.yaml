name: by-step-05
kind: by-step
description: User 5 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    step: [faucet_on]
  preferred: {speech: other, movement: high}
- when:
    step: [fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: other, movement: medium}
compliance: 1.0
seed: 1826032512
noise: 0.2782
persistence: 0.5978
lapse: {distracted: 0.1479, memory_lapse: 0.1991, misjudgment: 0.3646, apathetic: 0.2884}
