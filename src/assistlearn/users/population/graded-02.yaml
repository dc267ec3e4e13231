name: graded-02
kind: graded
description: User 2 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
partial_success: {speech_only: 0.4486, movement_only: 0.3972}
compliance: 1.0
seed: 545996469
noise: 0.2137
persistence: 0.521
lapse: {distracted: 0.4295, memory_lapse: 0.0439, misjudgment: 0.2232, apathetic: 0.3034}
