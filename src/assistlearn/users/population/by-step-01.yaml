name: by-step-01
kind: by-step
description: User 1 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    step: [add_milk, teabag, pour_water]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [stir]
  preferred: {speech: suggestive, movement: medium}
compliance: 1.0
seed: 1134440515
noise: 0.0884
persistence: 0.426
lapse: {distracted: 0.5213, memory_lapse: 0.026, misjudgment: 0.1051, apathetic: 0.3476}
