name: mixed-10
kind: mixed
description: User 10 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: low}
overrides:
- when:
    step: [invite, faucet_on]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: assertive, movement: low}
- when:
    step: [fill_kettle, kettle_on]
    functioning: [focused, apathetic]
  preferred: {speech: assertive, movement: high}
- when:
    step: [fill_kettle, kettle_on]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: assertive, movement: medium}
- when:
    step: [converse, ask_sugar, add_sugar, ask_milk, add_milk]
    functioning: [focused, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [converse, ask_sugar, add_sugar, ask_milk, add_milk]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: other, movement: low}
- when:
    step: [teabag, pour_water, stir]
    functioning: [focused, apathetic]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [teabag, pour_water, stir]
    functioning: [distracted, memory_lapse, misjudgment]
  preferred: {speech: assertive, movement: medium}
compliance: 1.0
seed: 872679878
noise: 0.0799
persistence: 0.5338
lapse: {distracted: 0.1378, memory_lapse: 0.1527, misjudgment: 0.3708, apathetic: 0.3387}
