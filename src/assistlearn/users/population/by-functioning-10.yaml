name: by-functioning-10
kind: by-functioning
description: User 10 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: medium}
overrides:
- when:
    functioning: [distracted, apathetic]
  preferred: {speech: assertive, movement: medium}
- when:
    functioning: [memory_lapse]
  preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 1102498855
noise: 0.2371
persistence: 0.3089
lapse: {distracted: 0.2966, memory_lapse: 0.1546, misjudgment: 0.1132, apathetic: 0.4356}
