name: by-step-03
kind: by-step
description: User 3 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: other, movement: high}
compliance: 1.0
seed: 1639570984
noise: 0.2013
persistence: 0.5758
lapse: {distracted: 0.3806, memory_lapse: 0.2034, misjudgment: 0.4041, apathetic: 0.0119}
