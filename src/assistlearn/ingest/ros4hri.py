"""ROS4HRI body tracking (REP-155) recorded in a ROS 2 bag to a skeleton track.

A ROS4HRI body tracker (``hri_fullbody``, ``hri_body_detect``) publishes each
tracked body as TF frames named by REP-155 ("Kinematic Model and Coordinate
Frames"), the body's id as suffix: the root ``body_<id>`` (origin between the
hips, x forward out of the body, z up; its parent is "the sensor frame used to
estimate the body pose"), and below it the links of the human URDF model
(``human_description``'s ``human-tpl.xacro``, spawned with a robot_state_publisher
per body): ``waist``, ``torso``, then per arm ``l_y_shoulder``, ``l_p_shoulder``,
``l_shoulder``, ``l_elbow``, ``l_wrist`` (and ``r_...``), head and legs. The
origin of the ``l_shoulder_<id>`` link (the upper arm) is the shoulder joint,
that of ``l_elbow_<id>`` (the forearm) the elbow, that of ``l_wrist_<id>`` the
wrist. Body ids are found from the frame names (``hri_msgs/IdsList`` on
``/humans/bodies/tracked`` is not needed, nor in the ``rosbags`` type store).

The arm joints are read as the NiTE joints at the same places:
``l_shoulder_<id>`` -> ``left_shoulder`` (the upper arm link starts at the
shoulder), ``l_elbow_<id>`` -> ``left_elbow`` (the forearm link starts at the
elbow), ``l_wrist_<id>`` -> ``left_hand`` (NiTE's hand joint is at the wrist),
and ``r_...`` -> ``right_...``; the body's other frames are listed in the
track's ``ignored_joints`` by their REP-155 names.

``l`` is the body's own left (the URDF puts it at +y, REP-103's left, of a body
whose x points out of its front), as NiTE's ``left``. The names can be changed
with ``frame_names`` (:data:`FRAME_NAMES` gives the keys).

Samples and times
-----------------
The track follows one body (:func:`.track.choose_body`: ``body_id``, else the
body with the most samples, then the nearest). At each stamp of its
``body_<id>`` transforms on ``/tf`` every arm joint is located in the *fixed
frame*, the parent of the body frames (one frame for all bodies), by composing
its chain of transforms (:meth:`.tfbag.TfRecord.locate`, each link within half
the median interval between those stamps). The stamps at which an arm joint is
placed with a link below ``body_<id>`` stamped then (not only static or fixed
links) are the body's samples: a robot_state_publisher drops joint
states that come faster than its ``publish_frequency`` (20 Hz by default in
ROS 2), so a 30 Hz tracker's joints come with every other image, and those
images are no samples rather than lost frames. At a sample, a joint that cannot
be placed is missing, and the frame is lost. Frame numbers follow the time:
the first sample is frame 0, and each next one is the time since the previous
sample in median intervals, rounded, at least 1, later; so the samples missing
while the body was not tracked are lost frames too, filled and reported by
:func:`.skeleton.ingest_skeleton`. Times are the stamps in seconds (ROS time).

Axes
----
The fixed frame is a camera frame in one of REP-103's two conventions: an
*optical* frame (name ending ``_optical`` or ``_optical_frame``, or
``optical=True``): x right, y down, z forward, as the Azure Kinect's; else a
body-style frame (``camera_link``, ``base_link``...): x forward, y left, z up.
The sensor frame of :mod:`.skeleton` is x to the sensor's right, y up, z away
from it, meters::

    optical:   x = x_o      y = -y_o     z = z_o
    REP-103:   x = -y_r     y = z_r      z = x_r

Both keep every point where it is (the sensor frame is left-handed, the ROS
frames right-handed): a demonstrator facing the camera has their left arm
(``l_...``) on the camera's right, at larger x, so sides map straight across
and, with ``mirror=False``, the robot's left arm follows the demonstrator's left
arm. A fixed frame that is not level (z up, or -y up for an optical frame)
tilts the body's up.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._text import listing
from ..demonstrations.record import FRAME_RATE_HZ
from ..errors import SkeletonError
from .tfbag import TF_TOPICS, TfRecord, read_tf
from .track import USED_JOINTS, FrameTimes, Samples, SkeletonTrack, build_track, choose_body

__all__ = ["FRAME_NAMES", "OPTICAL_SUFFIXES", "REP155_LINKS", "read_ros4hri_bag"]

FRAME_NAMES = {
    "body": "body_{id}",
    "left_shoulder": "l_shoulder_{id}", "left_elbow": "l_elbow_{id}", "left_hand": "l_wrist_{id}",
    "right_shoulder": "r_shoulder_{id}", "right_elbow": "r_elbow_{id}", "right_hand": "r_wrist_{id}",
}  # fmt: skip
"""The body frame and the NiTE arm joints -> REP-155 TF frame names, ``{id}`` the body id."""
REP155_LINKS = (
    "body", "waist", "torso", "r_head", "y_head", "p_head", "head",
    *(f"{side}_{link}" for side in "lr" for link in ("y_shoulder", "p_shoulder", "shoulder", "elbow", "wrist",
                                                     "y_hip", "p_hip", "hip", "knee", "ankle")),
)  # fmt: skip
"""The links of REP-155's human model (its "Kinematic Model of the Human"), each ``_<id>``-suffixed in TF."""
OPTICAL_SUFFIXES = ("_optical", "_optical_frame")
"""A fixed frame whose name ends so is a camera optical frame (REP-103, "Suffix Frames")."""
_FROM_OPTICAL = np.diag([1.0, -1.0, 1.0])
_FROM_REP103 = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
_SHOWN = 8


def _templates(frame_names: Mapping[str, str] | None) -> dict[str, str]:
    names = {**FRAME_NAMES, **(frame_names or {})}
    for key, template in names.items():
        if key not in FRAME_NAMES:
            raise ValueError(f"unknown frame_names key {key!r} (choose from {', '.join(FRAME_NAMES)})")
        if not isinstance(template, str) or template.count("{id}") != 1 or template.count("{") != 1:
            raise ValueError(f"frame_names[{key!r}] must hold '{{id}}' once and no other braces, got {template!r}")
    return names


def _missing_frames_error(path: Path, tf: TfRecord, names: dict[str, str], body: str) -> SkeletonError:
    """The needed frames of ``body`` absent from the bag, with the body's other frames as hints."""
    needed = [names[j].format(id=body) for j in USED_JOINTS]
    known = tf.frames()
    missing = [f for f in needed if f not in known]
    message = (f"no TF frame {', '.join(map(repr, missing))} for body {body} (needed: {', '.join(needed)}; "
               "REP-155 names, or give frame_names)")
    model = {f"{link}_{body}" for link in REP155_LINKS} | {names["body"].format(id=body)}
    others = sorted(f for f in known if body in f and f not in needed and f not in model)  # the model's: no typos
    hints = [f"{f!r} (did you mean {close[0]!r}?)" for f in others
             if (close := difflib.get_close_matches(f, missing, n=1, cutoff=0.75))]
    if hints or others:
        message += f"; the body's other frames: {', '.join(hints[:_SHOWN]) if hints else listing(map(repr, others), _SHOWN)}"
    return SkeletonError(message, file=path, field=TF_TOPICS[0])


def _bodies(path: Path, tf: TfRecord, names: dict[str, str], body_id: str | None) -> list[str]:
    """The ids of the bodies in the bag: ``body_<id>`` frames on /tf with at least one arm frame."""
    before, after = names["body"].split("{id}")
    pattern = re.compile(re.escape(before) + "(.+)" + re.escape(after))
    found = sorted(m.group(1) for frame in tf.moving if (m := pattern.fullmatch(frame)))
    if not found:
        raise SkeletonError(f"no body frame ({names['body'].format(id='<id>')}) on {TF_TOPICS[0]}; the frames "
                            f"there: {listing(map(repr, sorted(tf.moving)), _SHOWN) or 'none'}", file=path, field=TF_TOPICS[0])
    known = tf.frames()
    bodies = [b for b in found if any(names[j].format(id=b) in known for j in USED_JOINTS)]
    if body_id in found and body_id not in bodies:
        raise _missing_frames_error(path, tf, names, body_id)
    if not bodies:
        raise _missing_frames_error(path, tf, names, found[0])
    return bodies


def _fixed_frame(path: Path, tf: TfRecord, body_frames: list[str]) -> str:
    """The one parent of every body frame."""
    first = tf.moving[body_frames[0]]
    fixed = first.parents[0]
    for frame in body_frames:
        link = tf.moving[frame]
        other = np.flatnonzero(link.parents != fixed)
        if len(other):
            i = int(other[0])
            raise SkeletonError(
                f"{frame!r} hangs off {link.parents[i]!r} here but off {fixed!r} in {first.place(0)}: "
                "the body frames must have one parent, the sensor's frame",
                file=path, field=f"{link.place(i)}.header.frame_id")
    return fixed


def _samples(tf: TfRecord, names: dict[str, str], body: str, fixed: str,
             default_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The body's samples (module docstring): indices of its ``body_<id>`` transforms at which an arm
    joint was published, and the ``(n, 6, 3)`` arm joint positions there in the fixed frame (NaN: missing)."""
    root = names["body"].format(id=body)
    stamps = tf.moving[root].stamps
    period = float(np.median(np.diff(stamps))) if len(stamps) > 1 else 1e9 / default_rate_hz
    xyz, published = zip(*(tf.locate(names[j].format(id=body), fixed, stamps, int(period // 2), below=root)
                           for j in USED_JOINTS))
    kept = np.flatnonzero(np.any(published, axis=0))
    return kept, np.stack(xyz, axis=1)[kept]


def _unplaced_error(path: Path, tf: TfRecord, names: dict[str, str], body: str, fixed: str) -> SkeletonError:
    """No arm joint of ``body`` can be placed in ``fixed`` at any of its stamps."""
    if any(names[j].format(id=body) not in tf.frames() for j in USED_JOINTS):
        return _missing_frames_error(path, tf, names, body)
    return SkeletonError(f"no arm frame of body {body} can be placed in {fixed!r} at a stamp of "
                         f"{names['body'].format(id=body)} (their chains of transforms do not reach it then)",
                         file=path, field=TF_TOPICS[0])


def _frame_numbers(stamps: np.ndarray) -> np.ndarray:
    """Frame numbers of the samples at ``stamps`` (module docstring)."""
    if len(stamps) < 2:
        return np.zeros(len(stamps), dtype=np.int64)
    step = np.diff(stamps)
    return np.concatenate([[0], np.cumsum(np.maximum(1, np.rint(step / np.median(step))))]).astype(np.int64)


def read_ros4hri_bag(
    path: str | Path,
    *,
    body_id: str | int | None = None,
    default_rate_hz: float = FRAME_RATE_HZ,
    frame_names: Mapping[str, str] | None = None,
    optical: bool | None = None,
) -> SkeletonTrack:
    """Read the ROS4HRI body tracking of a ROS 2 bag (module docstring) as a skeleton track.

    Parameters
    ----------
    path
        A rosbag2 folder, or its ``.mcap`` or ``.db3`` file, with ``/tf`` (and ``/tf_static``).
    body_id
        The body to use (the ``<id>`` of ``body_<id>``); default: the one with the most samples.
    default_rate_hz
        The frame rate if the body has fewer than two samples.
    frame_names
        Other frame names than REP-155's, e.g. ``{"left_hand": "left_wrist_{id}"}``
        (keys of :data:`FRAME_NAMES`).
    optical
        Whether the fixed frame is a camera optical frame; default: by its name.

    Raises
    ------
    SkeletonError
        Naming the bag and, as the field, the topic, message, transform and field
        (:func:`.tfbag.read_tf`): not a bag, no ``/tf``, a NaN, no body frame,
        a needed frame absent (with the body's frames of similar names), body
        frames with different parents, arm frames that never reach the fixed frame.
    ValueError
        If ``body_id`` is not in the bag, or ``frame_names`` is malformed.
    """
    path = Path(path)
    names = _templates(frame_names)
    wanted = None if body_id is None else str(body_id)
    tf = read_tf(path)
    ids = _bodies(path, tf, names, wanted)
    fixed = _fixed_frame(path, tf, [names["body"].format(id=b) for b in ids])
    if optical is None:
        optical = fixed.lower().endswith(OPTICAL_SUFFIXES)
    to_sensor = _FROM_OPTICAL if optical else _FROM_REP103
    known = tf.frames()
    samples = {b: _samples(tf, names, b, fixed, default_rate_hz) for b in ids}
    seen = {b: dict(enumerate(xyz @ to_sensor.T)) for b, (_, xyz) in samples.items() if len(xyz)}
    if wanted in ids and wanted not in seen or not seen:
        raise _unplaced_error(path, tf, names, wanted if wanted in ids else ids[0], fixed)
    chosen, warnings = choose_body(seen, wanted, path)
    if any(names[j].format(id=chosen) not in known for j in USED_JOINTS):
        raise _missing_frames_error(path, tf, names, chosen)
    body = tf.moving[names["body"].format(id=chosen)]
    kept, _ = samples[chosen]
    numbers = _frame_numbers(body.stamps[kept])
    positions = {int(n): xyz for n, xyz in zip(numbers, seen[chosen].values())}
    times = {int(n): (int(body.stamps[i]) / 1e9, {"field": f"{body.place(i)}.header.stamp"})
             for n, i in zip(numbers, kept)}
    used = {template.format(id=chosen) for template in names.values()}
    suffix = f"_{chosen}"
    ignored = tuple(sorted(f.removesuffix(suffix) for f in known if f.endswith(suffix) and f not in used))
    return build_track(path, Samples.of_frames(positions, positions), FrameTimes.of(times),
                       default_rate_hz=default_rate_hz,
                       frame_field=f"{TF_TOPICS[0]}.{names['body'].format(id=chosen)}.header.stamp",
                       ignored_joints=ignored, warnings=tuple(warnings))
