"""Skeleton tracks -> Casper's arm angles (assistlearn.ingest.skeleton): tracking loss filled and reported,
the movement level of ingested tracks, and what the reading warns of."""

from __future__ import annotations

import math

import numpy as np
import pytest
from skeleton_support import DOWN, FORWARD, GOOD, PI, TORSO, UP, pose, raising, stack, write_csv

from assistlearn.errors import SkeletonError
from assistlearn.ingest.retarget import retarget
from assistlearn.ingest.skeleton import fill_gaps, ingest_skeleton
from assistlearn.labeling.movement import MovementThresholds, label_movement, movement_activity
from assistlearn.states import MovementLabel


# -- tracking loss ----------------------------------------------------------------------
def test_short_gaps_are_interpolated_and_reported(tmp_path):
    frames = raising(60)
    truth = retarget(stack(frames))
    frames[10:13] = [None] * 3  # rows absent
    frames[30]["left_elbow"] = np.array([np.nan, np.nan, np.nan])  # the tracker wrote NaN
    result = ingest_skeleton(write_csv(tmp_path / "s.csv", frames))
    assert result.usable
    assert (result.lost_frames, result.filled_frames, result.held_frames) == (4, 4, 0)
    gaps = [(g.first_frame, g.n_frames, g.filled) for g in result.gaps]
    assert gaps == [(10, 3, "interpolated"), (30, 1, "interpolated")]
    np.testing.assert_allclose(result.joints, truth, atol=1e-9)  # the motion is linear in the angles
    lo, hi = np.minimum(truth[9], truth[13]), np.maximum(truth[9], truth[13])
    assert ((result.joints[10:13] >= lo - 1e-12) & (result.joints[10:13] <= hi + 1e-12)).all()
    assert result.report()["filled_frames"] == 4


def test_long_gaps_and_ends_are_held_and_make_the_track_unusable(tmp_path):
    frames = raising(40)
    truth = retarget(stack(frames))
    for i in (0, 1, *range(15, 30), 39):
        for joint in ("right_hand", "left_shoulder"):
            frames[i][joint] = np.full(3, np.nan)
    result = ingest_skeleton(write_csv(tmp_path / "s.csv", frames), max_gap=10)
    gaps = [(g.first_frame, g.n_frames, g.filled) for g in result.gaps]
    assert gaps == [(0, 2, "held"), (15, 15, "held"), (39, 1, "held")]
    np.testing.assert_allclose(result.joints[:2], [truth[2]] * 2)
    np.testing.assert_allclose(result.joints[15:30], [truth[14]] * 15)
    np.testing.assert_allclose(result.joints[39], truth[38])
    assert result.lost_fraction == pytest.approx(18 / 40)
    assert not result.usable
    assert result.unusable_reason == "tracking lost in 45% of frames (more than 30%); missing most: " \
        "left_shoulder 45%, right_hand 45%"
    assert result.report()["missing_joints"] == {"left_shoulder": 18 / 40, "right_hand": 18 / 40}
    assert ingest_skeleton(tmp_path / "s.csv", max_lost_fraction=0.5).usable
    assert ingest_skeleton(tmp_path / "s.csv", max_gap=15).filled_frames == 15


def test_nothing_tracked_gives_the_rest_pose_unusable(tmp_path):
    frames = raising(5)
    for f in frames:
        f["left_hand"] = np.full(3, np.nan)
    result = ingest_skeleton(write_csv(tmp_path / "s.csv", frames))
    assert not result.usable and result.lost_fraction == 1.0
    assert (result.joints == 0).all() and result.gaps[0].filled == "rest"


def test_fill_gaps_directly():
    track = np.array([[0.0], [np.nan], [np.nan], [3.0], [np.nan]])
    filled, gaps = fill_gaps(track, max_gap=2)
    np.testing.assert_allclose(filled[:, 0], [0, 1, 2, 3, 3])
    assert gaps == [(1, 2, "interpolated"), (4, 1, "held")]


# -- movement level from ingested data ------------------------------------------------------
def test_waving_track_has_more_movement_than_a_resting_one(tmp_path):
    t = np.arange(90) / 30.0
    rng = np.random.default_rng(1)
    waving, resting = [], []
    for ti in t:
        bend = 0.9 + 0.6 * math.sin(2 * PI * 1.5 * ti)  # elbow swinging 1.5 times a second
        forearm = math.cos(PI / 2 - bend) * FORWARD + math.sin(PI / 2 - bend) * UP
        waving.append(pose(left=(FORWARD + 0.3 * DOWN, forearm), right=(DOWN, DOWN + 0.2 * FORWARD)))
        still = pose(right=(DOWN, DOWN + 0.2 * FORWARD))
        resting.append({k: v + rng.normal(0, 0.0005, 3) for k, v in still.items()})  # tracker jitter
    wave = ingest_skeleton(write_csv(tmp_path / "wave.csv", waving, times=t))
    rest = ingest_skeleton(write_csv(tmp_path / "rest.csv", resting, times=t))
    high, low = movement_activity(wave.joints), movement_activity(rest.joints)
    assert high > 3 * low
    thresholds = MovementThresholds(low=0.005, high=0.015)
    assert label_movement(high, thresholds) is MovementLabel.HIGH
    assert label_movement(low, thresholds) is MovementLabel.LOW


def test_left_and_right_named_from_the_cameras_view_are_warned_about(tmp_path):
    swapped = {k.replace("left", "L").replace("right", "left").replace("L", "right"): v for k, v in pose().items()}
    result = ingest_skeleton(write_csv(tmp_path / "s.csv", [swapped] * 3))
    assert len(result.warnings) == 1 and "camera's point of view" in result.warnings[0]
    assert ingest_skeleton(write_csv(tmp_path / "t.csv", [pose()] * 3)).warnings == ()


def test_a_jump_of_the_shoulders_is_a_possible_identity_switch(tmp_path):
    frames = [pose()] * 3 + [pose(torso=TORSO + [0.4, 0.0, 0.4])] * 3  # 0.57 m in one frame
    (warning,) = ingest_skeleton(write_csv(tmp_path / "s.csv", frames)).warnings
    assert "jump more than 0.5 m from frame 2 to 3" in warning and "someone else" in warning
    assert ingest_skeleton(write_csv(tmp_path / "t.csv", raising(30))).warnings == ()


def test_missing_file_and_bad_arguments(tmp_path):
    with pytest.raises(SkeletonError, match="cannot read file"):
        ingest_skeleton(tmp_path / "nope.csv")
    path = tmp_path / "skel.csv"
    path.write_text(GOOD, encoding="utf-8")
    for kwargs in ({"max_gap": -1}, {"max_gap": 1.5}, {"max_lost_fraction": 1.5}, {"heading": "north"},
                   {"format": "xml"}, {"body_id": 1}):
        with pytest.raises(ValueError):
            ingest_skeleton(path, **kwargs)
