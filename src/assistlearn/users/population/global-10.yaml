name: global-10
kind: global
description: User 10 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 1074053735
noise: 0.2372
persistence: 0.6789
lapse: {distracted: 0.4706, memory_lapse: 0.3348, misjudgment: 0.0737, apathetic: 0.1209}
