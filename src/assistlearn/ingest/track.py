"""A skeleton track in memory, assembled from the per-frame joint positions a file reader collected.

The readers (:func:`.skeleton_csv.read_skeleton_csv`, :func:`.kinect.read_azure_kinect_json`,
:func:`.ros4hri.read_ros4hri_bag`) parse their formats and hand the same two things
to :func:`build_track`: the joint positions as columns (:class:`Samples`: frame, joint,
position, one row per position read, so that a long CSV is never a dictionary per frame)
and the times given per frame with where in the file each came from (:class:`FrameTimes`),
so that an error names the place. The readers of multi-person formats pick the person
with :func:`choose_body`, one rule for all of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._text import plural
from ..demonstrations.record import validate_rate
from ..errors import SkeletonError, UsageError
from .retarget import ARM_SKELETON_JOINTS

__all__ = ["KNOWN_UNUSED_JOINTS", "MAX_FRAMES", "USED_JOINTS", "FrameTimes", "Samples", "SkeletonTrack", "Where",
           "build_track", "choose_body"]

USED_JOINTS = ARM_SKELETON_JOINTS
"""Joints read from the file (each must appear at least once), OpenNI/NiTE names."""
KNOWN_UNUSED_JOINTS = frozenset(
    {"torso", "head", "neck", "left_hip", "right_hip", "left_knee", "right_knee", "left_foot", "right_foot"}
)
"""OpenNI/NiTE joints the retargeting does not need; other unknown names are ignored too."""
MAX_FRAMES = 2_000_000
"""At most this many frames between the first and the last frame number (18.5 h at 30 Hz)."""

Where = dict
"""Where a value is in its file, as :class:`~assistlearn.errors.SkeletonError` keyword
arguments: ``{"line": 17, "field": "time"}`` (CSV) or ``{"field": "frames[3].timestamp_usec"}`` (JSON)."""


@dataclass(frozen=True)
class SkeletonTrack:
    """Joint positions read from a skeleton file, one row per frame number from first to last."""

    source: str
    frames: np.ndarray = field(repr=False)
    """Frame numbers, ``first, first + 1, ..., last``."""
    times: np.ndarray = field(repr=False)
    """Seconds per frame: the file's times (interpolated where absent), else ``(frame - first) / rate_hz``."""
    rate_hz: float
    rate_from_time: bool
    """Whether ``rate_hz`` was estimated from the file's times (else it is the default)."""
    positions: dict[str, np.ndarray] = field(repr=False)
    """``{joint: (n, 3)}`` for :data:`USED_JOINTS`, meters in the sensor frame, NaN where not tracked."""
    ignored_joints: tuple[str, ...] = ()
    """Joint names in the file that were not used, sorted."""
    warnings: tuple[str, ...] = ()
    """What the reader noticed about the file (e.g. several bodies in an Azure Kinect file)."""


def _place(where: Where) -> str:
    return f"line {where['line']}" if "line" in where else str(where.get("field"))


MAX_DISTANCE_M = 100.0
"""No body tracker sees a joint farther than this (meters): a larger coordinate is a unit or file error."""


@dataclass(frozen=True)
class Samples:
    """The joint positions a reader found, one row per position, in the file's order."""

    frames: np.ndarray
    """``(m,)`` frame numbers; every frame the file has is among them, at least once."""
    joints: np.ndarray
    """``(m,)`` the joint: its index in :data:`USED_JOINTS`, or -1 for one not used (whose row still
    tells that its frame is in the file)."""
    xyz: np.ndarray
    """``(m, 3)`` meters in the sensor frame, NaN where not tracked."""

    @classmethod
    def of_frames(cls, numbers: Iterable[int], positions: Mapping[int, np.ndarray]) -> Samples:
        """Whole frames: ``positions[n]``, ``(6, 3)`` in :data:`USED_JOINTS` order, for each of ``numbers``
        that has one; a frame of ``numbers`` without is in the file with no joint."""
        numbers = list(numbers)
        counts = [len(USED_JOINTS) if n in positions else 1 for n in numbers]
        none = np.full((1, 3), np.nan)
        xyz = [np.asarray(positions[n], dtype=np.float64) if n in positions else none for n in numbers]
        joints = [np.arange(len(USED_JOINTS)) if n in positions else [-1] for n in numbers]
        return cls(np.repeat(np.array(numbers, dtype=np.int64), counts),
                   np.concatenate(joints).astype(np.int8) if numbers else np.empty(0, np.int8),
                   np.concatenate(xyz) if numbers else np.empty((0, 3)))


def _at_sensor_lost(samples: Samples) -> tuple[Samples, list[str]]:
    """``samples`` with every used joint at exactly (0, 0, 0) taken as lost (NaN), and a warning saying so.

    The origin is the sensor itself, where no depth sensor measures a body: it is what trackers and
    their exporters write for a joint they lost (beside a confidence of 0, which the CSV's readers do
    not read). Read as a position, each such frame swung the arm to the sensor and back: a track whose
    hand was lost in one frame of seven moved 4.5 times as much as it did (0.075 rad a frame, not 0.017),
    so its movement label was high."""
    rows = np.flatnonzero((samples.xyz == 0.0).all(axis=1) & (samples.joints >= 0))
    if not len(rows):
        return samples, []
    xyz = samples.xyz.copy()
    xyz[rows] = np.nan
    first = rows[np.argmin(samples.frames[rows])]  # the first of the earliest frame
    return Samples(samples.frames, samples.joints, xyz), [
        f"{plural(len(rows), 'joint position')} at exactly (0, 0, 0), the sensor itself (the first: "
        f"{USED_JOINTS[samples.joints[first]]!r} at frame {samples.frames[first]}), taken as lost (no "
        "depth sensor sees a body at its own center; trackers write it for a joint they lost)"
    ]


@dataclass(frozen=True)
class FrameTimes:
    """The times a file gives its frames: at most one per frame number."""

    frames: np.ndarray
    """``(k,)`` distinct frame numbers, in any order."""
    seconds: np.ndarray
    """``(k,)`` the time of each."""
    where: Callable[[int], Where]
    """Where the ``i``-th time is in the file."""

    @classmethod
    def of(cls, times: Mapping[int, tuple[float, Where]]) -> FrameTimes:
        """From ``{frame number: (seconds, where)}``."""
        places = [w for _, w in times.values()]
        return cls(np.array(list(times), dtype=np.int64), np.array([t for t, _ in times.values()], dtype=np.float64),
                   places.__getitem__)


def build_track(
    path: Path,
    samples: Samples,
    times: FrameTimes,
    *,
    default_rate_hz: float,
    frame_field: str,
    ignored_joints: tuple[str, ...] = (),
    warnings: tuple[str, ...] = (),
) -> SkeletonTrack:
    """The track of per-frame joint positions.

    Parameters
    ----------
    path
        The file, for the track's ``source`` and for errors.
    samples
        The positions the file gives (at most one per frame and used joint), and every
        frame it has (with no joint if none was tracked).
    times
        The times the file gives its frames.
    default_rate_hz
        The frame rate if fewer than two frames have a time.
    frame_field
        The frame numbers' field, named if they span too many frames.

    Raises
    ------
    SkeletonError
        If the frame numbers span more than :data:`MAX_FRAMES`, a position is farther than
        :data:`MAX_DISTANCE_M` from the sensor (the first in the order the frames first appear,
        then the file's), the times go backward as the frame number increases (naming the place of
        the later one), or they give a frame rate no skeleton tracker has (field ``rate_hz``:
        :func:`~assistlearn.demonstrations.record.validate_rate`).
    """
    samples, lost_at_sensor = _at_sensor_lost(samples)
    warnings = (*warnings, *lost_at_sensor)
    frame_of, joint_of = samples.frames, samples.joints
    first, last = int(frame_of.min()), int(frame_of.max())
    with np.errstate(invalid="ignore"):
        far = np.flatnonzero((np.abs(samples.xyz) > MAX_DISTANCE_M).any(axis=1) & (joint_of >= 0))
    if len(far):
        _, first_row, frame_index = np.unique(frame_of, return_index=True, return_inverse=True)
        row = far[np.lexsort((far, first_row[frame_index[far]]))[0]]
        raise SkeletonError(f"joint {USED_JOINTS[joint_of[row]]!r} at frame {frame_of[row]} is more than "
                            f"{MAX_DISTANCE_M:g} m from the sensor", file=path, field=frame_field)
    if last - first + 1 > MAX_FRAMES:
        raise SkeletonError(
            f"frame numbers run from {first} to {last}, more than {MAX_FRAMES} frames", file=path, field=frame_field
        )
    frames = np.arange(first, last + 1)
    order = np.argsort(times.frames, kind="stable")
    known, seconds = times.frames[order], times.seconds[order]
    # Equal times are a clock coarser than the frames (a 120 Hz tracker's times in hundredths of a
    # second): the least-squares rate sees through them. Earlier ones are a mistake.
    back = np.flatnonzero(seconds[1:] < seconds[:-1])
    if len(back):
        a, b = back[0], back[0] + 1
        raise SkeletonError(
            f"{float(seconds[b])} is not after {float(seconds[a])} of frame {int(known[a])} "
            f"({_place(times.where(int(order[a])))})",
            file=path,
            **times.where(int(order[b])),
        )

    def rate_fail(message: str, field: str) -> SkeletonError:
        spans = (f"the times ({_place(times.where(int(order[0])))} to {_place(times.where(int(order[-1])))})"
                 if len(known) > 1 else f"the default rate ({plural(len(frames), 'frame')})")
        return SkeletonError(f"{spans}: {message}", file=path, field=field)

    rate, track_times, from_time = _frame_times(frames, known, seconds, default_rate_hz,
                                                lambda rate: validate_rate(rate, len(frames), rate_fail))
    positions = {}
    for k, joint in enumerate(USED_JOINTS):
        rows = joint_of == k
        positions[joint] = np.full((len(frames), 3), np.nan)
        positions[joint][frame_of[rows] - first] = samples.xyz[rows]
    return SkeletonTrack(str(path), frames, track_times, rate, from_time, positions, ignored_joints, warnings)


def choose_body(
    bodies: Mapping[Hashable, Mapping[int, np.ndarray]], body_id: Hashable | None, file: str | Path | None = None
) -> tuple[Hashable | None, list[str]]:
    """The body a multi-person recording's track follows, and a warning naming the others, if any.

    ``body_id`` if given; else the body present in the most frames (the recording
    is of the demonstrator; an onlooker or a passer-by is in part of it); among
    equally frequent bodies the nearest to the sensor (the smallest median depth
    of its shoulders' midpoint), then the smallest id.

    Parameters
    ----------
    bodies
        ``{body id: {frame: (6, 3) positions}}``, rows in :data:`USED_JOINTS`
        order, meters in the sensor frame (NaN where not tracked).
    body_id
        The body asked for, or None.
    file
        The recording, named in the error.

    Returns
    -------
    chosen, warnings
        The body id (None if there is no body at all) and at most one warning.

    Raises
    ------
    ValueError
        If ``body_id`` is not one of ``bodies``.
    """
    if body_id is not None:
        if body_id not in bodies:
            seen = ", ".join(map(str, sorted(bodies))) or "none"
            raise UsageError(f"no body {body_id} in the recording (bodies seen: {seen}; --body-id chooses one)",
                             file=file)
    if not bodies:
        return None, []

    def depth(b: Hashable) -> float:
        z = [(p[USED_JOINTS.index("left_shoulder"), 2] + p[USED_JOINTS.index("right_shoulder"), 2]) / 2
             for p in bodies[b].values()]
        with np.errstate(all="ignore"):
            d = float(np.nanmedian(z)) if np.isfinite(z).any() else math.inf
        return d

    ranked = sorted(bodies, key=lambda b: (-len(bodies[b]), depth(b), b))
    chosen = ranked[0] if body_id is None else body_id
    if len(bodies) == 1:
        return chosen, []
    why = "given" if body_id is not None else "the one in most frames" + (
        ", nearest the sensor" if len(bodies[ranked[1]]) == len(bodies[ranked[0]]) else "")
    def frames(b: Hashable) -> str:
        return plural(len(bodies[b]), "frame")

    others = ", ".join(f"body {b} ({frames(b)}, {depth(b):.1f} m)" for b in ranked if b != chosen)
    return chosen, [
        f"{len(bodies)} bodies in the file: used body {chosen} ({why}; {frames(chosen)}, "
        f"{depth(chosen):.1f} m away); also seen: {others}. Choose another with body_id (--body-id)"
    ]


def _frame_times(
    frames: np.ndarray, known: np.ndarray, seconds: np.ndarray, default_rate_hz: float, check: Callable[[float], float]
) -> tuple[float, np.ndarray, bool]:
    """Frame rate (from the least-squares time per frame, or the default; passed through ``check``,
    which raises for one no skeleton tracker has) and per-frame times, from the ``seconds`` of the
    frames ``known`` (increasing; the times never decreasing)."""
    if len(known) < 2:
        t0, f0 = (float(seconds[0]), int(known[0])) if len(known) else (0.0, int(frames[0]))
        rate = check(default_rate_hz)
        return rate, t0 + (frames - f0) / rate, False
    kf, kt = known, seconds
    # The least-squares slope averages out timestamp jitter and rounding; rounded to
    # a thousandth of a hertz so that times printed to a few digits give 30.0, and
    # before the check, which would refuse 1 s per frame as 0.9999999999999998 Hz.
    slope = float(np.polyfit(kf - kf[0], kt - kt[0], 1)[0]) if kt[-1] > kt[0] else 0.0
    rate = check(round(1.0 / slope, 3) if slope > 0 else math.inf)  # times that never advance: no rate
    out = np.interp(frames, kf, kt)
    out = np.where(frames < kf[0], kt[0] + (frames - kf[0]) / rate, out)
    out = np.where(frames > kf[-1], kt[-1] + (frames - kf[-1]) / rate, out)
    return rate, out, True
