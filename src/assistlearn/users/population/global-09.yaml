name: global-09
kind: global
description: User 9 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 1559653948
noise: 0.0905
persistence: 0.3864
lapse: {distracted: 0.4589, memory_lapse: 0.172, misjudgment: 0.1601, apathetic: 0.209}
