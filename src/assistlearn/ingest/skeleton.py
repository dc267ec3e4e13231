"""Skeleton tracks (CSV, Azure Kinect JSON, ROS4HRI bags) to robot arm joint tracks, tracking loss filled and reported.

The long CSV written by a skeleton tracker's exporter (``frame,joint,x,y,z[,time]``, one row
per frame and joint, OpenNI/NiTE joint names, meters) is read by :mod:`.skeleton_csv`, the
Azure Kinect Body Tracking SDK's JSON by :mod:`.kinect`, and the TF frames of a ROS4HRI body
tracker recorded in a ROS 2 bag by :mod:`.ros4hri`, into the same track (:func:`read_skeleton`
picks the reader).

Each frame is retargeted to Casper's angles by :func:`.retarget.retarget`
(Eqs 8-12; frames, axes and the paper departures are in that module). A frame
is *lost* if one of the six arm joints is missing or NaN, or the skeleton has
collapsed; so is a frame number absent from the file between the first and the
last. Gaps of at most ``max_gap`` lost frames between two tracked frames are
filled by linear interpolation of the angles; longer gaps hold the last tracked
pose (the first tracked pose before the first tracked frame). A track with more
than ``max_lost_fraction`` of its frames lost is marked unusable. A track in
which the shoulders jump more than :data:`MAX_JUMP_M` between two frames is
warned about: the tracker may have switched to another person.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._files import write_private
from ..demonstrations.record import FRAME_RATE_HZ
from ..errors import UsageError
from .kinect import read_azure_kinect_json
from .retarget import Gap, RetargetResult, heading_angle, retarget
from .ros4hri import read_ros4hri_bag
from .skeleton_csv import read_skeleton_csv
from .track import SkeletonTrack

__all__ = [
    "BAG_SUFFIXES",
    "FORMATS",
    "Gap",
    "RetargetResult",
    "SkeletonTrack",
    "fill_gaps",
    "identity_switches",
    "ingest_skeleton",
    "read_skeleton",
    "read_skeleton_csv",
    "write_joint_track_json",
]

FORMATS = ("auto", "csv", "azure-kinect", "ros4hri")
"""Skeleton file formats; ``auto``: a folder or :data:`BAG_SUFFIXES` is ``ros4hri``, ``.json``
``azure-kinect``, anything else ``csv``."""
BAG_SUFFIXES = (".mcap", ".db3")
"""The storage files of a ROS 2 bag (a bag is also a folder, with ``metadata.yaml``)."""
MAX_JUMP_M = 0.5
"""A shoulder midpoint moving farther than this between consecutive frames is a possible identity switch."""


# -- reading -------------------------------------------------------------------
def read_skeleton(
    path: str | Path, *, format: str = "auto", body_id: int | str | None = None,
    default_rate_hz: float = FRAME_RATE_HZ,
) -> SkeletonTrack:
    """Read a skeleton track in one of :data:`FORMATS`.

    ``format="auto"`` reads a folder or a :data:`BAG_SUFFIXES` file as a ROS 2 bag
    of ROS4HRI body tracking (:func:`.ros4hri.read_ros4hri_bag`), a ``.json``
    file as Azure Kinect body tracking output (:func:`.kinect.read_azure_kinect_json`)
    and any other as the long CSV (:func:`read_skeleton_csv`). ``body_id`` chooses
    the body of an Azure Kinect file (a whole number) or a bag (a REP-155 id);
    default: see those modules. It is refused for a CSV file.
    """
    if format not in FORMATS:
        raise UsageError(f"unknown skeleton format {format!r} (choose from {', '.join(FORMATS)})")
    path = Path(path)
    if format == "auto":
        suffix = path.suffix.lower()
        format = ("ros4hri" if path.is_dir() or suffix in BAG_SUFFIXES
                  else "azure-kinect" if suffix == ".json" else "csv")
    if format == "ros4hri":
        return read_ros4hri_bag(path, body_id=body_id, default_rate_hz=default_rate_hz)
    if format == "azure-kinect":
        if isinstance(body_id, str):
            if not body_id.strip().lstrip("-").isdigit():
                raise UsageError(f"an Azure Kinect body_id is a whole number, got {body_id!r}")
            body_id = int(body_id)
        return read_azure_kinect_json(path, body_id=body_id, default_rate_hz=default_rate_hz)
    if body_id is not None:
        raise UsageError("body_id chooses a body in an Azure Kinect file or a ROS 2 bag; a CSV track holds one person")
    return read_skeleton_csv(path, default_rate_hz=default_rate_hz)


def identity_switches(track: SkeletonTrack, max_jump_m: float = MAX_JUMP_M) -> list[int]:
    """Frame numbers at which the shoulder midpoint jumps more than ``max_jump_m`` from the frame before.

    Consecutive frames only (a gap may hide a real walk); a jump that large in
    one frame (15 m/s at 30 Hz) is more likely the tracker switching to someone else.
    """
    mid = (track.positions["left_shoulder"] + track.positions["right_shoulder"]) / 2
    with np.errstate(invalid="ignore"):
        jump = np.linalg.norm(np.diff(mid, axis=0), axis=1) > max_jump_m
    return [int(f) for f in track.frames[1:][jump]]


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
    format: str = "auto",
    body_id: int | str | None = None,
) -> RetargetResult:
    """Read a skeleton track and retarget it to Casper's arm joint angles.

    Parameters
    ----------
    path
        The skeleton file: a CSV (:mod:`.skeleton_csv`), an Azure Kinect JSON (:mod:`.kinect`)
        or a ROS 2 bag of ROS4HRI body tracking (:mod:`.ros4hri`).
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
        The frame rate if the file gives no times.
    format, body_id
        See :func:`read_skeleton`.

    Raises
    ------
    SkeletonError
        If the file is malformed (:func:`read_skeleton_csv`, :func:`.kinect.read_azure_kinect_json`,
        :func:`.ros4hri.read_ros4hri_bag`).
    ValueError
        If an argument is out of range.
    """
    if isinstance(max_gap, bool) or not isinstance(max_gap, (int, np.integer)) or max_gap < 0:
        raise ValueError(f"max_gap must be a non-negative whole number of frames, got {max_gap!r}")
    if isinstance(max_lost_fraction, bool) or not 0.0 <= float(max_lost_fraction) <= 1.0:
        raise ValueError(f"max_lost_fraction must be between 0 and 1, got {max_lost_fraction!r}")
    if not (isinstance(default_rate_hz, (int, float)) and math.isfinite(default_rate_hz) and default_rate_hz > 0):
        raise ValueError(f"default_rate_hz must be a positive number, got {default_rate_hz!r}")
    track = read_skeleton(path, format=format, body_id=body_id, default_rate_hz=default_rate_hz)
    raw = retarget(track.positions, mirror=mirror, heading=heading)
    lost = ~np.isfinite(raw).all(axis=1)
    joints, gaps = fill_gaps(raw, int(max_gap))
    joints.setflags(write=False)
    warnings = list(track.warnings)
    if not lost.all():  # whatever the heading: it is about the names
        with np.errstate(invalid="ignore"):
            facing = heading_angle(track.positions["left_shoulder"], track.positions["right_shoulder"])
        median = float(np.degrees(np.nanmedian(facing))) if np.isfinite(facing).any() else 0.0
        if median > 90.0:
            warnings.append(
                f"the shoulders face away from the sensor (median {median:.0f} degrees): are left and right "
                "named from the camera's point of view? Then swap them in the file"
            )
    switches = identity_switches(track)
    if switches:
        more = f" (and {len(switches) - 1} more)" if len(switches) > 1 else ""
        warnings.append(
            f"the shoulders jump more than {MAX_JUMP_M:g} m from frame {switches[0] - 1} to {switches[0]}{more}: "
            "is it one person throughout? The tracker may have switched to someone else"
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
        missing_joints={j: float(np.isnan(p).any(axis=1).mean()) for j, p in track.positions.items()},
    )


def write_joint_track_json(result: RetargetResult, path: str | Path) -> None:
    """Write ``result.to_dict()`` as JSON (the output of ``assistlearn ingest skeleton``)."""
    write_private(Path(path), json.dumps(result.to_dict(), allow_nan=False) + "\n")
