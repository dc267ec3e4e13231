"""Synthetic arm gestures for the simulated study: pointing, beckoning, resting.

Tracks are robot joint angles (columns :data:`~assistlearn.demonstrations.record.JOINT_NAMES`, within
Casper's limits :data:`~assistlearn.casper.ARM_JOINT_LIMITS`)
built from keyframes joined by minimum-jerk segments (Flash & Hogan 1985: the
smooth bell-shaped speed profile of human reaching), plus a slow postural sway
and white tracker noise.

Angle conventions: :mod:`assistlearn.casper`'s.

The ``amplitude`` of a demonstrator scales how far the arm moves away from rest
and how many extra strokes (jabs while pointing, waves while beckoning) they add,
so the amount of motion of Eq. 5 grows with it.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..casper import ARM_LOWER, ARM_UPPER

GESTURES = ("point", "beckon", "rest")
"""Gesture kinds of the study (Fig. 6: pointing at the sugar, at the box of tea)."""

REST_POSE = np.array([0.12, 0.35, 0.0])
"""One arm at rest: hanging, elbow slightly bent."""


@dataclass(frozen=True)
class GestureEvent:
    """One gesture of one arm, starting at ``start`` seconds."""

    kind: str
    """``"point"`` or ``"beckon"`` (resting needs no event)."""
    arm: int
    """0 left, 1 right."""
    start: float
    targets: tuple[str, ...] = ()
    """Objects pointed at, in order."""


def object_direction(name: str) -> tuple[float, float]:
    """Where an object is, as (shoulder raise above rest, elbow yaw), fixed per name.

    A checksum (not ``hash``, which is salted per process) gives every object
    the same place in every run: the sugar is always up in the same cabinet.
    """
    h = zlib.crc32(name.encode("utf-8"))
    u1, u2 = (h & 0xFFFF) / 0xFFFF, (h >> 16) / 0xFFFF
    return 0.9 + 0.6 * u1, -0.9 + 1.8 * u2


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk position profile on ``s`` in [0, 1]: ``10 s^3 - 15 s^4 + 6 s^5``."""
    return s**3 * (10 - 15 * s + 6 * s**2)


def gesture_keyframes(
    rng: np.random.Generator, events: Sequence[GestureEvent], amplitude: float, rest: np.ndarray
) -> tuple[list[tuple[list[float], list[np.ndarray]]], float]:
    """Keyframes ``(times, poses)`` per arm and the time the last gesture ends.

    Events of one arm run one after the other: one that starts while the arm is
    still busy waits for it.

    Parameters
    ----------
    rng
        Source of durations and stroke counts.
    events
        The gestures, any order.
    amplitude
        The demonstrator's movement scale (1 = typical).
    rest
        The rest pose of both arms, shape (6,).
    """
    frames: list[tuple[list[float], list[np.ndarray]]] = [([0.0], [rest[:3].copy()]), ([0.0], [rest[3:].copy()])]
    end = 0.0
    for ev in sorted(events, key=lambda e: e.start):
        times, poses = frames[ev.arm]
        home = rest[3 * ev.arm : 3 * ev.arm + 3]
        t = max(ev.start, times[-1])

        def go(dt: float, pose: np.ndarray) -> None:
            nonlocal t
            if t > times[-1]:  # hold the last pose until now
                times.append(t)
                poses.append(poses[-1].copy())
            t += dt
            times.append(t)
            poses.append(pose)

        if ev.kind == "point":
            for i, target in enumerate(ev.targets or ("ahead",)):
                raise_by, yaw = object_direction(target)
                pose = home + np.array([amplitude * raise_by, -0.8 * home[1], yaw - home[2]])
                go(rng.uniform(0.45, 0.8) if i == 0 else rng.uniform(0.4, 0.6), pose)
                for _ in range(rng.poisson(0.6 * amplitude)):  # emphatic jabs
                    go(0.15, pose + amplitude * np.array([0.12, 0.18, 0.0]))
                    go(0.15, pose)
                go(rng.uniform(0.4, 1.2), pose)  # hold on the object
        elif ev.kind == "beckon":
            up = home + amplitude * np.array([0.8, 0.3, 0.15 * (1 if ev.arm else -1)])
            go(rng.uniform(0.4, 0.6), up)
            for _ in range(2 + rng.poisson(amplitude)):  # "come here" waves of the forearm
                go(rng.uniform(0.2, 0.3), up + amplitude * np.array([0.0, 0.7, 0.0]))
                go(rng.uniform(0.2, 0.3), up)
        else:
            raise ValueError(f"unknown gesture {ev.kind!r} (choose from point, beckon)")
        go(rng.uniform(0.5, 0.9), home.copy())
        end = max(end, t)
    return frames, end


def _interpolate(times: Sequence[float], poses: Sequence[np.ndarray], t: np.ndarray) -> np.ndarray:
    times_a = np.asarray(times)
    poses_a = np.asarray(poses)
    k = np.clip(np.searchsorted(times_a, t, side="right") - 1, 0, len(times_a) - 1)
    nxt = np.minimum(k + 1, len(times_a) - 1)
    span = times_a[nxt] - times_a[k]
    s = np.where(span > 0, (t - times_a[k]) / np.where(span > 0, span, 1.0), 0.0)
    s = minimum_jerk(np.clip(s, 0.0, 1.0))[:, None]
    return poses_a[k] + s * (poses_a[nxt] - poses_a[k])


def render_joints(
    rng: np.random.Generator,
    keyframes: Sequence[tuple[Sequence[float], Sequence[np.ndarray]]],
    n_frames: int,
    rate_hz: float,
    amplitude: float,
    noise_rad: float,
) -> np.ndarray:
    """Sample both arms' keyframes at ``rate_hz``, add sway and tracker noise, clip to limits.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_frames, 6)``, radians.
    """
    t = np.arange(n_frames) / rate_hz
    joints = np.hstack([_interpolate(times, poses, t) for times, poses in keyframes])
    # Postural sway: a new small offset every ~2 s, reached smoothly.
    n_sway = max(2, int(t[-1] / 2.0) + 2) if n_frames else 2
    sway_t = np.sort(np.concatenate([[0.0], rng.uniform(0, max(t[-1], 1e-9), n_sway - 1)]))
    sway = rng.normal(0.0, 0.03 * amplitude, (n_sway, 6))
    sway[0] = 0.0
    joints += _interpolate(list(sway_t), list(sway), t)
    joints += rng.normal(0.0, noise_rad, joints.shape)
    return np.clip(joints, ARM_LOWER, ARM_UPPER)
