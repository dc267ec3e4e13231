name: drifting-09
kind: drifting
description: User 9 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: high}
overrides:
- when:
    functioning: [distracted, memory_lapse]
  preferred: {speech: assertive, movement: low}
- when:
    functioning: [misjudgment]
  preferred: {speech: assertive, movement: medium}
drift:
- from_episode: 63
  preferred: {speech: assertive, movement: low}
  overrides:
  - when:
      functioning: [distracted, memory_lapse]
    preferred: {speech: other, movement: high}
  - when:
      functioning: [misjudgment]
    preferred: {speech: other, movement: medium}
- from_episode: 112
  preferred: {speech: assertive, movement: medium}
  overrides:
  - when:
      functioning: [distracted, memory_lapse]
    preferred: {speech: other, movement: low}
  - when:
      functioning: [misjudgment]
    preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 1020758706
noise: 0.2767
persistence: 0.4783
lapse: {distracted: 0.1203, memory_lapse: 0.3034, misjudgment: 0.1316, apathetic: 0.4447}
