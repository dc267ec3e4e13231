name: graded-10
kind: graded
description: User 10 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
partial_success: {speech_only: 0.5012, movement_only: 0.3486}
compliance: 1.0
seed: 633315370
noise: 0.0561
persistence: 0.5886
lapse: {distracted: 0.2686, memory_lapse: 0.0854, misjudgment: 0.2898, apathetic: 0.3562}
