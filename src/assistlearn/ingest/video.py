"""Video frames to a skeleton CSV with MediaPipe Pose, so a webcam can stand in for a depth sensor.

An optional extra: ``pip install 'assistlearn[video]'`` (MediaPipe 0.10.21, the
last release whose legacy ``mp.solutions.pose`` ships its pose model in the
wheel, so nothing is downloaded at run time; OpenCV comes with it and reads the
video files). MediaPipe is imported only when a function here needs it.

The output is the long CSV that :func:`assistlearn.ingest.skeleton.ingest_skeleton`
reads (``frame,joint,x,y,z,time,visibility``), one row per frame and joint for
the seven joints of :data:`VIDEO_JOINTS`, with empty ``x, y, z`` where the joint
is missing, which the reader treats as lost tracking.

Landmarks
---------
MediaPipe's own sides are the subject's, as are OpenNI's, so the names map
directly: ``LEFT_SHOULDER -> left_shoulder``, ``LEFT_ELBOW -> left_elbow``,
``LEFT_WRIST -> left_hand`` and the same for ``RIGHT``. ``torso`` is the
midpoint of the shoulders' midpoint and the hips' midpoint (written when both
shoulders are; the hips' midpoint is MediaPipe's world origin, so it is
defined even when the hips are out of the picture). All joints of a frame in
which no person is detected are written as missing.

Seen, estimated, lost
---------------------
MediaPipe places all its landmarks whenever it finds a person, and rates each
with a ``visibility`` (0-1, how likely it is visible rather than hidden or
outside the picture). A landmark at least ``min_visibility`` visible (default
0.5, MediaPipe's own drawing threshold) is *seen*. The others are treated by
joint group:

- **shoulders** must be seen, or they are written as missing and the frame is
  lost: they set the body frame of both arms, so a wrong shoulder would tilt
  all six angles; and with the demonstrator facing the camera they are seen
  (visibility 0.998 in the test photo).
- **elbows and wrists** keep MediaPipe's estimate (``keep_estimated=True``,
  the default) and are reported as estimated, *occluded* when inside the
  picture and *off the picture* when outside (the legacy API does not set
  ``presence``, so this is read from the image landmark's position). Filmed
  from the waist up, the wrists are routinely below the threshold (0.13 and
  0.32 in the test photo, hands at the bottom edge and behind a helmet); a
  missing wrist would lose the whole frame, both arms, and the skeleton reader
  would put its own guess there instead (interpolated, held or rest pose),
  one made without the picture. With ``keep_estimated=False`` they are
  written as missing.

:class:`.video_report.VideoPoses` reports each arm joint's share of frames
seen, estimated and lost, with advice. The CSV's ``visibility`` column keeps
MediaPipe's value per joint (the skeleton reader ignores it).

Axes
----
The positions are MediaPipe's *world* landmarks (``pose_world_landmarks``):
meters, origin at the center between the hips, and axes along the image's:
``x`` to the image's right, ``y`` down the image, ``z`` away from the camera
(smaller is nearer; the nose of a subject facing the camera has negative ``z``).
The sensor frame of :mod:`.skeleton` is x to the sensor's right, y up, z away
from the sensor. For an ordinary (non-mirrored) camera the image's right is the
camera's right, so::

    x_sensor = x_mp        y_sensor = -y_mp        z_sensor = z_mp + depth_m

``depth_m`` (default 2 m) only places the hips at a plausible distance in front
of the "sensor"; the retargeting uses differences of positions only, so it
changes no angle. With the demonstrator facing the camera their left shoulder
then has the larger x, as the skeleton reader expects.

A *mirrored* video (a selfie preview saved as is, where the subject's left hand
appears on the image's left) shows the mirror image of the subject: MediaPipe
then names the subject's real right side ``LEFT``, and its x is reflected.
``mirrored=True`` undoes both (negates x and swaps left and right), giving the
same CSV as the unmirrored video.

MediaPipe's depth (``z``) from one camera is an estimate, much less accurate
than x and y; the shoulder angle of an arm raised forward depends on it.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .._files import open_private
from ..errors import AssistlearnError, MissingExtraError, require
from .video_report import ARM_JOINTS, SHOULDERS, FramePose, JointStatus, Position, VideoPoses

__all__ = [
    "VIDEO_JOINTS",
    "JointStatus",
    "VideoError",
    "VideoPoses",
    "frames_to_skeleton_csv",
    "pose_from_frames",
    "read_video_frames",
    "video_rate_hz",
    "video_to_skeleton_csv",
    "write_skeleton_csv",
]

VIDEO_JOINTS = ("torso", "left_shoulder", "left_elbow", "left_hand", "right_shoulder", "right_elbow", "right_hand")
"""The joints written, in this order, for every frame."""

_LANDMARKS = {
    "left_shoulder": "LEFT_SHOULDER",
    "left_elbow": "LEFT_ELBOW",
    "left_hand": "LEFT_WRIST",
    "right_shoulder": "RIGHT_SHOULDER",
    "right_elbow": "RIGHT_ELBOW",
    "right_hand": "RIGHT_WRIST",
}
"""OpenNI joint name -> MediaPipe ``PoseLandmark`` name (both the subject's own sides)."""

_HIPS = ("LEFT_HIP", "RIGHT_HIP")
_DEFAULT_RATE_HZ = 30.0


class VideoError(AssistlearnError):
    """A video file cannot be opened or decoded."""


def _mediapipe() -> Any:
    mp = require("mediapipe", "video", "video pose")
    if not hasattr(mp, "solutions") or not hasattr(mp.solutions, "pose"):  # pragma: no cover
        version = getattr(mp, "__version__", "?")
        raise MissingExtraError("mediapipe", "video", f"video pose (MediaPipe {version} has no mp.solutions.pose)")
    return mp


def _cv2() -> Any:
    return require("cv2", "video", "video input")


def _video_file(video_path: str | Path) -> Path:
    path = Path(video_path)
    if not path.exists():
        raise VideoError("no such file", file=path)
    if not path.is_file():
        raise VideoError("not a video file (a folder or a device)", file=path)
    return path


def _check_frame(frame: Any, index: int) -> np.ndarray:
    image = np.asarray(frame)
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 1 or image.shape[1] < 1:
        raise ValueError(f"frame {index}: expected an RGB image of shape (height, width, 3), got {image.shape}")
    if image.dtype != np.uint8:
        raise ValueError(f"frame {index}: expected uint8 pixels, got {image.dtype}")
    return np.ascontiguousarray(image)


def _check_rate(rate_hz: float) -> float:
    rate = float(rate_hz)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate_hz must be a positive number, got {rate_hz!r}")
    return rate


def _frame_pose(
    result: Any, landmark_index: Any, *, min_visibility: float, keep_estimated: bool, mirrored: bool, depth_m: float
) -> tuple[FramePose, list[str], list[float]]:
    """A frame's pose, and per arm joint its status and visibility (module docstring)."""
    pose: FramePose = dict.fromkeys(VIDEO_JOINTS)
    world = result.pose_world_landmarks
    if world is None:
        return pose, [JointStatus.NO_PERSON.value] * len(ARM_JOINTS), [math.nan] * len(ARM_JOINTS)
    marks = world.landmark
    image = result.pose_landmarks.landmark if result.pose_landmarks is not None else None
    sx = -1.0 if mirrored else 1.0

    def sensor(name: str) -> Position:
        m = marks[landmark_index[name]]
        return (sx * float(m.x), -float(m.y), float(m.z) + depth_m)

    status, visibility = [], []
    for joint in ARM_JOINTS:
        name = _LANDMARKS[joint]
        if mirrored:  # MediaPipe's LEFT is the subject's right in a mirror image
            name = name.replace("LEFT", "@").replace("RIGHT", "LEFT").replace("@", "RIGHT")
        m = marks[landmark_index[name]]
        at = image[landmark_index[name]] if image is not None else None
        inside = at is None or (0.0 <= at.x <= 1.0 and 0.0 <= at.y <= 1.0)  # normalized image coordinates
        seen = float(m.visibility) >= min_visibility
        status.append((JointStatus.SEEN if seen else JointStatus.OCCLUDED if inside else JointStatus.OFF_FRAME).value)
        visibility.append(float(m.visibility))
        keep = seen or (keep_estimated and joint not in SHOULDERS)
        if keep and all(math.isfinite(v) for v in (m.x, m.y, m.z)):
            pose[joint] = sensor(name)
    ls, rs = pose["left_shoulder"], pose["right_shoulder"]
    if ls is not None and rs is not None:
        hips = np.mean([sensor(h) for h in _HIPS], axis=0)
        shoulders = (np.asarray(ls) + np.asarray(rs)) / 2
        pose["torso"] = tuple(float(v) for v in (shoulders + hips) / 2)  # type: ignore[assignment]
    return pose, status, visibility


def pose_from_frames(
    frames: Iterable[np.ndarray],
    *,
    rate_hz: float = _DEFAULT_RATE_HZ,
    min_visibility: float = 0.5,
    keep_estimated: bool = True,
    static_image_mode: bool = False,
    min_detection_confidence: float = 0.5,
    min_tracking_confidence: float = 0.5,
    smooth_landmarks: bool = True,
    mirrored: bool = False,
    depth_m: float = 2.0,
) -> VideoPoses:
    """The skeleton joints of each RGB frame, in the sensor frame, and how well they were seen (module docstring).

    Parameters
    ----------
    frames
        RGB images, ``uint8`` arrays of shape ``(height, width, 3)``, in order
        (OpenCV's frames are BGR: see :func:`read_video_frames`).
    rate_hz
        The frame rate; MediaPipe's landmark smoothing in video mode is given
        these timestamps.
    min_visibility
        Landmarks MediaPipe rates at least this visible (0-1) are seen; a
        shoulder less visible is missing.
    keep_estimated
        True (default): an elbow or wrist less visible keeps MediaPipe's
        estimate, reported as estimated; False: it is missing.
    static_image_mode
        False (default): a video, tracked from frame to frame; True: each frame
        on its own (slower, no smoothing).
    min_detection_confidence, min_tracking_confidence, smooth_landmarks
        Passed to ``mediapipe.solutions.pose.Pose``.
    mirrored
        The video is mirrored (a selfie view): undo it (module docstring).
    depth_m
        Added to z: the hips' distance from the camera, meters.

    Returns
    -------
    VideoPoses
        ``poses``: one ``{joint: (x, y, z) or None}`` per frame for
        :data:`VIDEO_JOINTS`; per arm joint its status and visibility; ``report()``.
    """
    rate = _check_rate(rate_hz)
    if not 0.0 <= min_visibility <= 1.0:
        raise ValueError(f"min_visibility must be in [0, 1], got {min_visibility!r}")
    if not math.isfinite(depth_m):
        raise ValueError(f"depth_m must be finite, got {depth_m!r}")
    mp = _mediapipe()
    landmark_index = {lm.name: lm.value for lm in mp.solutions.pose.PoseLandmark}
    poses: list[FramePose] = []
    status: list[list[str]] = []
    visibility: list[list[float]] = []
    with mp.solutions.pose.Pose(
        static_image_mode=static_image_mode,
        model_complexity=1,  # the one landmark model in the wheel; 0 and 2 are downloaded
        smooth_landmarks=smooth_landmarks,
        enable_segmentation=False,
        min_detection_confidence=min_detection_confidence,
        min_tracking_confidence=min_tracking_confidence,
    ) as estimator:
        last_us = -1
        for i, frame in enumerate(frames):
            image = _check_frame(frame, i)
            # The legacy API stamps frames at a fixed 30 fps; give it the real
            # times (strictly increasing microseconds) for its smoothing filter.
            stamp_us = max(round(i * 1e6 / rate), last_us + 1)
            last_us = stamp_us
            if hasattr(estimator, "_simulated_timestamp"):
                estimator._simulated_timestamp = stamp_us - 33333
            result = estimator.process(image)
            pose, seen, vis = _frame_pose(result, landmark_index, min_visibility=min_visibility,
                                          keep_estimated=keep_estimated, mirrored=mirrored, depth_m=depth_m)
            poses.append(pose)
            status.append(seen)
            visibility.append(vis)
    shape = (len(poses), len(ARM_JOINTS))
    return VideoPoses(tuple(poses), np.array(status, dtype=str).reshape(shape),
                      np.array(visibility, dtype=float).reshape(shape), float(min_visibility), bool(keep_estimated))


def write_skeleton_csv(
    poses: VideoPoses | Iterable[FramePose], csv_path: str | Path, *, rate_hz: float = _DEFAULT_RATE_HZ
) -> int:
    """Write per-frame poses as the skeleton CSV (frames numbered from 0); the number of frames.

    The columns are ``frame,joint,x,y,z,time,visibility``; ``visibility`` is
    MediaPipe's for the arm joints of a :class:`VideoPoses`, else empty.
    """
    rate = _check_rate(rate_hz)
    path = Path(csv_path)
    visibility = poses.visibility if isinstance(poses, VideoPoses) else None
    n = 0
    with open_private(path, "w") as out:  # a person's movements: 0600
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(["frame", "joint", "x", "y", "z", "time", "visibility"])
        for frame, pose in enumerate(poses.poses if isinstance(poses, VideoPoses) else poses):
            time = f"{frame / rate:.6f}"
            for joint in VIDEO_JOINTS:
                xyz = pose.get(joint)
                values = ["", "", ""] if xyz is None else [f"{v:.5f}" for v in xyz]
                known = visibility is not None and joint in ARM_JOINTS
                vis = visibility[frame, ARM_JOINTS.index(joint)] if known else math.nan
                writer.writerow([frame, joint, *values, time, "" if math.isnan(vis) else f"{vis:.3f}"])
            n += 1
    return n


def frames_to_skeleton_csv(
    frames: Iterable[np.ndarray], csv_path: str | Path, rate_hz: float = _DEFAULT_RATE_HZ, **options: Any
) -> VideoPoses:
    """Pose of each RGB frame (:func:`pose_from_frames`, ``options``) written as a skeleton CSV; the poses.

    ``report()`` of the result says how well each arm joint was seen.
    """
    poses = pose_from_frames(frames, rate_hz=rate_hz, **options)
    write_skeleton_csv(poses, csv_path, rate_hz=rate_hz)
    return poses


def video_rate_hz(video_path: str | Path) -> float | None:
    """The frame rate a video file declares, or None if it declares none."""
    path = _video_file(video_path)
    cv2 = _cv2()
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            raise VideoError("cannot open the video (unknown format or codec)", file=path)
        rate = float(capture.get(cv2.CAP_PROP_FPS) or 0.0)
    finally:
        capture.release()
    return rate if math.isfinite(rate) and 0 < rate < 1000 else None


def read_video_frames(video_path: str | Path) -> Iterator[np.ndarray]:
    """The frames of a video file as RGB ``uint8`` arrays, decoded one at a time with OpenCV."""
    path = _video_file(video_path)
    cv2 = _cv2()
    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        capture.release()
        raise VideoError("cannot open the video (unknown format or codec)", file=path)

    def frames() -> Iterator[np.ndarray]:
        try:
            while True:
                ok, bgr = capture.read()
                if not ok:
                    return
                if bgr.ndim == 2:
                    yield cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB)
                else:
                    yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        finally:
            capture.release()

    return frames()


def video_to_skeleton_csv(
    video_path: str | Path, csv_path: str | Path, *, rate_hz: float | None = None, **options: Any
) -> VideoPoses:
    """A video file to a skeleton CSV; the poses (:func:`frames_to_skeleton_csv`).

    ``rate_hz`` defaults to the rate the file declares (30 if none).
    ``options`` go to :func:`pose_from_frames`. A video with no decodable frame
    is a :class:`VideoError`.
    """
    # A missing file first (the cheapest mistake to fix), then both extras' modules before
    # the video is opened.
    _video_file(video_path)
    _mediapipe()
    rate = rate_hz if rate_hz is not None else (video_rate_hz(video_path) or _DEFAULT_RATE_HZ)
    poses = frames_to_skeleton_csv(read_video_frames(video_path), csv_path, rate, **options)
    if poses.n_frames == 0:
        Path(csv_path).unlink(missing_ok=True)
        raise VideoError("no frame could be decoded", file=video_path)
    return poses
