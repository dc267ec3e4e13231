name: by-functioning-08
kind: by-functioning
description: User 8 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
overrides:
- when:
    functioning: [distracted, memory_lapse]
  preferred: {speech: other, movement: low}
compliance: 1.0
seed: 72720039
noise: 0.1675
persistence: 0.5126
lapse: {distracted: 0.2483, memory_lapse: 0.2137, misjudgment: 0.351, apathetic: 0.187}
