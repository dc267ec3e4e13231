name: drifting-03
kind: drifting
description: User 3 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
drift:
- from_episode: 69
  preferred: {speech: suggestive, movement: high}
- from_episode: 122
  preferred: {speech: suggestive, movement: medium}
compliance: 1.0
seed: 1526995036
noise: 0.1405
persistence: 0.633
lapse: {distracted: 0.256, memory_lapse: 0.4257, misjudgment: 0.2569, apathetic: 0.0614}
