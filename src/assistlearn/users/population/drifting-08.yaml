name: drifting-08
kind: drifting
description: User 8 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    functioning: [distracted]
  preferred: {speech: other, movement: low}
drift:
- from_episode: 70
  preferred: {speech: suggestive, movement: low}
  overrides:
  - when:
      functioning: [distracted]
    preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 93365553
noise: 0.2463
persistence: 0.3405
lapse: {distracted: 0.0512, memory_lapse: 0.0416, misjudgment: 0.444, apathetic: 0.4632}
