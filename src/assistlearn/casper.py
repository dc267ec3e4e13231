"""Casper's joints and their limits (paper, "The Casper Robot", Figure 3).

Casper has two 3-DOF arms (shoulder, elbow pitch, elbow yaw) and a 2-DOF neck
(nodding and shaking). Every stage that moves an arm works in this joint space:
a demonstration's ``joints`` columns, the simulated study's gestures, the
retargeting of a tracked skeleton, the robot model and its backends. So the
joints live here, below every stage, like the vocabularies of
:mod:`assistlearn.states`: the lowest stage that needs them is the simulated
study, and a simulator imports from the model it simulates, never the other way
round.

Angle conventions (radians): shoulder 0 = arm hanging down, pi/2 = pointing
forward, pi = straight up; elbow pitch 0 = straight, up to 0.9 pi flexed; elbow
yaw 0 = forearm straight ahead, +-pi/2 to either side; ``neck_pitch`` positive
tips the face down, ``neck_yaw`` positive turns it to the robot's left.
"""

from __future__ import annotations

import math

import numpy as np

ARMS = ("left", "right")
ARM_JOINTS = ("shoulder", "elbow_pitch", "elbow_yaw")
"""The joints of one arm."""
ARM_JOINT_NAMES: tuple[str, ...] = tuple(f"{arm}_{joint}" for arm in ARMS for joint in ARM_JOINTS)
"""The six arm joints, in the column order of a demonstration's ``joints``."""
NECK_JOINT_NAMES: tuple[str, ...] = ("neck_pitch", "neck_yaw")
"""The neck: ``neck_pitch`` nods, ``neck_yaw`` shakes."""
ROBOT_JOINT_NAMES: tuple[str, ...] = ARM_JOINT_NAMES + NECK_JOINT_NAMES
"""All eight joints."""

_ARM_LIMITS = {"shoulder": (0.0, math.pi), "elbow_pitch": (0.0, 0.9 * math.pi), "elbow_yaw": (-math.pi / 2, math.pi / 2)}
ARM_JOINT_LIMITS: dict[str, tuple[float, float]] = {
    f"{arm}_{joint}": _ARM_LIMITS[joint] for arm in ARMS for joint in ARM_JOINTS
}
"""The arms' ``{joint name: (lower, upper)}`` limits, radians, in :data:`ARM_JOINT_NAMES` order."""
NECK_JOINT_LIMITS: dict[str, tuple[float, float]] = {
    "neck_pitch": (-math.radians(20), math.radians(25)),
    "neck_yaw": (-math.radians(50), math.radians(50)),
}
"""Neck limits, radians. The paper gives none; these are a human-like range for a
head on a pan-tilt unit, ample for a nod and a shake."""
JOINT_LIMITS: dict[str, tuple[float, float]] = {**ARM_JOINT_LIMITS, **NECK_JOINT_LIMITS}
"""Every joint's ``(lower, upper)`` limit, radians."""

ARM_LOWER = np.array([lo for lo, _ in ARM_JOINT_LIMITS.values()])
ARM_UPPER = np.array([hi for _, hi in ARM_JOINT_LIMITS.values()])
"""The arm limits as arrays, columns :data:`ARM_JOINT_NAMES` (for ``np.clip``)."""
NECK_LOWER = np.array([lo for lo, _ in NECK_JOINT_LIMITS.values()])
NECK_UPPER = np.array([hi for _, hi in NECK_JOINT_LIMITS.values()])
"""The neck limits as arrays, columns :data:`NECK_JOINT_NAMES`."""
