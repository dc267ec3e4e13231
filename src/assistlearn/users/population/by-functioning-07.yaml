name: by-functioning-07
kind: by-functioning
description: User 7 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    functioning: [memory_lapse]
  preferred: {speech: assertive, movement: high}
compliance: 1.0
seed: 1743112150
noise: 0.0652
persistence: 0.3717
lapse: {distracted: 0.1101, memory_lapse: 0.0405, misjudgment: 0.5548, apathetic: 0.2946}
