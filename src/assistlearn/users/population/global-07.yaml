name: global-07
kind: global
description: User 7 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 549192857
noise: 0.1801
persistence: 0.6495
lapse: {distracted: 0.5812, memory_lapse: 0.2597, misjudgment: 0.1047, apathetic: 0.0544}
