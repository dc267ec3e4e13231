name: by-step-02
kind: by-step
description: User 2 drawn by assistlearn users generate --kind by-step --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    step: [converse, ask_sugar]
  preferred: {speech: assertive, movement: high}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
  preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 1268466858
noise: 0.1654
persistence: 0.6379
lapse: {distracted: 0.2494, memory_lapse: 0.1772, misjudgment: 0.5409, apathetic: 0.0325}
