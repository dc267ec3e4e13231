name: drifting-05
kind: drifting
description: User 5 drawn by assistlearn users generate --kind drifting --seed 2026 --activity tea-making
preferred: {speech: other, movement: low}
overrides:
- when:
    functioning: [memory_lapse]
  preferred: {speech: other, movement: medium}
- when:
    functioning: [misjudgment, apathetic]
  preferred: {speech: assertive, movement: high}
drift:
- from_episode: 35
  preferred: {speech: other, movement: high}
  overrides:
  - when:
      functioning: [memory_lapse]
    preferred: {speech: suggestive, movement: medium}
  - when:
      functioning: [misjudgment, apathetic]
    preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 1672812563
noise: 0.2078
persistence: 0.4737
lapse: {distracted: 0.369, memory_lapse: 0.0458, misjudgment: 0.3203, apathetic: 0.2649}
