name: mixed-01
kind: mixed
description: User 1 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk]
    functioning: [distracted, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [add_milk, teabag, pour_water, stir]
    functioning: [focused, memory_lapse, misjudgment]
  preferred: {speech: other, movement: low}
- when:
    step: [add_milk, teabag, pour_water, stir]
    functioning: [distracted, apathetic]
  preferred: {speech: suggestive, movement: low}
partial_success: {speech_only: 0.6818, movement_only: 0.3196}
drift:
- from_episode: 70
  preferred: {speech: assertive, movement: medium}
  overrides:
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk]
      functioning: [distracted, apathetic]
    preferred: {speech: suggestive, movement: low}
  - when:
      step: [add_milk, teabag, pour_water, stir]
      functioning: [focused, memory_lapse, misjudgment]
    preferred: {speech: other, movement: high}
  - when:
      step: [add_milk, teabag, pour_water, stir]
      functioning: [distracted, apathetic]
    preferred: {speech: assertive, movement: high}
compliance: 1.0
seed: 2078936954
noise: 0.0832
persistence: 0.5854
lapse: {distracted: 0.5074, memory_lapse: 0.2945, misjudgment: 0.119, apathetic: 0.0791}
