name: by-functioning-01
kind: by-functioning
description: User 1 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    functioning: [distracted]
  preferred: {speech: suggestive, movement: low}
- when:
    functioning: [misjudgment]
  preferred: {speech: other, movement: medium}
compliance: 1.0
seed: 580157824
noise: 0.2189
persistence: 0.4281
lapse: {distracted: 0.3322, memory_lapse: 0.3186, misjudgment: 0.2081, apathetic: 0.1411}
