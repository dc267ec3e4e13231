name: mixed-04
kind: mixed
description: User 4 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: suggestive, movement: high}
overrides:
- when:
    step: [invite]
    functioning: [distracted, apathetic]
  preferred: {speech: assertive, movement: high}
- when:
    step: [invite]
    functioning: [memory_lapse, misjudgment]
  preferred: {speech: other, movement: medium}
- when:
    step: [faucet_on, fill_kettle, kettle_on, converse]
    functioning: [focused]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [faucet_on, fill_kettle, kettle_on, converse]
    functioning: [distracted, apathetic]
  preferred: {speech: other, movement: low}
- when:
    step: [faucet_on, fill_kettle, kettle_on, converse]
    functioning: [memory_lapse, misjudgment]
  preferred: {speech: assertive, movement: low}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [focused]
  preferred: {speech: other, movement: high}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [distracted, apathetic]
  preferred: {speech: assertive, movement: low}
- when:
    step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [memory_lapse, misjudgment]
  preferred: {speech: other, movement: low}
partial_success: {speech_only: 0.2118, movement_only: 0.51}
drift:
- from_episode: 40
  preferred: {speech: other, movement: medium}
  overrides:
  - when:
      step: [invite]
      functioning: [distracted, apathetic]
    preferred: {speech: suggestive, movement: medium}
  - when:
      step: [invite]
      functioning: [memory_lapse, misjudgment]
    preferred: {speech: assertive, movement: high}
  - when:
      step: [faucet_on, fill_kettle, kettle_on, converse]
      functioning: [focused]
    preferred: {speech: assertive, movement: low}
  - when:
      step: [faucet_on, fill_kettle, kettle_on, converse]
      functioning: [distracted, apathetic]
    preferred: {speech: other, movement: low}
  - when:
      step: [faucet_on, fill_kettle, kettle_on, converse]
      functioning: [memory_lapse, misjudgment]
    preferred: {speech: suggestive, movement: medium}
  - when:
      step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [focused]
    preferred: {speech: other, movement: low}
  - when:
      step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [distracted, apathetic]
    preferred: {speech: other, movement: medium}
  - when:
      step: [ask_sugar, add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [memory_lapse, misjudgment]
    preferred: {speech: suggestive, movement: medium}
compliance: 1.0
seed: 416259774
noise: 0.2853
persistence: 0.4471
lapse: {distracted: 0.2776, memory_lapse: 0.2885, misjudgment: 0.101, apathetic: 0.3329}
