name: global-01
kind: global
description: User 1 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 1378781959
noise: 0.137
persistence: 0.6008
lapse: {distracted: 0.2117, memory_lapse: 0.1639, misjudgment: 0.1195, apathetic: 0.5049}
