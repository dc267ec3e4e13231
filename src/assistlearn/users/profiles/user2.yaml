# Paper user 2: performs a step correctly given assertive, medium-movement robot behaviors.
name: user2
description: Completes a step when the appropriate behavior is shown with assertive speech and medium movement.
preferred: {speech: assertive, movement: medium}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 2
