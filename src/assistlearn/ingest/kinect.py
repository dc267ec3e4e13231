"""Azure Kinect Body Tracking SDK output (JSON) to a skeleton track.

The file is what the SDK's ``offline_processor`` sample writes for a recording
(``offline_processor recording.mkv skeleton.json``)::

    {"k4abt_sdk_version": "1.1.2", "source_file": "recording.mkv",
     "joint_names": ["PELVIS", "SPINE_NAVEL", ...],         # the order of each body's joint_positions
     "bone_list": [...],
     "frames": [{"timestamp_usec": 266666, "frame_id": 0, "num_bodies": 1,
                 "bodies": [{"body_id": 1,
                             "joint_positions": [[x, y, z], ...],     # millimeters, one per joint name
                             "joint_orientations": [[w, x, y, z], ...]}]},
                ...]}

Only ``joint_names``, ``frames``, ``timestamp_usec``, ``bodies``, ``body_id``
and ``joint_positions`` are read (``frame_id`` too when the frames have it: a
frame number missing in between is a lost frame); orientations are not needed.
A frame without the chosen body is a lost frame.

Axes
----
Positions are in the depth camera's frame: millimeters, x to the right (seen
from the camera, the image's right), y down, z forward, away from the camera.
The sensor frame of :mod:`.skeleton` is x to the sensor's right, y up, z away
from it, meters, so::

    x = x_k / 1000        y = -y_k / 1000        z = z_k / 1000

Only y turns over: the camera's frame is right-handed and the sensor frame,
OpenNI's, left-handed; a point on the camera's right stays on its right, so
nothing is mirrored.

Sides and joints
----------------
The SDK names joints by the body's own sides (its joint figure; only the
display of its 3D viewer is mirrored), as OpenNI/NiTE does: ``SHOULDER_LEFT``
is the demonstrator's left shoulder, which, facing the camera, has the larger
x. So no side is swapped and, with ``mirror=False``, the robot's left arm
follows the demonstrator's left arm. The NiTE names are :data:`JOINT_MAP`'s:
``WRIST_LEFT`` is ``left_hand`` (NiTE's hand joint is at the wrist; the SDK's
``HAND_LEFT`` lies beyond it, in the palm, and would make the forearm longer
and bend with the hand), and ``SPINE_NAVEL`` is ``torso`` (NiTE's torso joint
is the middle of the trunk, at the navel; ``PELVIS`` is the hips' centre). The
retargeting uses the six arm joints only.

Bodies
------
The SDK tracks everyone in view, each with a ``body_id``. One body is used for
the whole file (:func:`.track.choose_body`): ``body_id`` if given, else the
body present in the most frames (the demonstrator is the one the recording is
of; an onlooker or a passer-by is in part of it); if several are equally
frequent, the nearest to the sensor (the smallest median depth of its
shoulders' midpoint), then the smallest id. The
track's warnings name the other bodies seen. The SDK gives a person it lost and
found again a new id: the demonstrator's track is then split between two ids,
and the frames of the other one count as lost.
"""

from __future__ import annotations

import difflib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._files import read_text
from .._syntax import JSONProblem, parse_json
from ..demonstrations.record import FRAME_RATE_HZ
from ..errors import SkeletonError
from .track import USED_JOINTS, FrameTimes, Samples, SkeletonTrack, Where, build_track, choose_body

__all__ = ["AZURE_KINECT_JOINTS", "JOINT_MAP", "read_azure_kinect_json"]

AZURE_KINECT_JOINTS = (
    "PELVIS", "SPINE_NAVEL", "SPINE_CHEST", "NECK", "CLAVICLE_LEFT", "SHOULDER_LEFT", "ELBOW_LEFT", "WRIST_LEFT",
    "HAND_LEFT", "HANDTIP_LEFT", "THUMB_LEFT", "CLAVICLE_RIGHT", "SHOULDER_RIGHT", "ELBOW_RIGHT", "WRIST_RIGHT",
    "HAND_RIGHT", "HANDTIP_RIGHT", "THUMB_RIGHT", "HIP_LEFT", "KNEE_LEFT", "ANKLE_LEFT", "FOOT_LEFT", "HIP_RIGHT",
    "KNEE_RIGHT", "ANKLE_RIGHT", "FOOT_RIGHT", "HEAD", "NOSE", "EYE_LEFT", "EAR_LEFT", "EYE_RIGHT", "EAR_RIGHT",
)  # fmt: skip
"""The SDK's 32 joints (``k4abt_joint_id_t``), in its order."""
JOINT_MAP = {
    "SHOULDER_LEFT": "left_shoulder", "ELBOW_LEFT": "left_elbow", "WRIST_LEFT": "left_hand",
    "SHOULDER_RIGHT": "right_shoulder", "ELBOW_RIGHT": "right_elbow", "WRIST_RIGHT": "right_hand",
    "SPINE_NAVEL": "torso", "NECK": "neck", "HEAD": "head",
    "HIP_LEFT": "left_hip", "KNEE_LEFT": "left_knee", "FOOT_LEFT": "left_foot",
    "HIP_RIGHT": "right_hip", "KNEE_RIGHT": "right_knee", "FOOT_RIGHT": "right_foot",
}  # fmt: skip
"""Azure Kinect joint -> the OpenNI/NiTE joint at the same place (module docstring)."""
_NEEDED = {kinect: nite for kinect, nite in JOINT_MAP.items() if nite in USED_JOINTS}
_TO_SENSOR = np.array([1.0, -1.0, 1.0]) / 1000.0


def _fail(path: Path, message: str, field: str) -> SkeletonError:
    return SkeletonError(message, file=path, field=field)


def _get(path: Path, obj: Any, key: str, where: str, kind: type, what: str) -> Any:
    """``obj[key]``, which must be a ``kind``; errors name ``where.key``."""
    name = f"{where}.{key}" if where else key
    if not isinstance(obj, dict):
        raise _fail(path, f"expected an object, got {json.dumps(obj)[:40]}", where or "(top level)")
    if key not in obj:
        raise _fail(path, f"missing (expected {what})", name)
    value = obj[key]
    if not isinstance(value, kind) or isinstance(value, bool):
        raise _fail(path, f"expected {what}, got {json.dumps(value)[:40]}", name)
    return value


def _number(path: Path, value: Any, field: str) -> float:
    if value is None:  # the SDK's JSON writer turns NaN into null
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, f"{json.dumps(value)[:40]} is not a number", field)
    if math.isinf(value):
        raise _fail(path, f"{value} is not a finite number", field)
    return float(value)


def _joint_columns(path: Path, data: dict) -> tuple[dict[str, int], int, tuple[str, ...]]:
    """``{NiTE arm joint: index in joint_positions}``, the number of joints, and the ignored names."""
    names = _get(path, data, "joint_names", "", list, "a list of the SDK's joint names")
    index: dict[str, int] = {}
    for i, name in enumerate(names):
        field = f"joint_names[{i}]"
        if not isinstance(name, str):
            raise _fail(path, f"expected a joint name, got {json.dumps(name)[:40]}", field)
        if name in index:
            raise _fail(path, f"{name!r} is also joint_names[{index[name]}]", field)
        if name not in AZURE_KINECT_JOINTS:
            close = difflib.get_close_matches(name, AZURE_KINECT_JOINTS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _fail(path, f"unknown Azure Kinect joint {name!r}{hint}", field)
        index[name] = i
    missing = [k for k in _NEEDED if k not in index]
    if missing:
        raise _fail(path, f"no {', '.join(missing)} (needed: {', '.join(_NEEDED)})", "joint_names")
    ignored = tuple(sorted(JOINT_MAP.get(n, n) for n in names if n not in _NEEDED))
    return {nite: index[k] for k, nite in _NEEDED.items()}, len(names), ignored


def _body(path: Path, body: Any, where: str, columns: dict[str, int], n_joints: int) -> tuple[int, np.ndarray]:
    """A body's id and its ``(6, 3)`` arm joint positions in the sensor frame (rows in USED_JOINTS order)."""
    body_id = _get(path, body, "body_id", where, int, "an integer id")
    joints = _get(path, body, "joint_positions", where, list, f"a list of {n_joints} [x, y, z] positions")
    if len(joints) != n_joints:
        raise _fail(path, f"{len(joints)} positions for {n_joints} joint_names", f"{where}.joint_positions")
    out = np.empty((len(USED_JOINTS), 3))
    for row, joint in enumerate(USED_JOINTS):
        field = f"{where}.joint_positions[{columns[joint]}]"
        xyz = joints[columns[joint]]
        if not isinstance(xyz, list) or len(xyz) != 3:
            raise _fail(path, f"expected [x, y, z] for {joint}, got {json.dumps(xyz)[:40]}", field)
        out[row] = [_number(path, v, f"{field}[{k}]") for k, v in enumerate(xyz)]
    return body_id, out * _TO_SENSOR


def read_azure_kinect_json(
    path: str | Path, *, body_id: int | None = None, default_rate_hz: float = FRAME_RATE_HZ
) -> SkeletonTrack:
    """Read the Azure Kinect Body Tracking SDK's JSON (module docstring) as a skeleton track.

    Parameters
    ----------
    path
        The JSON file written by the SDK's ``offline_processor``.
    body_id
        The body to use; default: the one in most frames (module docstring).
    default_rate_hz
        The frame rate if fewer than two frames have a timestamp (never, for the SDK's files).

    Raises
    ------
    SkeletonError
        Naming the file and the field as a path into the JSON, e.g.
        ``frames[12].bodies[0].joint_positions[6][1]``: unreadable file, not
        JSON, a missing key, an unknown or repeated joint name, a needed joint
        absent, a value that is not a number, a repeated frame id or body id,
        timestamps that go backward.
    ValueError
        If ``body_id`` is not in the file.
    """
    path = Path(path)
    try:
        data = parse_json(read_text(path, error=SkeletonError, encoding="utf-8-sig"))
    except JSONProblem as exc:
        column = "" if exc.column is None else f", column {exc.column}"
        raise SkeletonError(f"not valid JSON ({exc.problem}{column})", file=path, line=exc.line) from None
    if isinstance(data, dict) and "joints" in data and "report" in data:
        raise SkeletonError("this is a robot joint track written by 'assistlearn ingest skeleton', not a skeleton "
                            "track", file=path)
    if not isinstance(data, dict):
        raise _fail(path, "expected an object with 'joint_names' and 'frames' (Azure Kinect body tracking output)",
                    "(top level)")
    columns, n_joints, ignored = _joint_columns(path, data)
    frames = _get(path, data, "frames", "", list, "a list of frames")
    if not frames:
        raise _fail(path, "no frames", "frames")
    with_ids = isinstance(frames[0], dict) and "frame_id" in frames[0]
    numbers: dict[int, int] = {}
    times: dict[int, tuple[float, Where]] = {}
    bodies: dict[int, dict[int, np.ndarray]] = {}
    for i, frame in enumerate(frames):
        where = f"frames[{i}]"
        number = _get(path, frame, "frame_id", where, int, "an integer (frames[0] has one)") if with_ids else i
        if number in numbers:
            raise _fail(path, f"frame_id {number} is also frames[{numbers[number]}]'s", f"{where}.frame_id")
        numbers[number] = i
        stamp = _number(path, _get(path, frame, "timestamp_usec", where, (int, float), "microseconds"),
                        f"{where}.timestamp_usec")
        if not math.isnan(stamp):
            times[number] = (stamp / 1e6, {"field": f"{where}.timestamp_usec"})
        in_frame: set[int] = set()
        for k, body in enumerate(_get(path, frame, "bodies", where, list, "a list of bodies")):
            bid, xyz = _body(path, body, f"{where}.bodies[{k}]", columns, n_joints)
            if bid in in_frame:
                raise _fail(path, f"body_id {bid} is twice in this frame", f"{where}.bodies[{k}].body_id")
            in_frame.add(bid)
            bodies.setdefault(bid, {})[number] = xyz
    chosen, warnings = choose_body(bodies, body_id, path)
    track = bodies.get(chosen, {}) if chosen is not None else {}
    return build_track(path, Samples.of_frames(numbers, track), FrameTimes.of(times), default_rate_hz=default_rate_hz,
                       frame_field="frames.frame_id" if with_ids else "frames",
                       ignored_joints=ignored, warnings=tuple(warnings))
