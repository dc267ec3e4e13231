name: global-02
kind: global
description: User 2 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
compliance: 1.0
seed: 1052200979
noise: 0.2612
persistence: 0.6238
lapse: {distracted: 0.4336, memory_lapse: 0.0052, misjudgment: 0.0977, apathetic: 0.4635}
