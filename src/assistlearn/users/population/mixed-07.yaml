name: mixed-07
kind: mixed
description: User 7 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: medium}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse]
    functioning: [distracted, apathetic]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse]
    functioning: [misjudgment]
  preferred: {speech: other, movement: medium}
- when:
    step: [ask_sugar, add_sugar]
    functioning: [focused, memory_lapse]
  preferred: {speech: suggestive, movement: low}
- when:
    step: [ask_sugar, add_sugar]
    functioning: [distracted, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [ask_sugar, add_sugar]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [ask_milk]
    functioning: [focused, memory_lapse]
  preferred: {speech: assertive, movement: low}
- when:
    step: [ask_milk]
    functioning: [distracted, apathetic]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [ask_milk]
    functioning: [misjudgment]
  preferred: {speech: other, movement: high}
- when:
    step: [add_milk, teabag, pour_water, stir]
    functioning: [focused, memory_lapse]
  preferred: {speech: suggestive, movement: low}
- when:
    step: [add_milk, teabag, pour_water, stir]
    functioning: [distracted, apathetic]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [add_milk, teabag, pour_water, stir]
    functioning: [misjudgment]
  preferred: {speech: assertive, movement: medium}
partial_success: {speech_only: 0.2583, movement_only: 0.58}
drift:
- from_episode: 38
  preferred: {speech: assertive, movement: high}
  overrides:
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse]
      functioning: [distracted, apathetic]
    preferred: {speech: assertive, movement: low}
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse]
      functioning: [misjudgment]
    preferred: {speech: suggestive, movement: low}
  - when:
      step: [ask_sugar, add_sugar]
      functioning: [focused, memory_lapse]
    preferred: {speech: assertive, movement: low}
  - when:
      step: [ask_sugar, add_sugar]
      functioning: [distracted, apathetic]
    preferred: {speech: suggestive, movement: low}
  - when:
      step: [ask_sugar, add_sugar]
      functioning: [misjudgment]
    preferred: {speech: assertive, movement: medium}
  - when:
      step: [ask_milk]
      functioning: [focused, memory_lapse]
    preferred: {speech: assertive, movement: medium}
  - when:
      step: [ask_milk]
      functioning: [distracted, apathetic]
    preferred: {speech: other, movement: medium}
  - when:
      step: [ask_milk]
      functioning: [misjudgment]
    preferred: {speech: other, movement: low}
  - when:
      step: [add_milk, teabag, pour_water, stir]
      functioning: [focused, memory_lapse]
    preferred: {speech: assertive, movement: low}
  - when:
      step: [add_milk, teabag, pour_water, stir]
      functioning: [distracted, apathetic]
    preferred: {speech: other, movement: high}
  - when:
      step: [add_milk, teabag, pour_water, stir]
      functioning: [misjudgment]
    preferred: {speech: assertive, movement: high}
compliance: 1.0
seed: 1115680954
noise: 0.2222
persistence: 0.4156
lapse: {distracted: 0.095, memory_lapse: 0.2202, misjudgment: 0.2746, apathetic: 0.4102}
