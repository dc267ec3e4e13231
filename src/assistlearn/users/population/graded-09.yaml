name: graded-09
kind: graded
description: User 9 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
partial_success: {speech_only: 0.3538, movement_only: 0.2801}
compliance: 1.0
seed: 507114299
noise: 0.1169
persistence: 0.6277
lapse: {distracted: 0.4626, memory_lapse: 0.2555, misjudgment: 0.1288, apathetic: 0.1531}
