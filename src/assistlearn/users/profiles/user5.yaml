# Paper user 5: performs a step correctly given suggestive, medium-movement robot behaviors.
name: user5
description: Completes a step when the appropriate behavior is shown with suggestive speech and medium movement.
preferred: {speech: suggestive, movement: medium}
compliance: 1.0
# Each user has its own tables: the seed draws the perturbation of the undesirable
# outcomes (noise), so no two users lapse the same way.
noise: 0.2
seed: 5
