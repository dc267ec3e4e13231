name: drifting-01
kind: drifting
description: User 1 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    functioning: [distracted, memory_lapse, misjudgment, apathetic]
  preferred: {speech: other, movement: high}
drift:
- from_episode: 31
  preferred: {speech: other, movement: medium}
  overrides:
  - when:
      functioning: [distracted, memory_lapse, misjudgment, apathetic]
    preferred: {speech: assertive, movement: medium}
- from_episode: 98
  preferred: {speech: assertive, movement: high}
  overrides:
  - when:
      functioning: [distracted, memory_lapse, misjudgment, apathetic]
    preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 672868487
noise: 0.0805
persistence: 0.3956
lapse: {distracted: 0.1068, memory_lapse: 0.2037, misjudgment: 0.3099, apathetic: 0.3796}
