# Paper user 1: performs a step correctly given assertive, high-movement robot behaviors.
name: user1
description: Completes a step when the appropriate behavior is shown with assertive speech and high movement.
preferred: {speech: assertive, movement: high}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 1
