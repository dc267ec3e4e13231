name: graded-06
kind: graded
description: User 6 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
partial_success: {speech_only: 0.6188, movement_only: 0.6966}
compliance: 1.0
seed: 1913210752
noise: 0.2973
persistence: 0.516
lapse: {distracted: 0.1979, memory_lapse: 0.1309, misjudgment: 0.3564, apathetic: 0.3148}
