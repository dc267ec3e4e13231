name: mixed-03
kind: mixed
description: User 3 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse]
    functioning: [memory_lapse, apathetic]
  preferred: {speech: assertive, movement: medium}
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag]
    functioning: [focused, distracted]
  preferred: {speech: other, movement: high}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag]
    functioning: [memory_lapse, apathetic]
  preferred: {speech: suggestive, movement: low}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [pour_water]
    functioning: [focused, distracted]
  preferred: {speech: other, movement: low}
- when:
    step: [pour_water]
    functioning: [memory_lapse, apathetic]
  preferred: {speech: other, movement: medium}
- when:
    step: [pour_water]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [stir]
    functioning: [focused, distracted]
  preferred: {speech: assertive, movement: low}
- when:
    step: [stir]
    functioning: [memory_lapse, apathetic]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [stir]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: low}
compliance: 1.0
seed: 811624966
noise: 0.0955
persistence: 0.6646
lapse: {distracted: 0.3437, memory_lapse: 0.5403, misjudgment: 0.0452, apathetic: 0.0708}
