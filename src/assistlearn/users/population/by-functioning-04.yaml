name: by-functioning-04
kind: by-functioning
description: User 4 drawn by assistlearn users generate --kind by-functioning --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    functioning: [distracted, apathetic]
  preferred: {speech: suggestive, movement: high}
- when:
    functioning: [memory_lapse]
  preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 1129406262
noise: 0.1417
persistence: 0.5137
lapse: {distracted: 0.1553, memory_lapse: 0.4109, misjudgment: 0.3157, apathetic: 0.1181}
