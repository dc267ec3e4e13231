name: by-functioning-09
kind: by-functioning
description: User 9 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: medium}
overrides:
- when:
    functioning: [distracted, memory_lapse]
  preferred: {speech: assertive, movement: high}
- when:
    functioning: [misjudgment]
  preferred: {speech: assertive, movement: medium}
compliance: 1.0
seed: 143959510
noise: 0.0646
persistence: 0.3075
lapse: {distracted: 0.316, memory_lapse: 0.0289, misjudgment: 0.2284, apathetic: 0.4267}
