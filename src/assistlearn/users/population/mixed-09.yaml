name: mixed-09
kind: mixed
description: User 9 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk]
    functioning: [distracted]
  preferred: {speech: assertive, movement: medium}
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar, add_sugar, ask_milk, add_milk]
    functioning: [misjudgment, apathetic]
  preferred: {speech: other, movement: low}
- when:
    step: [teabag, pour_water]
    functioning: [focused, memory_lapse]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [teabag, pour_water]
    functioning: [distracted]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [teabag, pour_water]
    functioning: [misjudgment, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [stir]
    functioning: [focused, memory_lapse]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [stir]
    functioning: [distracted]
  preferred: {speech: other, movement: medium}
- when:
    step: [stir]
    functioning: [misjudgment, apathetic]
  preferred: {speech: other, movement: low}
partial_success: {speech_only: 0.4172, movement_only: 0.4425}
compliance: 1.0
seed: 1479759480
noise: 0.1934
persistence: 0.6006
lapse: {distracted: 0.0921, memory_lapse: 0.2988, misjudgment: 0.3069, apathetic: 0.3022}
