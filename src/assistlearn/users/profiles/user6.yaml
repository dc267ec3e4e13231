# Paper user 6: performs a step correctly given suggestive, low-movement robot behaviors.
name: user6
description: Completes a step when the appropriate behavior is shown with suggestive speech and low movement.
preferred: {speech: suggestive, movement: low}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 6
