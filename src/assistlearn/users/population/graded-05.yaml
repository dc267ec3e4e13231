name: graded-05
kind: graded
description: User 5 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
partial_success: {speech_only: 0.27, movement_only: 0.2369}
compliance: 1.0
seed: 1605500781
noise: 0.09
persistence: 0.3452
lapse: {distracted: 0.4867, memory_lapse: 0.1231, misjudgment: 0.3051, apathetic: 0.0851}
