name: graded-03
kind: graded
description: User 3 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
partial_success: {speech_only: 0.2622, movement_only: 0.2767}
compliance: 1.0
seed: 637063446
noise: 0.1509
persistence: 0.3856
lapse: {distracted: 0.2273, memory_lapse: 0.1447, misjudgment: 0.2325, apathetic: 0.3955}
