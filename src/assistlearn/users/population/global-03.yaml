name: global-03
kind: global
description: User 3 drawn by assistlearn users generate --kind global --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 1889876226
noise: 0.1937
persistence: 0.4415
lapse: {distracted: 0.5948, memory_lapse: 0.0298, misjudgment: 0.1956, apathetic: 0.1798}
