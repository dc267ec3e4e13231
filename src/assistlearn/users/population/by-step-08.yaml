name: by-step-08
kind: by-step
description: User 8 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
overrides:
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: other, movement: medium}
compliance: 1.0
seed: 1134367867
noise: 0.1487
persistence: 0.6738
lapse: {distracted: 0.3158, memory_lapse: 0.276, misjudgment: 0.2478, apathetic: 0.1604}
