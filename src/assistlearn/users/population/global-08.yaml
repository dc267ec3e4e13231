name: global-08
kind: global
description: User 8 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 2123276116
noise: 0.0922
persistence: 0.5386
lapse: {distracted: 0.3614, memory_lapse: 0.3576, misjudgment: 0.0718, apathetic: 0.2092}
