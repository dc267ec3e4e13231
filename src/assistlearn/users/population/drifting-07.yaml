name: drifting-07
kind: drifting
description: User 7 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
drift:
- from_episode: 62
  preferred: {speech: assertive, movement: medium}
compliance: 1.0
seed: 251184721
noise: 0.1686
persistence: 0.667
lapse: {distracted: 0.0701, memory_lapse: 0.3558, misjudgment: 0.5129, apathetic: 0.0612}
