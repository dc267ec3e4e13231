"""Video frames to a skeleton CSV with MediaPipe Pose, so a webcam can stand in for a depth sensor.

An optional extra: ``pip install 'assistlearn[video]'`` (MediaPipe 0.10.21, the
last release whose legacy ``mp.solutions.pose`` ships its pose model in the
wheel, so nothing is downloaded at run time; OpenCV comes with it and reads the
video files). MediaPipe is imported only when a function here needs it.

The output is the long CSV that :func:`assistlearn.ingest.skeleton.ingest_skeleton`
reads (``frame,joint,x,y,z,time``), one row per frame and joint for the seven
joints of :data:`VIDEO_JOINTS`, with empty ``x, y, z`` where the joint was not
seen, which the reader treats as lost tracking.

Landmarks
---------
MediaPipe's own sides are the subject's, as are OpenNI's, so the names map
directly: ``LEFT_SHOULDER -> left_shoulder``, ``LEFT_ELBOW -> left_elbow``,
``LEFT_WRIST -> left_hand`` and the same for ``RIGHT``. ``torso`` is the
midpoint of the shoulders' midpoint and the hips' midpoint (written when both
shoulders are seen; the hips' midpoint is MediaPipe's world origin, so it is
defined even when the hips are out of the picture). A joint whose landmark
``visibility`` is below ``min_visibility`` is written as missing; so are all
joints of a frame in which no person is detected.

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

from ..errors import AssistlearnError

__all__ = [
    "VIDEO_JOINTS",
    "VideoError",
    "frames_to_skeleton_csv",
    "pose_from_frames",
    "read_video_frames",
    "video_rate_hz",
    "video_to_skeleton_csv",
    "write_skeleton_csv",
]

Position = tuple[float, float, float]
FramePose = dict[str, "Position | None"]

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
_INSTALL_HINT = "pip install 'assistlearn[video]'"
_DEFAULT_RATE_HZ = 30.0


class VideoError(AssistlearnError):
    """A video file cannot be opened or decoded."""


def _mediapipe() -> Any:
    try:
        import mediapipe as mp
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(f"pose from video needs MediaPipe, an optional extra: {_INSTALL_HINT}") from exc
    if not hasattr(mp, "solutions") or not hasattr(mp.solutions, "pose"):  # pragma: no cover
        raise ImportError(
            f"this MediaPipe ({getattr(mp, '__version__', '?')}) has no mp.solutions.pose; "
            f"install the pinned version: {_INSTALL_HINT}"
        )
    return mp


def _cv2() -> Any:
    try:
        import cv2
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(f"reading video files needs OpenCV, installed with the video extra: {_INSTALL_HINT}") from exc
    return cv2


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
    result: Any, landmark_index: Any, *, min_visibility: float, mirrored: bool, depth_m: float
) -> FramePose:
    pose: FramePose = dict.fromkeys(VIDEO_JOINTS)
    world = result.pose_world_landmarks
    if world is None:
        return pose
    marks = world.landmark
    sx = -1.0 if mirrored else 1.0

    def sensor(name: str) -> Position:
        m = marks[landmark_index[name]]
        return (sx * float(m.x), -float(m.y), float(m.z) + depth_m)

    def seen(name: str) -> bool:
        m = marks[landmark_index[name]]
        return float(m.visibility) >= min_visibility and all(math.isfinite(v) for v in (m.x, m.y, m.z))

    for joint, name in _LANDMARKS.items():
        if mirrored:  # MediaPipe's LEFT is the subject's right in a mirror image
            name = name.replace("LEFT", "@").replace("RIGHT", "LEFT").replace("@", "RIGHT")
        if seen(name):
            pose[joint] = sensor(name)
    ls, rs = pose["left_shoulder"], pose["right_shoulder"]
    if ls is not None and rs is not None:
        hips = np.mean([sensor(h) for h in _HIPS], axis=0)
        shoulders = (np.asarray(ls) + np.asarray(rs)) / 2
        pose["torso"] = tuple(float(v) for v in (shoulders + hips) / 2)  # type: ignore[assignment]
    return pose


def pose_from_frames(
    frames: Iterable[np.ndarray],
    *,
    rate_hz: float = _DEFAULT_RATE_HZ,
    min_visibility: float = 0.5,
    static_image_mode: bool = False,
    min_detection_confidence: float = 0.5,
    min_tracking_confidence: float = 0.5,
    smooth_landmarks: bool = True,
    mirrored: bool = False,
    depth_m: float = 2.0,
) -> list[FramePose]:
    """The skeleton joints of each RGB frame, in the sensor frame (module docstring).

    Parameters
    ----------
    frames
        RGB images, ``uint8`` arrays of shape ``(height, width, 3)``, in order
        (OpenCV's frames are BGR: see :func:`read_video_frames`).
    rate_hz
        The frame rate; MediaPipe's landmark smoothing in video mode is given
        these timestamps.
    min_visibility
        Landmarks MediaPipe rates less visible than this (0-1) are missing.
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
    One ``{joint: (x, y, z) or None}`` per frame for :data:`VIDEO_JOINTS`.
    """
    rate = _check_rate(rate_hz)
    if not 0.0 <= min_visibility <= 1.0:
        raise ValueError(f"min_visibility must be in [0, 1], got {min_visibility!r}")
    if not math.isfinite(depth_m):
        raise ValueError(f"depth_m must be finite, got {depth_m!r}")
    mp = _mediapipe()
    landmark_index = {lm.name: lm.value for lm in mp.solutions.pose.PoseLandmark}
    poses: list[FramePose] = []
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
            poses.append(
                _frame_pose(result, landmark_index, min_visibility=min_visibility, mirrored=mirrored, depth_m=depth_m)
            )
    return poses


def write_skeleton_csv(poses: Iterable[FramePose], csv_path: str | Path, *, rate_hz: float = _DEFAULT_RATE_HZ) -> int:
    """Write per-frame poses as the skeleton CSV (frames numbered from 0); the number of frames."""
    rate = _check_rate(rate_hz)
    path = Path(csv_path)
    n = 0
    with path.open("w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(["frame", "joint", "x", "y", "z", "time"])
        for frame, pose in enumerate(poses):
            time = f"{frame / rate:.6f}"
            for joint in VIDEO_JOINTS:
                xyz = pose.get(joint)
                values = ["", "", ""] if xyz is None else [f"{v:.5f}" for v in xyz]
                writer.writerow([frame, joint, *values, time])
            n += 1
    return n


def frames_to_skeleton_csv(
    frames: Iterable[np.ndarray], csv_path: str | Path, rate_hz: float = _DEFAULT_RATE_HZ, **options: Any
) -> int:
    """Pose of each RGB frame (:func:`pose_from_frames`, ``options``) written as a skeleton CSV; the frame count."""
    poses = pose_from_frames(frames, rate_hz=rate_hz, **options)
    return write_skeleton_csv(poses, csv_path, rate_hz=rate_hz)


def video_rate_hz(video_path: str | Path) -> float | None:
    """The frame rate a video file declares, or None if it declares none."""
    cv2 = _cv2()
    path = Path(video_path)
    if not path.is_file():
        raise VideoError("no such file", file=path)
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
    cv2 = _cv2()
    path = Path(video_path)
    if not path.is_file():
        raise VideoError("no such file", file=path)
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
) -> int:
    """A video file to a skeleton CSV; the number of frames.

    ``rate_hz`` defaults to the rate the file declares (30 if none).
    ``options`` go to :func:`pose_from_frames`. A video with no decodable frame
    is a :class:`VideoError`.
    """
    rate = rate_hz if rate_hz is not None else (video_rate_hz(video_path) or _DEFAULT_RATE_HZ)
    n = frames_to_skeleton_csv(read_video_frames(video_path), csv_path, rate, **options)
    if n == 0:
        Path(csv_path).unlink(missing_ok=True)
        raise VideoError("no frame could be decoded", file=video_path)
    return n
