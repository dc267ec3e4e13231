"""Video frames -> skeleton CSV with MediaPipe Pose (the ``video`` extra), read back by the skeleton reader.

These run the real MediaPipe model on a real photograph (scikit-image's
``astronaut``, an upper body facing the camera, bundled in its wheel), with the
default settings unless a test is about a setting. They are not skipped when
MediaPipe is missing: the ``video`` extra is part of the test environment.

The photo is cut at the waist, like a caregiver filmed from the waist up: the
astronaut's left arm is behind a helmet and the hands are at the bottom edge.
MediaPipe rates the shoulders 0.998 visible, the elbows 0.33 (left) and 0.76
(right), the wrists 0.13 (left) and 0.32 (right): below the default 0.5.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from typer.testing import CliRunner

from assistlearn.casper import ARM_JOINT_LIMITS
from assistlearn.cli import app
from assistlearn.demonstrations.record import JOINT_NAMES
from assistlearn.ingest.skeleton import ingest_skeleton, read_skeleton_csv
from assistlearn.ingest.video import (
    VIDEO_JOINTS,
    JointStatus,
    VideoError,
    frames_to_skeleton_csv,
    pose_from_frames,
    read_video_frames,
    video_rate_hz,
    video_to_skeleton_csv,
    write_skeleton_csv,
)

BLACK_FRAME = 3
RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})


def _shift(image: np.ndarray, dx: int, dy: int) -> np.ndarray:
    out = np.zeros_like(image)
    h, w = image.shape[:2]
    out[max(dy, 0) : h + min(dy, 0), max(dx, 0) : w + min(dx, 0)] = image[
        max(-dy, 0) : h + min(-dy, 0), max(-dx, 0) : w + min(-dx, 0)
    ]
    return out


def _scale(image: np.ndarray, factor: float) -> np.ndarray:
    """Nearest-neighbour rescale about the top-left corner, cropped or padded to the same size."""
    h, w = image.shape[:2]
    rows = np.minimum((np.arange(h) / factor).astype(int), h - 1)
    cols = np.minimum((np.arange(w) / factor).astype(int), w - 1)
    out = image[rows][:, cols].copy()
    out[(np.arange(h) / factor) >= h] = 0
    out[:, (np.arange(w) / factor) >= w] = 0
    return out


@pytest.fixture(scope="module")
def person() -> np.ndarray:
    from skimage import data

    image = data.astronaut()
    assert image.shape == (512, 512, 3) and image.dtype == np.uint8
    return image


@pytest.fixture(scope="module")
def clip(person) -> list[np.ndarray]:
    """Six frames: the photo, shifted and scaled copies, and one black frame (no person)."""
    frames = [person, _shift(person, 8, 4), _scale(person, 0.95), np.zeros_like(person), _shift(person, -6, 0), person]
    assert np.count_nonzero(frames[BLACK_FRAME]) == 0
    return frames


@pytest.fixture(scope="module")
def clip_poses(clip, tmp_path_factory):
    """The clip through MediaPipe with the default settings: the CSV and the poses."""
    path = tmp_path_factory.mktemp("video") / "clip.csv"
    poses = frames_to_skeleton_csv(clip, path, 30.0)
    assert poses.n_frames == len(clip)
    return path, poses


@pytest.fixture(scope="module")
def clip_csv(clip_poses):
    return clip_poses[0]


def test_csv_has_every_frame_and_joint_in_the_skeleton_format(clip_csv, clip):
    with clip_csv.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["frame", "joint", "x", "y", "z", "time", "visibility"]
    assert len(rows) == len(clip) * len(VIDEO_JOINTS)
    assert [r["joint"] for r in rows[: len(VIDEO_JOINTS)]] == list(VIDEO_JOINTS)
    assert sorted({int(r["frame"]) for r in rows}) == list(range(len(clip)))
    times = {int(r["frame"]): float(r["time"]) for r in rows}
    assert times[5] == pytest.approx(5 / 30.0, abs=1e-6)
    black = [r for r in rows if int(r["frame"]) == BLACK_FRAME]
    assert all(r["x"] == r["y"] == r["z"] == r["visibility"] == "" for r in black)
    seen = [r for r in rows if int(r["frame"]) != BLACK_FRAME]
    assert all((r["visibility"] == "") == (r["joint"] == "torso") for r in seen)
    assert all(0 <= float(r["visibility"]) <= 1 for r in seen if r["joint"] != "torso")


def test_skeleton_reader_finds_the_person_in_the_sensor_frame(clip_csv):
    track = read_skeleton_csv(clip_csv)
    assert track.rate_from_time and track.rate_hz == pytest.approx(30.0)
    seen = np.array([f != BLACK_FRAME for f in track.frames])
    pos = track.positions
    ls, rs = pos["left_shoulder"][seen], pos["right_shoulder"][seen]
    assert np.isfinite(ls).all() and np.isfinite(rs).all()
    # Facing the camera, the demonstrator's left is the sensor's right, +x.
    assert (ls[:, 0] > rs[:, 0] + 0.15).all()
    width = np.linalg.norm(ls - rs, axis=1)
    assert ((width > 0.2) & (width < 0.6)).all()  # a human shoulder width, meters
    # y up: shoulders above elbows above... the hands hang lower than the shoulders.
    for side in ("left", "right"):
        shoulder, elbow, hand = (pos[f"{side}_{j}"][seen] for j in ("shoulder", "elbow", "hand"))
        assert np.isfinite(hand).all()
        assert (shoulder[:, 1] > elbow[:, 1]).all()
        assert (shoulder[:, 1] > hand[:, 1] + 0.1).all()
    # z away from the camera: hips placed at depth_m = 2 m, the person in front of nothing odd.
    assert ((ls[:, 2] > 1.5) & (ls[:, 2] < 2.5)).all()
    # Only the black frame is missing.
    for joint in ("left_shoulder", "right_shoulder", "left_hand", "right_hand"):
        assert np.isnan(pos[joint][~seen]).all()


def test_retargeted_angles_are_finite_within_limits_and_the_black_frame_is_lost(clip_csv, clip):
    result = ingest_skeleton(clip_csv)
    assert result.n_frames == len(clip)
    assert result.lost.tolist() == [i == BLACK_FRAME for i in range(len(clip))]
    assert result.usable
    assert [(g.first_frame, g.n_frames, g.filled) for g in result.gaps] == [(BLACK_FRAME, 1, "interpolated")]
    assert np.isfinite(result.joints).all()
    for k, name in enumerate(JOINT_NAMES):
        lo, hi = ARM_JOINT_LIMITS[name]
        assert (result.joints[:, k] >= lo - 1e-9).all() and (result.joints[:, k] <= hi + 1e-9).all()
    # Arms hanging (holding a helmet low): the shoulders are far from raised.
    for arm in ("left", "right"):
        assert (result.joints[:, JOINT_NAMES.index(f"{arm}_shoulder")] < 1.2).all()


def test_the_photo_is_waist_up_wrists_below_the_default_visibility(clip_poses):
    _, poses = clip_poses
    vis = dict(zip(("left_shoulder", "left_elbow", "left_hand", "right_shoulder", "right_elbow", "right_hand"),
                   poses.visibility[0]))
    assert vis["left_shoulder"] > 0.9 and vis["right_shoulder"] > 0.9
    assert vis["left_hand"] < 0.5 and vis["right_hand"] < 0.5 and vis["left_elbow"] < 0.5
    assert np.isnan(poses.visibility[BLACK_FRAME]).all()
    assert set(poses.status[BLACK_FRAME]) == {JointStatus.NO_PERSON.value}


def test_default_report_says_what_was_estimated_and_what_to_do(clip_poses, clip):
    _, poses = clip_poses
    report = poses.report()
    n = len(clip)
    assert report["n_frames"] == n and report["no_person_frames"] == 1
    assert report["settings"] == {"min_visibility": 0.5, "keep_estimated": True}
    joints = report["joints"]
    for shoulder in ("left_shoulder", "right_shoulder"):
        assert joints[shoulder]["seen"] == pytest.approx((n - 1) / n) and joints[shoulder]["estimated"] == 0
    for hand in ("left_hand", "right_hand"):
        share = joints[hand]
        assert share["seen"] == 0 and share["estimated"] == pytest.approx((n - 1) / n)
        assert share["lost"] == pytest.approx(1 / n)
        assert share["occluded"] + share["off_frame"] == pytest.approx(share["estimated"])
    advice = " ".join(report["advice"])
    assert "no person found in 17% of frames" in advice
    assert "left_hand 83%" in advice and "right_hand 83%" in advice and "film the hands" in advice
    assert "--drop-estimated" in advice


def test_dropping_estimates_loses_every_frame_and_says_why(clip, tmp_path):
    path = tmp_path / "strict.csv"
    poses = frames_to_skeleton_csv(clip, path, 30.0, keep_estimated=False)
    assert all(p["left_hand"] is None and p["right_hand"] is None for p in poses.poses)
    assert poses.report()["joints"]["left_hand"]["lost"] == 1.0
    advice = " ".join(poses.advice())
    assert "lost (visibility below 0.5): left_elbow 83%, left_hand 83%, right_hand 83%" in advice
    assert "--min-visibility" in advice and "--keep-estimated" in advice
    result = ingest_skeleton(path)
    assert not result.usable and result.lost_fraction == 1.0
    assert "missing most: left_elbow 100%, left_hand 100%, right_hand 100%" in result.unusable_reason
    assert result.report()["missing_joints"]["left_shoulder"] == pytest.approx(1 / len(clip))


def test_visibility_threshold_and_estimates(person):
    strict = pose_from_frames([person], min_visibility=0.9)
    loose = pose_from_frames([person], min_visibility=0.0).poses[0]
    dropped = pose_from_frames([person], min_visibility=0.9, keep_estimated=False).poses[0]
    assert all(loose[j] is not None for j in VIDEO_JOINTS)
    # The photo cuts off at the astronaut's waist: the model is unsure of the wrists, and keeps its guess.
    assert strict.poses[0]["left_hand"] == loose["left_hand"] and strict.poses[0]["right_hand"] == loose["right_hand"]
    assert strict.status[0].tolist() == ["seen", "occluded", "occluded", "seen", "occluded", "occluded"]
    assert dropped["left_hand"] is None and dropped["right_hand"] is None
    assert dropped["left_shoulder"] == loose["left_shoulder"]
    # Shoulders are never estimated: less visible than the threshold, they (and the torso) are missing.
    none = pose_from_frames([person], min_visibility=1.0).poses[0]
    assert none["left_shoulder"] is None and none["right_shoulder"] is None and none["torso"] is None
    assert none["left_hand"] == loose["left_hand"]


def test_mirrored_video_gives_the_same_sides(person):
    plain = pose_from_frames([person], static_image_mode=True).poses[0]
    flipped = pose_from_frames([person[:, ::-1]], static_image_mode=True, mirrored=True).poses[0]
    as_is = pose_from_frames([person[:, ::-1]], static_image_mode=True).poses[0]
    assert flipped["left_shoulder"][0] > flipped["right_shoulder"][0]
    for side in ("left_shoulder", "right_shoulder"):
        assert np.allclose(flipped[side], plain[side], atol=0.05)
    # Not undoing the mirror swaps the sides: the "left" shoulder is the real right one, reflected.
    assert as_is["left_shoulder"][0] == pytest.approx(-plain["right_shoulder"][0], abs=0.05)


def test_video_file_round_trip(clip, tmp_path):
    import cv2

    video = tmp_path / "clip.avi"
    h, w = clip[0].shape[:2]
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 15.0, (w, h))
    assert writer.isOpened()
    for frame in clip:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()

    frames = list(read_video_frames(video))
    assert len(frames) == len(clip)
    assert frames[0].shape == clip[0].shape and frames[0].dtype == np.uint8
    # RGB order survives (JPEG is lossy: compare channel means).
    assert np.allclose(frames[0].reshape(-1, 3).mean(0), clip[0].reshape(-1, 3).mean(0), atol=4)
    assert video_rate_hz(video) == pytest.approx(15.0)

    out = tmp_path / "clip.csv"
    assert video_to_skeleton_csv(video, out).n_frames == len(clip)
    result = ingest_skeleton(out)
    assert result.rate_hz == pytest.approx(15.0)
    assert result.lost.tolist() == [i == BLACK_FRAME for i in range(len(clip))]
    assert np.isfinite(result.joints).all()

    cli = RUNNER.invoke(app, ["ingest", "video", str(video), "--out", str(tmp_path / "cli.csv")])
    assert cli.exit_code == 0, cli.output
    assert "6 frames ->" in cli.output and "estimated" in cli.output
    assert "left_hand" in cli.output and "83%" in cli.output and "film the hands" in cli.output
    assert ingest_skeleton(tmp_path / "cli.csv").usable


def test_bad_inputs(tmp_path):
    with pytest.raises(VideoError, match="no such file"):
        list(read_video_frames(tmp_path / "missing.mp4"))
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video at all")
    with pytest.raises(VideoError):
        video_to_skeleton_csv(junk, tmp_path / "junk.csv")
    assert not (tmp_path / "junk.csv").exists()
    bad = RUNNER.invoke(app, ["ingest", "video", str(junk)])
    assert bad.exit_code == 2 and "Traceback" not in bad.output and "junk.mp4" in bad.output
    with pytest.raises(ValueError, match="RGB"):
        pose_from_frames([np.zeros((4, 4), dtype=np.uint8)])
    with pytest.raises(ValueError, match="uint8"):
        pose_from_frames([np.zeros((4, 4, 3), dtype=np.float32)])
    with pytest.raises(ValueError, match="rate_hz"):
        pose_from_frames([], rate_hz=0)
    with pytest.raises(ValueError, match="min_visibility"):
        pose_from_frames([], min_visibility=1.5)


def test_write_skeleton_csv_writes_missing_joints_as_empty_fields(tmp_path):
    poses = [
        {"left_shoulder": (0.2, 0.45, 2.0), "right_shoulder": (-0.2, 0.45, 2.0)},
        {},
    ]
    path = tmp_path / "s.csv"
    assert write_skeleton_csv(poses, path, rate_hz=10.0) == 2
    track = read_skeleton_csv(path)
    assert track.rate_hz == pytest.approx(10.0)
    assert np.allclose(track.positions["left_shoulder"][0], [0.2, 0.45, 2.0])
    assert np.isnan(track.positions["left_shoulder"][1]).all()
    assert np.isnan(track.positions["left_hand"]).all()
