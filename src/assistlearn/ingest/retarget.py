"""Skeleton joint positions to Casper's arm joint angles (paper, "Robot Gestures", Eqs 8-12).

Also the result of :func:`assistlearn.ingest.skeleton.ingest_skeleton`,
:class:`RetargetResult`, with its tracking report.

Frames and axes
---------------
*Sensor frame* (the input, OpenNI/NiTE real-world coordinates, meters): x to the
sensor's right, y up, z away from the sensor. The demonstrator faces the sensor,
so their left is +x, their front is -z (an arm pointing at the sensor points
along -z) and up is +y. (This frame is left-handed; nothing below uses a cross
product's direction, only its length, so handedness never enters.)

*Body frame* (where the angles are measured; the paper's "torso's reference
frame"): up ``u`` is the sensor's +y (gravity; the sensor is assumed level);
left ``l`` is the horizontal direction from the right to the left shoulder;
forward ``f`` is the horizontal direction at right angles to ``l`` that points
at the sensor when the demonstrator faces it, ``(l_z, 0, -l_x)`` in sensor
coordinates. So a demonstrator standing at an angle to the sensor is measured
from their own front. With ``heading="sensor"`` the shoulders are not used:
``l = +x``, ``f = -z``. Only differences of joint positions enter, so where the
torso is cancels out (the torso joint is accepted but not needed), and so do
the segment lengths and the units (but for :data:`MIN_LENGTH_M`).

*Robot frame*: Casper's torso, with the same forward, left and up as the
demonstrator's body. The paper's fixed frame ``(x0, y0, z0)`` is read as
``y0 = l`` (left) and ``z0 = -u`` (down), so ``x0`` points backward
(right-handed). With that reading Eqs 10 and 12 as printed put the zeros where
:mod:`assistlearn.demonstrations.gestures` has them.

Angles, per arm (radians; upper arm ``a = E - S``, forearm ``b = W - E``; the
paper's ``SE = S - E`` and ``EW = E - W`` point the other way, which changes no
angle between them)
- ``shoulder`` (Eqs 8, 10): ``atan2(a.f, -a.u)``, the upper arm's angle from
  hanging down, in the sagittal plane: 0 hanging, pi/2 forward, pi straight up.
- ``elbow_pitch`` (Eq 11): the angle between the robot's upper arm
  ``r = sin(shoulder) f - cos(shoulder) u`` and the forearm: 0 straight, pi/2 a
  right angle (item 3 below for a forearm bent backward).
- ``elbow_yaw`` (Eq 12): ``asin(b.l / |b|)``: 0 with the forearm in the sagittal
  plane (e.g. straight ahead), +pi/2 pointing to the left, -pi/2 to the right,
  for both arms (left is the robot's left).

Where this departs from the printed equations, and why
1. Eq 8 zeroes the *z* component of ``SE``. Here the *lateral* component
   (along ``l``, the sensor's x for a demonstrator facing it) is zeroed. Casper's
   shoulder is one joint swinging the arm forward and up, so the upper arm's
   component it cannot reproduce is the one along its axis, the lateral one.
   Zeroing the sensor's z (depth) would measure a sideways raise and read a
   forward arm as 0; zeroing the vertical would make Eq 10 constant.
2. Eq 10's ``acos`` cannot tell a forward from a backward raise. The signed
   angle ``atan2`` is taken in [-pi/2, 3pi/2) and clamped to the limits, so an
   arm raised backward clamps to 0 (down) and an arm up and a little behind
   clamps to pi (up). An upper arm pointing straight sideways has no sagittal
   component (length below 1e-6 of the arm's): it is horizontal, so the shoulder
   is pi/2.
3. Eq 11 measures the forearm from the robot's upper arm *after* the shoulder is
   clamped (the same as the projected ``SE`` while within the limits), so the
   angle is the one the robot must bend to point its forearm that way. An elbow
   cannot bend backward: the forearm's part against the bending direction
   ``n = cos(shoulder) f + sin(shoulder) u`` (forward for a hanging arm, up for
   a forward one) counts as straightening the elbow, as a clamp would, so an
   arm stretched out behind the back becomes a straight arm hanging down, not a
   forearm bent forward (Eq 11's unsigned ``acos`` gives pi/2 there). With
   ``b_n = b.n``: ``atan2(|(max(b_n, 0), b.l)|, b.r + max(-b_n, 0))``, exact
   near 0 and pi where ``acos`` loses digits. (No clamp of a circle of forearm
   directions onto the elbow's half circle is both continuous and free of a
   backward forearm shown bent forward; this one jumps, between straight and
   folded, only for a forearm pointing up and back at 45 degrees from the upper
   arm in the plane the shoulder swings in, an elbow bent 135 degrees the wrong
   way, which a human arm cannot show.)
4. Eq 12 is kept as printed (``y0 = l``), although it is the forearm's angle out
   of the sagittal plane, which equals a rotation about the upper arm only with
   the elbow at a right angle: it stays continuous with a straight elbow, where
   a rotation about the upper arm is undefined and tracker noise would make it
   jump (and inflate the movement activity of Eqs 4-5).
5. All angles are clamped to Casper's :data:`~assistlearn.casper.ARM_JOINT_LIMITS`; Eqs 10-12 have none.

Mirroring
---------
Joint names are the demonstrator's own sides (``left_hand`` is their left
wrist). With ``mirror=False`` (the default) the robot uses the same arm as the
demonstrator, moved the same way relative to its body: a right hand pointing to
the demonstrator's right becomes the robot's right hand pointing to the robot's
right. That is imitation from the demonstrator's point of view: the
demonstrator shows what the robot should do when it, in turn, faces a senior,
so the gesture must keep its meaning relative to the body showing it. With
``mirror=True`` the robot moves like the demonstrator's mirror image: their
right arm drives the robot's left arm, and sideways is reflected (elbow yaw
negated), so, face to face, both hands move to the same side of the room.
The paper does not say which it did. Some trackers name the sides from the
camera's point of view; :func:`~assistlearn.ingest.skeleton.ingest_skeleton`
warns when the shoulders then seem to face away from the sensor.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..casper import ARM_JOINT_LIMITS, ARM_LOWER, ARM_UPPER, ARMS
from ..demonstrations.record import JOINT_NAMES

ARM_SKELETON_JOINTS = tuple(f"{arm}_{joint}" for arm in ARMS for joint in ("shoulder", "elbow", "hand"))
"""The tracker joints the angles need; ``hand`` is the wrist in OpenNI/NiTE."""
HEADINGS = ("shoulders", "sensor")
"""Where the body frame's forward comes from: the shoulder line, or the sensor's axes."""
MIN_LENGTH_M = 1e-3
"""Shorter segments (or a shoulder line shorter horizontally) mean a collapsed skeleton."""

_YAW_COLUMNS = [JOINT_NAMES.index(f"{arm}_elbow_yaw") for arm in ARMS]
_SENSOR_AXES = (np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def body_axes(
    left_shoulder: np.ndarray, right_shoulder: np.ndarray, heading: str = "shoulders"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, left and up unit vectors of the body frame per frame, in sensor coordinates.

    Parameters
    ----------
    left_shoulder, right_shoulder
        Shape ``(n, 3)``.
    heading
        ``"shoulders"``: left is the horizontal part of the right-to-left
        shoulder line (NaN where it is shorter than :data:`MIN_LENGTH_M`);
        ``"sensor"``: left is +x and forward -z in every frame.

    Returns
    -------
    tuple of numpy.ndarray
        ``(forward, left, up)``, each ``(n, 3)``.
    """
    if heading not in HEADINGS:
        raise ValueError(f"unknown heading {heading!r} (choose from {', '.join(HEADINGS)})")
    n = len(left_shoulder)
    if heading == "sensor":
        return tuple(np.broadcast_to(axis, (n, 3)) for axis in _SENSOR_AXES)  # type: ignore[return-value]
    d = left_shoulder - right_shoulder
    width = np.hypot(d[:, 0], d[:, 2])
    width = np.where(width >= MIN_LENGTH_M, width, np.nan)
    lx, lz = d[:, 0] / width, d[:, 2] / width
    zero = np.zeros(n)
    left = np.stack([lx, zero, lz], axis=1)
    forward = np.stack([lz, zero, -lx], axis=1)
    return forward, left, np.broadcast_to(_SENSOR_AXES[2], (n, 3))


def heading_angle(left_shoulder: np.ndarray, right_shoulder: np.ndarray) -> np.ndarray:
    """Angle between the demonstrator's forward (from the shoulders) and the way to the sensor.

    Radians in [0, pi] per frame: 0 facing the sensor squarely, pi facing away
    (or a tracker that names left and right from the camera's point of view).
    """
    forward, _, _ = body_axes(np.atleast_2d(left_shoulder), np.atleast_2d(right_shoulder))
    return np.arccos(np.clip(-forward[:, 2], -1.0, 1.0))


def _arm_angles(
    arm: str, p: Mapping[str, np.ndarray], axes: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> np.ndarray:
    """``(n, 3)`` shoulder, elbow pitch, elbow yaw of one arm (see the module docstring).

    Only the shoulder is clamped here, because the elbow pitch is measured from
    the clamped upper arm (item 3); the caller clamps the rest.
    """
    shoulder, elbow, wrist = p[f"{arm}_shoulder"], p[f"{arm}_elbow"], p[f"{arm}_hand"]
    forward, left, up = axes
    a, b = elbow - shoulder, wrist - elbow
    a_len, b_len = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    a_f, a_u = _dot(a, forward), _dot(a, up)
    sh = np.arctan2(a_f, -a_u)
    sh = np.where(sh < -np.pi / 2, sh + 2 * np.pi, sh)  # branch cut straight behind (item 2)
    sh = np.where(np.hypot(a_f, a_u) <= 1e-6 * a_len, np.pi / 2, sh)
    sh = np.clip(sh, *ARM_JOINT_LIMITS[f"{arm}_shoulder"])
    # The robot's upper arm, and the way its elbow bends at zero yaw (towards the front when hanging).
    r = np.sin(sh)[:, None] * forward - np.cos(sh)[:, None] * up
    bend = np.cos(sh)[:, None] * forward + np.sin(sh)[:, None] * up
    b_n = _dot(b, bend)
    pitch = np.arctan2(np.hypot(np.maximum(b_n, 0.0), _dot(b, left)), _dot(b, r) + np.maximum(-b_n, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        yaw = np.arcsin(np.clip(_dot(b, left) / b_len, -1.0, 1.0))
    angles = np.stack([sh, pitch, yaw], axis=1)
    collapsed = ~((a_len >= MIN_LENGTH_M) & (b_len >= MIN_LENGTH_M))
    angles[collapsed] = np.nan
    return angles


def mirror_joints(joints: np.ndarray) -> np.ndarray:
    """The mirror image of a joint track: arms swapped, elbow yaw negated.

    Reflecting a pose through the robot's sagittal plane; applying it twice
    gives the track back (the yaw limits are symmetric).
    """
    j = np.asarray(joints, dtype=np.float64)
    n_arm = len(JOINT_NAMES) // 2
    out = np.concatenate([j[..., n_arm:], j[..., :n_arm]], axis=-1)
    out[..., _YAW_COLUMNS] *= -1.0
    return out


def retarget(
    positions: Mapping[str, np.ndarray], *, mirror: bool = False, heading: str = "shoulders"
) -> np.ndarray:
    """Casper's arm joint angles from tracked joint positions (Eqs 8-12, see the module docstring).

    Parameters
    ----------
    positions
        ``{joint name: array (n, 3) or (3,)}`` in sensor coordinates, with at
        least :data:`ARM_SKELETON_JOINTS`; other names are ignored.
    mirror
        Whether the robot mirrors the demonstrator (module docstring, "Mirroring").
    heading
        ``"shoulders"`` or ``"sensor"``, see :func:`body_axes`.

    Returns
    -------
    numpy.ndarray
        ``(n, 6)`` radians, columns :data:`~assistlearn.demonstrations.record.JOINT_NAMES`,
        within :data:`~assistlearn.casper.ARM_JOINT_LIMITS`; a frame with a missing (NaN) or
        collapsed joint is a row of NaN.

    Raises
    ------
    ValueError
        If a joint is missing or the shapes disagree.
    """
    missing = [name for name in ARM_SKELETON_JOINTS if name not in positions]
    if missing:
        raise ValueError(f"missing joint positions: {', '.join(missing)}")
    p = {name: np.atleast_2d(np.asarray(positions[name], dtype=np.float64)) for name in ARM_SKELETON_JOINTS}
    shapes = {v.shape for v in p.values()}
    if len(shapes) != 1 or next(iter(shapes))[1:] != (3,):
        raise ValueError(f"expected joint positions of one shape (n, 3), got {sorted(shapes)}")
    axes = body_axes(p["left_shoulder"], p["right_shoulder"], heading)
    with np.errstate(invalid="ignore"):
        joints = np.hstack([_arm_angles(arm, p, axes) for arm in ARMS])
        joints = np.clip(joints, ARM_LOWER, ARM_UPPER)  # NaN rows stay NaN
    joints[~np.isfinite(joints).all(axis=1)] = np.nan
    return mirror_joints(joints) if mirror else joints


# -- the result ----------------------------------------------------------------
@dataclass(frozen=True)
class Gap:
    """A run of lost frames."""

    first_frame: int
    n_frames: int
    filled: str
    """``"interpolated"``, ``"held"`` (the nearest tracked pose), or ``"rest"`` (nothing tracked: all zeros)."""


@dataclass(frozen=True, eq=False)
class RetargetResult:
    """A skeleton track retargeted to Casper's arms, with its tracking report."""

    source: str
    joints: np.ndarray = field(repr=False)
    """``(n, 6)`` radians, columns :data:`~assistlearn.demonstrations.record.JOINT_NAMES`, finite."""
    times: np.ndarray = field(repr=False)
    frames: np.ndarray = field(repr=False)
    rate_hz: float
    rate_from_time: bool
    lost: np.ndarray = field(repr=False)
    """``(n,)`` bool: frames where tracking was lost (before filling)."""
    gaps: tuple[Gap, ...]
    max_gap: int
    max_lost_fraction: float
    mirror: bool
    heading: str
    ignored_joints: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    missing_joints: dict[str, float] = field(default_factory=dict)
    """``{arm joint: fraction of frames}`` in which the file has no position for it."""

    @property
    def n_frames(self) -> int:
        return len(self.joints)

    @property
    def lost_frames(self) -> int:
        return int(self.lost.sum())

    @property
    def filled_frames(self) -> int:
        """Lost frames filled by interpolation."""
        return sum(g.n_frames for g in self.gaps if g.filled == "interpolated")

    @property
    def held_frames(self) -> int:
        """Lost frames that hold a pose (gaps too long, at the ends, or nothing tracked)."""
        return self.lost_frames - self.filled_frames

    @property
    def lost_fraction(self) -> float:
        return self.lost_frames / self.n_frames

    @property
    def usable(self) -> bool:
        # A movement label needs motion: at least two frames (Eqs 4-5).
        return self.n_frames >= 2 and self.lost_fraction <= self.max_lost_fraction

    @property
    def unusable_reason(self) -> str | None:
        if self.usable:
            return None
        if self.n_frames < 2:
            return "one frame only: a movement needs at least two"
        lost, limit = f"{self.lost_fraction:.0%}", f"{self.max_lost_fraction:.0%}"
        if lost == limit:
            lost, limit = f"{self.lost_fraction:.1%}", f"{self.max_lost_fraction:.1%}"
        worst = sorted((-share, joint) for joint, share in self.missing_joints.items() if share > 0)[:3]
        missing = ", ".join(f"{joint} {-share:.0%}" for share, joint in worst)
        reason = f"tracking lost in {lost} of frames (more than {limit})"
        return reason + (f"; missing most: {missing}" if missing else "")

    def report(self) -> dict[str, Any]:
        """The tracking report as JSON-ready values."""
        return {
            "source": self.source,
            "n_frames": self.n_frames,
            "first_frame": int(self.frames[0]),
            "rate_hz": self.rate_hz,
            "rate_from": "time column" if self.rate_from_time else "default",
            "lost_frames": self.lost_frames,
            "filled_frames": self.filled_frames,
            "held_frames": self.held_frames,
            "lost_fraction": self.lost_fraction,
            "gaps": [{"first_frame": g.first_frame, "n_frames": g.n_frames, "filled": g.filled} for g in self.gaps],
            "usable": self.usable,
            "unusable_reason": self.unusable_reason,
            "settings": {
                "mirror": self.mirror,
                "heading": self.heading,
                "max_gap": self.max_gap,
                "max_lost_fraction": self.max_lost_fraction,
            },
            "missing_joints": {j: share for j, share in self.missing_joints.items() if share > 0},
            "ignored_joints": list(self.ignored_joints),
            "warnings": list(self.warnings),
        }

    def to_dict(self) -> dict[str, Any]:
        """``joint_names``, ``rate_hz``, ``times``, ``joints``, ``usable``, ``unusable_reason`` and ``report``."""
        return {
            "joint_names": list(JOINT_NAMES),
            "rate_hz": self.rate_hz,
            "times": [float(t) for t in self.times],
            "joints": [[float(v) for v in row] for row in self.joints],
            "usable": self.usable,
            "unusable_reason": self.unusable_reason,
            "report": self.report(),
        }
