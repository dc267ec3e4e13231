name: by-functioning-03
kind: by-functioning
description: User 3 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: high}
overrides:
- when:
    functioning: [distracted, apathetic]
  preferred: {speech: other, movement: medium}
compliance: 1.0
seed: 1872430306
noise: 0.1516
persistence: 0.6869
lapse: {distracted: 0.1212, memory_lapse: 0.5252, misjudgment: 0.0838, apathetic: 0.2698}
