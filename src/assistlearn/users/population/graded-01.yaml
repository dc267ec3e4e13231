name: graded-01
kind: graded
description: User 1 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
partial_success: {speech_only: 0.509, movement_only: 0.3128}
compliance: 1.0
seed: 1263809566
noise: 0.2467
persistence: 0.4472
lapse: {distracted: 0.1622, memory_lapse: 0.189, misjudgment: 0.3359, apathetic: 0.3129}
