name: graded-04
kind: graded
description: User 4 drawn by assistlearn users generate --kind graded --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: medium}
partial_success: {speech_only: 0.3774, movement_only: 0.5916}
compliance: 1.0
seed: 1719718097
noise: 0.1409
persistence: 0.3757
lapse: {distracted: 0.4445, memory_lapse: 0.078, misjudgment: 0.0891, apathetic: 0.3884}
