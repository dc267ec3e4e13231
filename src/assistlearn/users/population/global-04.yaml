name: global-04
kind: global
description: User 4 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
compliance: 1.0
seed: 665283158
noise: 0.121
persistence: 0.4836
lapse: {distracted: 0.0825, memory_lapse: 0.2264, misjudgment: 0.1063, apathetic: 0.5848}
