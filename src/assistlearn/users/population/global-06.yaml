name: global-06
kind: global
description: User 6 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
compliance: 1.0
seed: 2144561651
noise: 0.0735
persistence: 0.5309
lapse: {distracted: 0.287, memory_lapse: 0.0672, misjudgment: 0.4935, apathetic: 0.1523}
