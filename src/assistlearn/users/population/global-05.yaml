name: global-05
kind: global
description: User 5 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 782067846
noise: 0.1896
persistence: 0.3007
lapse: {distracted: 0.226, memory_lapse: 0.3158, misjudgment: 0.1687, apathetic: 0.2895}
