name: by-step-04
kind: by-step
description: User 4 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 530769257
noise: 0.2717
persistence: 0.5132
lapse: {distracted: 0.2206, memory_lapse: 0.2601, misjudgment: 0.0733, apathetic: 0.446}
