# Paper user 4: performs a step correctly given suggestive, high-movement robot behaviors.
name: user4
description: Completes a step when the appropriate behavior is shown with suggestive speech and high movement.
preferred: {speech: suggestive, movement: high}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 4
