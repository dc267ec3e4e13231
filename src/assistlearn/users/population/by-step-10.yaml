name: by-step-10
kind: by-step
description: User 10 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    step: [ask_sugar, add_sugar]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [ask_milk, add_milk]
  preferred: {speech: assertive, movement: medium}
- when:
    step: [teabag, pour_water, stir]
  preferred: {speech: other, movement: medium}
compliance: 1.0
seed: 469409453
noise: 0.1967
persistence: 0.6529
lapse: {distracted: 0.0279, memory_lapse: 0.1752, misjudgment: 0.4441, apathetic: 0.3528}
