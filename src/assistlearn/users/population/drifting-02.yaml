name: drifting-02
kind: drifting
description: User 2 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: high}
overrides:
- when:
    functioning: [misjudgment, apathetic]
  preferred: {speech: other, movement: medium}
drift:
- from_episode: 42
  preferred: {speech: assertive, movement: high}
  overrides:
  - when:
      functioning: [misjudgment, apathetic]
    preferred: {speech: assertive, movement: medium}
- from_episode: 97
  preferred: {speech: other, movement: medium}
  overrides:
  - when:
      functioning: [misjudgment, apathetic]
    preferred: {speech: suggestive, movement: medium}
compliance: 1.0
seed: 304590143
noise: 0.1994
persistence: 0.4899
lapse: {distracted: 0.2265, memory_lapse: 0.1845, misjudgment: 0.1759, apathetic: 0.4131}
