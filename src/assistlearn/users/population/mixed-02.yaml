name: mixed-02
kind: mixed
description: User 2 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: other, movement: high}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse]
    functioning: [misjudgment, apathetic]
  preferred: {speech: suggestive, movement: low}
- when:
    step: [ask_sugar]
    functioning: [focused, distracted, memory_lapse]
  preferred: {speech: suggestive, movement: low}
- when:
    step: [ask_sugar]
    functioning: [misjudgment, apathetic]
  preferred: {speech: assertive, movement: high}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [focused, distracted, memory_lapse]
  preferred: {speech: suggestive, movement: high}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
    functioning: [misjudgment, apathetic]
  preferred: {speech: assertive, movement: high}
partial_success: {speech_only: 0.2688, movement_only: 0.4565}
drift:
- from_episode: 52
  preferred: {speech: suggestive, movement: low}
  overrides:
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse]
      functioning: [misjudgment, apathetic]
    preferred: {speech: assertive, movement: low}
  - when:
      step: [ask_sugar]
      functioning: [focused, distracted, memory_lapse]
    preferred: {speech: other, movement: medium}
  - when:
      step: [ask_sugar]
      functioning: [misjudgment, apathetic]
    preferred: {speech: assertive, movement: medium}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [focused, distracted, memory_lapse]
    preferred: {speech: other, movement: high}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [misjudgment, apathetic]
    preferred: {speech: other, movement: low}
- from_episode: 119
  preferred: {speech: suggestive, movement: medium}
  overrides:
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse]
      functioning: [misjudgment, apathetic]
    preferred: {speech: suggestive, movement: high}
  - when:
      step: [ask_sugar]
      functioning: [focused, distracted, memory_lapse]
    preferred: {speech: other, movement: low}
  - when:
      step: [ask_sugar]
      functioning: [misjudgment, apathetic]
    preferred: {speech: other, movement: high}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [focused, distracted, memory_lapse]
    preferred: {speech: suggestive, movement: high}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag, pour_water, stir]
      functioning: [misjudgment, apathetic]
    preferred: {speech: assertive, movement: low}
compliance: 1.0
seed: 836034056
noise: 0.26
persistence: 0.5703
lapse: {distracted: 0.2997, memory_lapse: 0.3116, misjudgment: 0.226, apathetic: 0.1627}
