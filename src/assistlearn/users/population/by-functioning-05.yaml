name: by-functioning-05
kind: by-functioning
description: User 5 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: other, movement: high}
overrides:
- when:
    functioning: [apathetic]
  preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 840440646
noise: 0.1125
persistence: 0.6364
lapse: {distracted: 0.1005, memory_lapse: 0.1933, misjudgment: 0.4513, apathetic: 0.2549}
