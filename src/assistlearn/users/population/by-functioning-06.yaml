name: by-functioning-06
kind: by-functioning
description: User 6 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    functioning: [distracted, misjudgment]
  preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 729485040
noise: 0.1433
persistence: 0.638
lapse: {distracted: 0.3112, memory_lapse: 0.0852, misjudgment: 0.4753, apathetic: 0.1283}
