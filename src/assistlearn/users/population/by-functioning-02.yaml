name: by-functioning-02
kind: by-functioning
description: User 2 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
overrides:
- when:
    functioning: [memory_lapse, misjudgment]
  preferred: {speech: suggestive, movement: low}
- when:
    functioning: [apathetic]
  preferred: {speech: other, movement: low}
compliance: 1.0
seed: 1924978803
noise: 0.1993
persistence: 0.3444
lapse: {distracted: 0.1245, memory_lapse: 0.2828, misjudgment: 0.4448, apathetic: 0.1479}
