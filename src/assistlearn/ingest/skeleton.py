"""Skeleton tracks (CSV) to robot arm joint tracks, with tracking loss filled and reported.

The file is the long CSV format written by a skeleton tracker's exporter, one
row per frame and joint::

    frame,joint,x,y,z[,time]
    0,left_shoulder,0.18,0.45,2.0,0.000
    0,left_elbow,0.19,0.15,2.0,0.000
    ...

``frame`` is an integer, ``x, y, z`` are meters in the sensor frame (x to the
sensor's right, y up, z away from it), ``time`` (optional) is seconds. Joint
names are OpenNI/NiTE's, the demonstrator's own sides: ``left_shoulder``,
``left_elbow``, ``left_hand`` (the wrist) and the same for ``right``. ``torso``
and any other joint (``head``, ``neck``, hips...) are accepted and ignored, as
are extra columns; column and joint names are matched ignoring case and
surrounding spaces. An empty field or ``nan`` is a joint the tracker lost.

Each frame is retargeted to Casper's angles by :func:`.retarget.retarget`
(Eqs 8-12; frames, axes and the paper departures are in that module). A frame
is *lost* if one of the six arm joints is missing or NaN, or the skeleton has
collapsed; so is a frame number absent from the file between the first and the
last. Gaps of at most ``max_gap`` lost frames between two tracked frames are
filled by linear interpolation of the angles; longer gaps hold the last tracked
pose (the first tracked pose before the first tracked frame). A track with more
than ``max_lost_fraction`` of its frames lost is marked unusable.
"""

from __future__ import annotations

import csv
import difflib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..demonstrations.record import FRAME_RATE_HZ
from ..errors import SkeletonError
from .retarget import ARM_SKELETON_JOINTS, Gap, RetargetResult, heading_angle, retarget

__all__ = [
    "Gap",
    "RetargetResult",
    "SkeletonTrack",
    "fill_gaps",
    "ingest_skeleton",
    "read_skeleton_csv",
    "write_joint_track_json",
]

COLUMNS = ("frame", "joint", "x", "y", "z")
"""Required columns; ``time`` is optional."""
USED_JOINTS = ARM_SKELETON_JOINTS
"""Joints read from the file (each must appear at least once)."""
KNOWN_UNUSED_JOINTS = frozenset(
    {"torso", "head", "neck", "left_hip", "right_hip", "left_knee", "right_knee", "left_foot", "right_foot"}
)
"""OpenNI/NiTE joints the retargeting does not need; other unknown names are ignored too."""
MAX_FRAMES = 2_000_000
"""At most this many frames between the first and the last frame number (18.5 h at 30 Hz)."""


@dataclass(frozen=True)
class SkeletonTrack:
    """Joint positions read from a skeleton CSV, one row per frame number from first to last."""

    source: str
    frames: np.ndarray = field(repr=False)
    """Frame numbers, ``first, first + 1, ..., last``."""
    times: np.ndarray = field(repr=False)
    """Seconds per frame: the file's ``time`` (interpolated where absent), else ``(frame - first) / rate_hz``."""
    rate_hz: float
    rate_from_time: bool
    """Whether ``rate_hz`` was estimated from the ``time`` column (else it is the default)."""
    positions: dict[str, np.ndarray] = field(repr=False)
    """``{joint: (n, 3)}`` for :data:`USED_JOINTS`, meters, NaN where not tracked."""
    ignored_joints: tuple[str, ...] = ()
    """Joint names in the file that were not used, sorted."""


# -- reading -------------------------------------------------------------------
def _number(text: str, fail, name: str) -> float:
    s = text.strip()
    if s == "" or s.lower() == "nan":
        return math.nan
    try:
        value = float(s)
    except ValueError:
        raise fail(f"{text!r} is not a number", name) from None
    if math.isinf(value):
        raise fail(f"{text!r} is not a finite number", name)
    return value


def _missing_joints_error(path: Path, missing: list[str], unknown: set[str]) -> SkeletonError:
    message = f"no row for joint {', '.join(repr(m) for m in missing)} (needed: {', '.join(USED_JOINTS)})"
    strangers = sorted(unknown - KNOWN_UNUSED_JOINTS)
    if strangers:
        hints = []
        for name in strangers:
            close = difflib.get_close_matches(name, missing, n=1)
            hints.append(f"{name!r} (did you mean {close[0]!r}?)" if close else repr(name))
        message += f"; unknown joint names in the file: {', '.join(hints)}"
    return SkeletonError(message, file=path, field="joint")


def read_skeleton_csv(path: str | Path, *, default_rate_hz: float = FRAME_RATE_HZ) -> SkeletonTrack:
    """Read a skeleton track in the long CSV format (module docstring).

    Parameters
    ----------
    path
        The CSV file.
    default_rate_hz
        The frame rate when the file has no usable ``time`` column.

    Raises
    ------
    SkeletonError
        Naming the file, the line and the field: unreadable or empty file,
        missing column, wrong number of fields, a frame that is not an integer,
        a coordinate or time that is not a number, a joint given twice for one
        frame, times that disagree or do not increase, a needed joint absent.
    """
    path = Path(path)
    rows: dict[int, dict[str, tuple[np.ndarray, int]]] = {}
    times: dict[int, tuple[float, int]] = {}
    unknown: set[str] = set()
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            while header is not None and not header:
                header = next(reader, None)
            if header is None:
                raise SkeletonError(f"file is empty (expected a header {','.join(COLUMNS)}[,time])", file=path)
            header_line = reader.line_num
            names = [h.strip().lower() for h in header]
            for col in (*COLUMNS, "time"):
                if names.count(col) > 1:
                    raise SkeletonError("column given twice", file=path, line=header_line, field=col)
            for col in COLUMNS:
                if col not in names:
                    raise SkeletonError(
                        f"missing column (header is {','.join(header)!r}; expected {','.join(COLUMNS)}[,time])",
                        file=path,
                        line=header_line,
                        field=col,
                    )
            at = {col: names.index(col) for col in (*COLUMNS, "time") if col in names}
            for row in reader:
                line = reader.line_num

                def fail(message: str, name: str | None, line: int = line) -> SkeletonError:
                    return SkeletonError(message, file=path, line=line, field=name)

                if not row or all(not v.strip() for v in row):
                    continue
                if len(row) != len(names):
                    missing_field = names[len(row)] if len(row) < len(names) else None
                    raise fail(f"expected {len(names)} fields as in the header, got {len(row)}", missing_field)
                try:
                    frame = int(row[at["frame"]].strip())
                except ValueError:
                    raise fail(f"{row[at['frame']]!r} is not an integer frame number", "frame") from None
                joint = row[at["joint"]].strip().lower()
                xyz = np.array([_number(row[at[c]], fail, c) for c in "xyz"])
                if "time" in at:
                    t = _number(row[at["time"]], fail, "time")
                    if not math.isnan(t):
                        if frame in times and abs(times[frame][0] - t) > 1e-6:
                            raise fail(f"{t} differs from {times[frame][0]} given for frame {frame} on line "
                                       f"{times[frame][1]}", "time")
                        times.setdefault(frame, (t, line))
                if joint not in USED_JOINTS:
                    unknown.add(joint)
                    rows.setdefault(frame, {})
                    continue
                frame_rows = rows.setdefault(frame, {})
                if joint in frame_rows:
                    raise fail(f"joint {joint!r} of frame {frame} is also on line {frame_rows[joint][1]}", "joint")
                frame_rows[joint] = (xyz, line)
    except OSError as exc:
        raise SkeletonError(f"cannot read file ({exc.strerror or exc})", file=path) from None
    except UnicodeDecodeError:
        raise SkeletonError("not a UTF-8 text file", file=path) from None
    except csv.Error as exc:
        raise SkeletonError(f"not a CSV file ({exc})", file=path) from None
    if not rows:
        raise SkeletonError("no data rows after the header", file=path, line=header_line)
    first, last = min(rows), max(rows)
    if last - first + 1 > MAX_FRAMES:
        raise SkeletonError(
            f"frame numbers run from {first} to {last}, more than {MAX_FRAMES} frames", file=path, field="frame"
        )
    frames = np.arange(first, last + 1)
    rate, track_times, from_time = _frame_times(path, frames, times, default_rate_hz)
    seen = {j for frame_rows in rows.values() for j in frame_rows}
    missing = [j for j in USED_JOINTS if j not in seen]
    if missing:
        raise _missing_joints_error(path, missing, unknown)
    positions = {j: np.full((len(frames), 3), np.nan) for j in USED_JOINTS}
    for frame, frame_rows in rows.items():
        for joint, (xyz, _) in frame_rows.items():
            positions[joint][frame - first] = xyz
    return SkeletonTrack(str(path), frames, track_times, rate, from_time, positions, tuple(sorted(unknown)))


def _frame_times(
    path: Path, frames: np.ndarray, times: dict[int, tuple[float, int]], default_rate_hz: float
) -> tuple[float, np.ndarray, bool]:
    """Frame rate (from the least-squares time per frame) and per-frame times."""
    known = sorted(times)
    for a, b in zip(known, known[1:]):
        if times[b][0] <= times[a][0]:
            raise SkeletonError(
                f"{times[b][0]} is not after {times[a][0]} of frame {a} (line {times[a][1]})",
                file=path,
                line=times[b][1],
                field="time",
            )
    if len(known) < 2:
        t0, f0 = (times[known[0]][0], known[0]) if known else (0.0, int(frames[0]))
        return default_rate_hz, t0 + (frames - f0) / default_rate_hz, False
    kf = np.array(known)
    kt = np.array([times[f][0] for f in known])
    # The least-squares slope averages out timestamp jitter and rounding; rounded to
    # a thousandth of a hertz so that times printed to a few digits give 30.0.
    rate = round(float(1.0 / np.polyfit(kf - kf[0], kt - kt[0], 1)[0]), 3)
    out = np.interp(frames, kf, kt)
    out = np.where(frames < kf[0], kt[0] + (frames - kf[0]) / rate, out)
    out = np.where(frames > kf[-1], kt[-1] + (frames - kf[-1]) / rate, out)
    return rate, out, True


# -- tracking loss -------------------------------------------------------------
def fill_gaps(joints: np.ndarray, max_gap: int) -> tuple[np.ndarray, list[tuple[int, int, str]]]:
    """Fill the lost (not finite) rows of a joint track.

    A run of at most ``max_gap`` lost rows between two tracked rows is filled by
    linear interpolation of the angles; a longer run holds the last tracked pose,
    a run at the start the first tracked pose; if nothing was tracked, every row
    is the rest pose 0 (arms hanging straight, within the limits).

    Returns
    -------
    filled, gaps
        The filled ``(n, k)`` array, and ``(start index, length, how filled)``
        per run of lost rows.
    """
    out = np.array(joints, dtype=np.float64)
    lost = ~np.isfinite(out).all(axis=1)
    n = len(out)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(np.int8), [0]])))
    gaps = []
    for start, stop in zip(edges[::2], edges[1::2]):
        start, stop = int(start), int(stop)
        if start == 0 and stop == n:
            out[:] = 0.0
            kind = "rest"
        elif start > 0 and stop < n and stop - start <= max_gap:
            w = (np.arange(start, stop) - (start - 1)) / (stop - (start - 1))
            out[start:stop] = out[start - 1] + w[:, None] * (out[stop] - out[start - 1])
            kind = "interpolated"
        else:
            out[start:stop] = out[stop] if start == 0 else out[start - 1]
            kind = "held"
        gaps.append((start, stop - start, kind))
    return out, gaps


def ingest_skeleton(
    path: str | Path,
    *,
    mirror: bool = False,
    max_gap: int = 10,
    max_lost_fraction: float = 0.3,
    heading: str = "shoulders",
    default_rate_hz: float = FRAME_RATE_HZ,
) -> RetargetResult:
    """Read a skeleton CSV and retarget it to Casper's arm joint angles.

    Parameters
    ----------
    path
        The CSV file (module docstring).
    mirror
        False (default): the robot uses the demonstrator's arm on the same side;
        True: it moves as their mirror image. See :mod:`.retarget`.
    max_gap
        Longest run of lost frames filled by interpolation (10 = 1/3 s at 30 Hz).
    max_lost_fraction
        The track is unusable if more of its frames than this were lost.
    heading
        ``"shoulders"`` (the body's front from the shoulder line) or ``"sensor"``.
    default_rate_hz
        The frame rate if the file has no ``time`` column.

    Raises
    ------
    SkeletonError
        If the file is malformed (:func:`read_skeleton_csv`).
    ValueError
        If an argument is out of range.
    """
    if isinstance(max_gap, bool) or not isinstance(max_gap, (int, np.integer)) or max_gap < 0:
        raise ValueError(f"max_gap must be a non-negative whole number of frames, got {max_gap!r}")
    if isinstance(max_lost_fraction, bool) or not 0.0 <= float(max_lost_fraction) <= 1.0:
        raise ValueError(f"max_lost_fraction must be between 0 and 1, got {max_lost_fraction!r}")
    if not (isinstance(default_rate_hz, (int, float)) and math.isfinite(default_rate_hz) and default_rate_hz > 0):
        raise ValueError(f"default_rate_hz must be a positive number, got {default_rate_hz!r}")
    track = read_skeleton_csv(path, default_rate_hz=default_rate_hz)
    raw = retarget(track.positions, mirror=mirror, heading=heading)
    lost = ~np.isfinite(raw).all(axis=1)
    joints, gaps = fill_gaps(raw, int(max_gap))
    joints.setflags(write=False)
    warnings = []
    if not lost.all():  # whatever the heading: it is about the names
        with np.errstate(invalid="ignore"):
            facing = heading_angle(track.positions["left_shoulder"], track.positions["right_shoulder"])
        median = float(np.degrees(np.nanmedian(facing))) if np.isfinite(facing).any() else 0.0
        if median > 90.0:
            warnings.append(
                f"the shoulders face away from the sensor (median {median:.0f} degrees): are left and right "
                "named from the camera's point of view? Then swap them in the file"
            )
    return RetargetResult(
        source=track.source,
        joints=joints,
        times=track.times,
        frames=track.frames,
        rate_hz=track.rate_hz,
        rate_from_time=track.rate_from_time,
        lost=lost,
        gaps=tuple(Gap(int(track.frames[s]), k, how) for s, k, how in gaps),
        max_gap=int(max_gap),
        max_lost_fraction=float(max_lost_fraction),
        mirror=bool(mirror),
        heading=heading,
        ignored_joints=track.ignored_joints,
        warnings=tuple(warnings),
    )


def write_joint_track_json(result: RetargetResult, path: str | Path) -> None:
    """Write ``result.to_dict()`` as JSON (the output of ``assistlearn ingest skeleton``)."""
    Path(path).write_text(json.dumps(result.to_dict(), allow_nan=False) + "\n", encoding="utf-8")
