name: graded-07
kind: graded
description: User 7 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
partial_success: {speech_only: 0.6661, movement_only: 0.6613}
compliance: 1.0
seed: 1649736690
noise: 0.1332
persistence: 0.39
lapse: {distracted: 0.3821, memory_lapse: 0.4716, misjudgment: 0.0621, apathetic: 0.0842}
