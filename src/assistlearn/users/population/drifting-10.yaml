name: drifting-10
kind: drifting
description: User 10 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: other, movement: high}
overrides:
- when:
    functioning: [distracted, apathetic]
  preferred: {speech: assertive, movement: medium}
drift:
- from_episode: 53
  preferred: {speech: suggestive, movement: high}
  overrides:
  - when:
      functioning: [distracted, apathetic]
    preferred: {speech: other, movement: medium}
- from_episode: 102
  preferred: {speech: other, movement: high}
  overrides:
  - when:
      functioning: [distracted, apathetic]
    preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 673320123
noise: 0.0532
persistence: 0.6973
lapse: {distracted: 0.2758, memory_lapse: 0.2067, misjudgment: 0.1191, apathetic: 0.3984}
