name: drifting-04
kind: drifting
description: User 4 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: other, movement: high}
drift:
- from_episode: 39
  preferred: {speech: suggestive, movement: medium}
- from_episode: 102
  preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 267616266
noise: 0.1847
persistence: 0.3818
lapse: {distracted: 0.5737, memory_lapse: 0.2443, misjudgment: 0.1504, apathetic: 0.0316}
