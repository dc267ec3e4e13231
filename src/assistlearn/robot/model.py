"""Casper's kinematic model (paper, "The Casper Robot", Figure 3): arms, neck, face.

Casper has two 3-DOF arms (shoulder, elbow pitch, elbow yaw), a 2-DOF neck
(nodding and shaking), an LED face with five expressions and a tablet on its
chest. The joints and their limits are :mod:`assistlearn.casper`'s, the same
ones the simulated study and the retargeting use, so a demonstration is a
command this model can draw.

Robot frame
-----------
Right-handed, meters, origin on the floor under the middle of the torso:
``x`` forward, ``y`` to the robot's left, ``z`` up. The retargeting measures
its angles in the demonstrator's body frame with the same forward (``f``),
left (``l``) and up (``u``).

Forward kinematics (per arm, the inverse of the retargeting within the limits)
------------------------------------------------------------------------------
- upper arm ``r = sin(shoulder) f - cos(shoulder) u``: hanging at 0, forward at
  pi/2, straight up at pi (the shoulder swings only in the sagittal plane);
- the elbow bends towards ``n = cos(shoulder) f + sin(shoulder) u`` (forward for
  a hanging arm, up for a forward one), turned about the upper arm by ``phi``:
  forearm ``b = cos(pitch) r + sin(pitch) (cos(phi) n + sin(phi) l)``;
- the retargeting's elbow yaw is the forearm's angle out of the sagittal plane
  (``asin(b.l)``), so ``sin(phi) = sin(yaw) / sin(pitch)``. That has a solution
  only for ``|sin(yaw)| <= sin(pitch)`` (a straight forearm cannot point
  sideways); beyond it ``phi`` is clamped to +-pi/2, the forearm as far to that
  side as the elbow pitch allows, and with a straight elbow the yaw has no
  effect. Every pose the retargeting produces from a skeleton lies in the
  solvable part, so ``arm_directions(retarget(pose))`` gives the pose's own
  directions back wherever the pose is within the limits.
"""

from __future__ import annotations

import math

import numpy as np

# The joints and limits belong to every stage; the model draws them and names them for its callers.
from ..casper import (
    ARM_JOINT_NAMES,
    ARM_LOWER,
    ARM_UPPER,
    ARMS,
    JOINT_LIMITS,
    NECK_JOINT_NAMES,
    NECK_LOWER,
    NECK_UPPER,
    ROBOT_JOINT_NAMES,
)
from ..states import _Vocabulary

# Dimensions for drawing, meters. The paper gives none; these are a plausible
# build of a table-height assistant (about 1.3 m tall).
UPPER_ARM_M = 0.26
"""Shoulder to elbow."""
FOREARM_M = 0.24
"""Elbow to hand."""
SHOULDER_HALF_WIDTH_M = 0.19
"""Torso's middle to either shoulder (along ``y``)."""
SHOULDER_HEIGHT_M = 0.95
"""Shoulders above the floor."""
HEAD_CENTER_M = np.array([0.0, 0.0, 1.17])
"""Center of the head (a sphere) in the robot frame."""
HEAD_RADIUS_M = 0.12

NOD_DEPTH_RAD = math.radians(17)
NOD_SECONDS = 1.2
SHAKE_WIDTH_RAD = math.radians(17)
SHAKE_SECONDS = 1.6


class Expression(_Vocabulary):
    """Casper's LED facial expressions (mouth and eyebrows; paper, "The Casper Robot")."""

    NEUTRAL = "neutral"
    """Straight mouth, level brows: the resting face."""
    HAPPY = "happy"
    """Smile: praise, or a step well done."""
    SAD = "sad"
    """Frown with brows raised in the middle."""
    SURPRISED = "surprised"
    """Open round mouth, brows high."""
    ANGRY = "angry"
    """Tight frown, brows slanted down to the middle."""


def arm_directions(joints: np.ndarray) -> np.ndarray:
    """Unit upper arm and forearm of both arms in the robot frame (module docstring).

    Parameters
    ----------
    joints
        Arm angles, shape ``(6,)`` or ``(n, 6)``, columns :data:`ARM_JOINT_NAMES`.

    Returns
    -------
    numpy.ndarray
        Shape ``(..., 2, 2, 3)``: ``[..., arm, segment, xyz]`` with arm 0 left,
        1 right and segment 0 the upper arm, 1 the forearm.
    """
    q = _arm_angles(joints)
    sh, pitch, yaw = q[..., 0], q[..., 1], q[..., 2]
    zero = np.zeros_like(sh)
    r = np.stack([np.sin(sh), zero, -np.cos(sh)], axis=-1)
    n = np.stack([np.cos(sh), zero, np.sin(sh)], axis=-1)
    left = np.stack([zero, np.ones_like(sh), zero], axis=-1)
    sin_p = np.sin(pitch)
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_phi = np.where(sin_p > 1e-12, np.clip(np.sin(yaw) / sin_p, -1.0, 1.0), 0.0)
    cos_phi = np.sqrt(1.0 - sin_phi**2)
    fore = np.cos(pitch)[..., None] * r + sin_p[..., None] * (cos_phi[..., None] * n + sin_phi[..., None] * left)
    return np.stack([r, fore], axis=-2)


def shoulder_points() -> np.ndarray:
    """Both shoulders in the robot frame, shape ``(2, 3)``, left first."""
    return np.array([[0.0, side * SHOULDER_HALF_WIDTH_M, SHOULDER_HEIGHT_M] for side in (1.0, -1.0)])


def arm_points(joints: np.ndarray) -> np.ndarray:
    """Forward kinematics: shoulder, elbow and hand of both arms in the robot frame.

    Parameters
    ----------
    joints
        Arm angles, shape ``(6,)`` (one frame) or ``(n, 6)``, radians.

    Returns
    -------
    numpy.ndarray
        Shape ``(..., 2, 3, 3)``: ``[..., arm, point, xyz]``, arm 0 left and 1
        right, point 0 shoulder, 1 elbow, 2 hand; meters.
    """
    d = arm_directions(joints)
    shoulder = np.broadcast_to(shoulder_points(), d.shape[:-2] + (3,))
    elbow = shoulder + UPPER_ARM_M * d[..., 0, :]
    hand = elbow + FOREARM_M * d[..., 1, :]
    return np.stack([shoulder, elbow, hand], axis=-2)


def face_direction(neck: np.ndarray) -> np.ndarray:
    """Where the face points, unit vectors ``(..., 3)``, from neck angles ``(..., 2)``.

    Pitch first (a nod tips ``x`` down towards ``-z``), then yaw about ``z``.
    """
    q = np.asarray(neck, dtype=np.float64)
    pitch, yaw = q[..., 0], q[..., 1]
    return np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)], axis=-1)


def nod_trajectory(rate_hz: float, *, depth: float = NOD_DEPTH_RAD, seconds: float = NOD_SECONDS,
                   count: int = 2) -> np.ndarray:
    """Neck angles ``(n, 2)`` of ``count`` nods down and back, starting and ending level.

    Each nod is one period of ``depth (1 - cos) / 2``, smooth at both ends.
    """
    s = _phase(rate_hz, seconds)
    pitch = depth * (1.0 - np.cos(2 * np.pi * count * s)) / 2.0
    return np.stack([pitch, np.zeros_like(pitch)], axis=1)


def shake_trajectory(rate_hz: float, *, width: float = SHAKE_WIDTH_RAD, seconds: float = SHAKE_SECONDS,
                     count: int = 2) -> np.ndarray:
    """Neck angles ``(n, 2)`` of ``count`` shakes left-right, starting and ending straight.

    Yaw is ``width sin(2 pi count s)`` under a ``sin(pi s)`` envelope, so it starts
    and ends at rest without a jump in speed.
    """
    s = _phase(rate_hz, seconds)
    yaw = width * np.sin(2 * np.pi * count * s) * np.sin(np.pi * s)
    return np.stack([np.zeros_like(yaw), yaw], axis=1)


def _phase(rate_hz: float, seconds: float) -> np.ndarray:
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number, got {rate_hz!r}")
    n = max(2, round(seconds * rate_hz) + 1)
    return np.linspace(0.0, 1.0, n)


def _arm_angles(joints: np.ndarray) -> np.ndarray:
    """``joints`` as ``(..., 2, 3)``: per arm shoulder, elbow pitch, elbow yaw."""
    q = np.asarray(joints, dtype=np.float64)
    if q.shape[-1:] != (len(ARM_JOINT_NAMES),):
        raise ValueError(f"expected arm angles of shape (..., {len(ARM_JOINT_NAMES)}), got {q.shape}")
    return q.reshape(q.shape[:-1] + (len(ARMS), 3))
