# Paper user 3: performs a step correctly given assertive, low-movement robot behaviors.
name: user3
description: Completes a step when the appropriate behavior is shown with assertive speech and low movement.
preferred: {speech: assertive, movement: low}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 3
