name: mixed-05
kind: mixed
description: User 5 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: high}
overrides:
- when:
    step: [invite]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [faucet_on, fill_kettle, kettle_on, converse, ask_sugar]
    functioning: [focused, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [faucet_on, fill_kettle, kettle_on, converse, ask_sugar]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [focused, apathetic]
  preferred: {speech: other, movement: medium}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: suggestive, movement: low}
partial_success: {speech_only: 0.3549, movement_only: 0.6929}
compliance: 1.0
seed: 1226587960
noise: 0.0828
persistence: 0.3469
lapse: {distracted: 0.209, memory_lapse: 0.0191, misjudgment: 0.1832, apathetic: 0.5887}
