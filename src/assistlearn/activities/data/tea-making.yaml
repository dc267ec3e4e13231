# The assistive tea-making activity of the paper (Table 1, Table 3).
name: tea-making
description: >
  Assist a person living with dementia in making a cup of tea: twelve steps from the
  invitation to stirring the cup, with optional sugar and milk.

# The behavior classes the robot learns (Table 3). Table 1's demonstrated behaviors
# 2-4, 7 and 9-12 are grouped as "instruct next step"; 14-15 as "motivate"; 16-17 as
# "correct". "Remind the user of a step" is in Table 3 but not in Table 1.
# `phrases` are the simulated caregivers' words for a behavior, by speech label, where
# tea-making's differ from the built-in templates (which name nothing of tea); the
# placeholders are filled from the scenario's step (docs/activities.md).
behaviors:
  - id: invite
    name: Invite to tea
    phrases:
      other:
        - "Hello {name}, how are you today? It is a good time to {action}."
        - "Are you in the mood to {action}?"
        - "It is time to {action}."
        - "How do you feel about {acting}?"
        - "Good morning, {name}. Are you thirsty?"
  - id: instruct_next_step
    name: Instruct next step
  - id: ask_sugar
    name: Ask if the user wants sugar
    phrases:                     # as for milk: what goes into the tea
      assertive:
        - "Tell me whether you take {object}."
        - "Let me know about the {object}."
        - "Choose now, {object} or no {object}."
        - "Tell me, {object} or no {object}?"
      suggestive:
        - "Would you like to add some {object}?"
        - "Maybe you would like some {object}?"
        - "If you like, we can add {object}."
        - "Do you want to try some {object}?"
        - "Can you tell me if you want {object}?"
        - "How about some {object}?"
      other:
        - "Would you like some {object}?"
        - "Do you take {object}?"
        - "Do you want {object}?"
        - "Do you usually have {object}?"
        - "Some {object}?"
        - "And the {object}, yes or no?"
        - "Are you a {object} person?"
  - id: ask_milk
    name: Ask if the user wants milk
    phrases:                     # as for sugar
      assertive:
        - "Tell me whether you take {object}."
        - "Let me know about the {object}."
        - "Choose now, {object} or no {object}."
        - "Tell me, {object} or no {object}?"
      suggestive:
        - "Would you like to add some {object}?"
        - "Maybe you would like some {object}?"
        - "If you like, we can add {object}."
        - "Do you want to try some {object}?"
        - "Can you tell me if you want {object}?"
        - "How about some {object}?"
      other:
        - "Would you like some {object}?"
        - "Do you take {object}?"
        - "Do you want {object}?"
        - "Do you usually have {object}?"
        - "Some {object}?"
        - "And the {object}, yes or no?"
        - "Are you a {object} person?"
  - id: social_conversation
    name: Make social conversation
    phrases:                     # while the water boils
      assertive:
        - "Tell me about your day."
        - "Tell me about your family."
        - "Tell me how you are feeling today."
        - "Sit back and relax while we wait."
        - "Talk to me while we wait."
        - "Tell me about the {object}."
      suggestive:
        - "Can you tell me about your day?"
        - "Maybe you could tell me about your family?"
        - "Would you like to chat while we wait?"
        - "Let's {action}."
        - "How about we chat for a bit?"
        - "If you like, tell me about your day."
  - id: motivate
    name: Motivate the user to make tea
    phrases:
      assertive:
        - "Keep going, you are almost done."
        - "Don't give up now."
        - "Come on, {action}."
        - "Stay with me, we are almost finished."
        - "Think how nice it will be when it is ready."
        - "Just {action} and we are almost done."
  - id: reengage
    name: Re-engage a disengaged user
  - id: remind
    name: Remind the user of a step
  - id: correct
    name: Correct a user

# The robot activity states s_r, in order. `behavior` is what a caregiver shows when
# the user is focused at this step; `action` and `objects` describe the step for
# speech (utterances, recognition vocabulary).
steps:
  - id: invite
    behavior: invite
    action: make a cup of tea
    objects: [tea, kitchen]
  - id: faucet_on
    behavior: instruct_next_step
    action: turn the faucet on
    objects: [faucet, tap, water]
  - id: fill_kettle
    behavior: instruct_next_step
    action: fill the kettle with water
    objects: [kettle, water]
  - id: kettle_on
    behavior: instruct_next_step
    action: turn the kettle on
    objects: [kettle, switch]
  - id: converse
    behavior: social_conversation
    action: chat while the water boils
    objects: [day, weather, family]
  - id: ask_sugar
    behavior: ask_sugar
    action: decide on sugar
    objects: [sugar]
  - id: add_sugar
    behavior: instruct_next_step
    action: add sugar to the cup
    objects: [sugar, spoon, cup]
    optional: true
  - id: ask_milk
    behavior: ask_milk
    action: decide on milk
    objects: [milk]
  - id: add_milk
    behavior: instruct_next_step
    action: add milk to the cup
    objects: [milk, cup, fridge]
    optional: true
  - id: teabag
    behavior: instruct_next_step
    action: put a teabag in the cup
    objects: [teabag, box, cup]
  - id: pour_water
    behavior: instruct_next_step
    action: pour the boiling water into the cup
    objects: [kettle, water, cup]
  - id: stir
    behavior: instruct_next_step
    action: stir the tea
    objects: [spoon, cup]

# Which behavior is appropriate in which state: the first rule whose `when` matches
# wins. `behavior: step` means the current step's own behavior. Rules may name the
# step and the functioning state (the user model's T_fnc does not see the activity
# state). This is the ground truth of the simulated user and of the simulated
# demonstrators; the learner never reads it.
assistance:
  - when: {functioning: distracted}
    behavior: reengage
  - when: {functioning: memory_lapse}
    behavior: remind
  - when: {functioning: misjudgment}
    behavior: correct
  - when: {functioning: apathetic}
    behavior: motivate
  - when: {functioning: focused}
    behavior: step

# Where an episode starts.
start: {step: invite, functioning: focused, activity: idle}

# The behaviors caregivers demonstrate (Table 1, plus Table 3's "remind"), each in the
# scenarios it is meant for. A list means "any of these" (a demonstrator gets one).
demonstrations:
  - {number: 1, text: Invite the senior to make tea., behavior: invite,
     scenario: {step: invite, functioning: focused, activity: idle}}
  - {number: 2, text: Instruct the senior to turn the faucet on., behavior: instruct_next_step,
     scenario: {step: faucet_on, functioning: focused, activity: completed}}
  - {number: 3, text: Instruct the senior to fill the kettle., behavior: instruct_next_step,
     scenario: {step: fill_kettle, functioning: focused, activity: completed}}
  - {number: 4, text: Instruct the senior to turn the kettle on., behavior: instruct_next_step,
     scenario: {step: kettle_on, functioning: focused, activity: completed}}
  - {number: 5, text: Converse socially with the senior., behavior: social_conversation,
     scenario: {step: converse, functioning: focused, activity: completed}}
  - {number: 6, text: Ask if the senior would like sugar in their tea., behavior: ask_sugar,
     scenario: {step: ask_sugar, functioning: focused, activity: completed}}
  - {number: 7, text: Instruct the senior to add sugar to their tea., behavior: instruct_next_step,
     scenario: {step: add_sugar, functioning: focused, activity: completed}}
  - {number: 8, text: Ask if the senior would like milk in their tea., behavior: ask_milk,
     scenario: {step: ask_milk, functioning: focused, activity: completed}}
  - {number: 9, text: Instruct the senior to add milk to their tea., behavior: instruct_next_step,
     scenario: {step: add_milk, functioning: focused, activity: completed}}
  - {number: 10, text: Instruct the senior to put a teabag in their cup., behavior: instruct_next_step,
     scenario: {step: teabag, functioning: focused, activity: completed}}
  - {number: 11, text: Instruct the senior to add boiling water to the cup., behavior: instruct_next_step,
     scenario: {step: pour_water, functioning: focused, activity: completed}}
  - {number: 12, text: Instruct the senior to stir the contents of their cup., behavior: instruct_next_step,
     scenario: {step: stir, functioning: focused, activity: completed}}
  - {number: 13, text: Re-engage a senior who is distracted., behavior: reengage,
     scenario: {step: any, functioning: distracted, activity: [idle, completed]}}
  - {number: 14, text: Motivate a senior to finish making tea if they want to end the activity., behavior: motivate,
     scenario: {step: any, functioning: apathetic, activity: declining}}
  - {number: 15, text: Motivate a senior who no longer wants to make tea and did not respond the first time., behavior: motivate,
     scenario: {step: any, functioning: apathetic, activity: [declining, idle]}}
  - {number: 16, text: Correct a senior who is putting a teabag in the kettle., behavior: correct,
     scenario: {step: [fill_kettle, kettle_on, teabag], functioning: misjudgment, activity: incorrect}}
  - {number: 17, text: Correct a senior who is putting a second teabag in their cup., behavior: correct,
     scenario: {step: [teabag, pour_water], functioning: misjudgment, activity: repeating}}
  - {number: 18, text: Remind the senior of the step they forgot., behavior: remind,
     scenario: {step: any, functioning: memory_lapse, activity: [idle, repeating]}}
