name: mixed-06
kind: mixed
description: User 6 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk, teabag]
    functioning: [memory_lapse]
  preferred: {speech: assertive, movement: high}
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk, teabag]
    functioning: [apathetic]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [pour_water, stir]
    functioning: [focused, distracted, misjudgment]
  preferred: {speech: other, movement: low}
- when:
    step: [pour_water, stir]
    functioning: [memory_lapse]
  preferred: {speech: assertive, movement: high}
- when:
    step: [pour_water, stir]
    functioning: [apathetic]
  preferred: {speech: other, movement: high}
partial_success: {speech_only: 0.4062, movement_only: 0.6578}
compliance: 1.0
seed: 1513506854
noise: 0.2864
persistence: 0.3617
lapse: {distracted: 0.3989, memory_lapse: 0.0802, misjudgment: 0.1342, apathetic: 0.3867}
