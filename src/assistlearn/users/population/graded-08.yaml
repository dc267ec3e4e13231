name: graded-08
kind: graded
description: User 8 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: high}
partial_success: {speech_only: 0.643, movement_only: 0.2431}
compliance: 1.0
seed: 1280600258
noise: 0.1676
persistence: 0.4394
lapse: {distracted: 0.0852, memory_lapse: 0.3016, misjudgment: 0.2774, apathetic: 0.3358}
