name: drifting-06
kind: drifting
description: User 6 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    functioning: [memory_lapse]
  preferred: {speech: suggestive, movement: medium}
- when:
    functioning: [misjudgment, apathetic]
  preferred: {speech: other, movement: low}
drift:
- from_episode: 32
  preferred: {speech: other, movement: medium}
  overrides:
  - when:
      functioning: [memory_lapse]
    preferred: {speech: assertive, movement: high}
  - when:
      functioning: [misjudgment, apathetic]
    preferred: {speech: suggestive, movement: medium}
- from_episode: 95
  preferred: {speech: suggestive, movement: low}
  overrides:
  - when:
      functioning: [memory_lapse]
    preferred: {speech: other, movement: medium}
  - when:
      functioning: [misjudgment, apathetic]
    preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 1094080082
noise: 0.2599
persistence: 0.3766
lapse: {distracted: 0.0996, memory_lapse: 0.2452, misjudgment: 0.2474, apathetic: 0.4078}
