name: mixed-08
kind: mixed
description: User 8 drawn by assistlearn users generate --kind mixed --seed 2026 --activity tea-making
preferred: {speech: assertive, movement: low}
overrides:
- when:
    step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar]
    functioning: [misjudgment]
  preferred: {speech: suggestive, movement: medium}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag]
    functioning: [focused, distracted, memory_lapse, apathetic]
  preferred: {speech: other, movement: high}
- when:
    step: [add_sugar, ask_milk, add_milk, teabag]
    functioning: [misjudgment]
  preferred: {speech: assertive, movement: high}
- when:
    step: [pour_water, stir]
    functioning: [focused, distracted, memory_lapse, apathetic]
  preferred: {speech: other, movement: medium}
- when:
    step: [pour_water, stir]
    functioning: [misjudgment]
  preferred: {speech: assertive, movement: high}
partial_success: {speech_only: 0.6841, movement_only: 0.4307}
drift:
- from_episode: 64
  preferred: {speech: suggestive, movement: low}
  overrides:
  - when:
      step: [invite, faucet_on, fill_kettle, kettle_on, converse, ask_sugar]
      functioning: [misjudgment]
    preferred: {speech: other, movement: low}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag]
      functioning: [focused, distracted, memory_lapse, apathetic]
    preferred: {speech: other, movement: high}
  - when:
      step: [add_sugar, ask_milk, add_milk, teabag]
      functioning: [misjudgment]
    preferred: {speech: suggestive, movement: low}
  - when:
      step: [pour_water, stir]
      functioning: [focused, distracted, memory_lapse, apathetic]
    preferred: {speech: suggestive, movement: medium}
  - when:
      step: [pour_water, stir]
      functioning: [misjudgment]
    preferred: {speech: suggestive, movement: high}
compliance: 1.0
seed: 465952768
noise: 0.1011
persistence: 0.5976
lapse: {distracted: 0.4338, memory_lapse: 0.2275, misjudgment: 0.1886, apathetic: 0.1501}
