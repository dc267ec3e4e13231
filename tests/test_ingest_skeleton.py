"""Skeleton CSV -> Casper's arm angles (Eqs 8-12): geometry, invariances, CSV, tracking loss, errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from assistlearn.casper import ARM_JOINT_LIMITS, ARM_LOWER, ARM_UPPER
from assistlearn.demonstrations.record import JOINT_NAMES
from assistlearn.errors import SkeletonError
from assistlearn.ingest.retarget import mirror_joints, retarget
from assistlearn.ingest.skeleton import fill_gaps, ingest_skeleton, read_skeleton_csv, write_joint_track_json
from assistlearn.labeling.movement import MovementThresholds, label_movement, movement_activity
from assistlearn.states import MovementLabel

PI = math.pi
# Directions in the sensor frame (x to the sensor's right, y up, z away from it) for a
# demonstrator facing the sensor: their front is -z, their left is +x.
DOWN, UP = np.array([0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.0])
FORWARD, BACK = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])
LEFT, RIGHT = np.array([1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])
TORSO = np.array([0.1, 0.2, 2.0])
ARM_COLUMNS = {"left": slice(0, 3), "right": slice(3, 6)}


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def frame_from_positions(torso, left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow, right_hand):
    """One tracker frame as ``{joint: position}``."""
    names = ("torso", "left_shoulder", "left_elbow", "left_hand", "right_shoulder", "right_elbow", "right_hand")
    values = (torso, left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow, right_hand)
    return {n: np.asarray(v, dtype=np.float64) for n, v in zip(names, values)}


def pose(left=(DOWN, DOWN), right=(DOWN, DOWN), torso=TORSO, lengths=(0.3, 0.25), half_width=0.18, turn=0.0):
    """A frame from (upper arm, forearm) directions per arm, turned by ``turn`` rad about the vertical."""
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    torso = np.asarray(torso, dtype=np.float64)
    joints = []
    for side, (upper, fore) in ((1, left), (-1, right)):
        shoulder = np.array([side * half_width, 0.45, 0.0])
        elbow = shoulder + lengths[0] * unit(upper)
        joints += [shoulder, elbow, elbow + lengths[1] * unit(fore)]
    return frame_from_positions(torso, *(torso + rot @ p for p in joints))


def angles(frame, **kw) -> np.ndarray:
    return retarget(frame, **kw)[0]


# -- exact geometry ----------------------------------------------------------------
POSES = {
    # name: (upper arm, forearm, (shoulder, elbow_pitch, elbow_yaw))
    "hanging": (DOWN, DOWN, (0, 0, 0)),
    "forward": (FORWARD, FORWARD, (PI / 2, 0, 0)),
    "forearm forward": (DOWN, FORWARD, (0, PI / 2, 0)),
    "straight up": (UP, UP, (PI, 0, 0)),
    "45 degrees forward": (FORWARD + DOWN, FORWARD + DOWN, (PI / 4, 0, 0)),
    "forward, forearm up": (FORWARD, UP, (PI / 2, PI / 2, 0)),
    "forearm to the left": (DOWN, LEFT, (0, PI / 2, PI / 2)),
    "forearm to the right": (DOWN, RIGHT, (0, PI / 2, -PI / 2)),
    "forward, forearm left": (FORWARD, LEFT, (PI / 2, PI / 2, PI / 2)),
    "fully folded: clamped": (DOWN, UP, (0, 0.9 * PI, 0)),
    "behind the back: clamped straight": (BACK, BACK, (0, 0, 0)),
    "up and a little behind: clamped up": (UP + 0.05 * BACK, UP, (PI, 0, 0)),
    "sideways horizontal: shoulder pi/2": (LEFT, LEFT, (PI / 2, PI / 2, PI / 2)),
}


@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("name", list(POSES))
def test_known_pose_of_each_arm(arm, name):
    upper, fore, expected = POSES[name]
    frame = pose(**{arm: (upper, fore)})
    got = angles(frame)
    other = "right" if arm == "left" else "left"
    np.testing.assert_allclose(got[ARM_COLUMNS[arm]], expected, atol=1e-9)
    np.testing.assert_allclose(got[ARM_COLUMNS[other]], 0.0, atol=1e-12)


@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("name", list(POSES))
def test_mirror_image_pose_swaps_arms_and_negates_yaw(arm, name):
    upper, fore, (sh, pitch, yaw) = POSES[name]
    other = "right" if arm == "left" else "left"
    reflect = np.array([-1.0, 1.0, 1.0])
    # The demonstrator's mirror image: the other arm, sideways reflected.
    image = angles(pose(**{other: (reflect * upper, reflect * fore)}))
    np.testing.assert_allclose(image[ARM_COLUMNS[other]], (sh, pitch, -yaw), atol=1e-9)
    # mirror=True: the robot moves like the mirror image of the demonstrator.
    mirrored = angles(pose(**{arm: (upper, fore)}), mirror=True)
    np.testing.assert_allclose(mirrored[ARM_COLUMNS[other]], (sh, pitch, -yaw), atol=1e-9)
    np.testing.assert_allclose(mirrored[ARM_COLUMNS[arm]], 0.0, atol=1e-12)


def test_elbow_yaw_forearm_forward_is_zero_sideways_is_plus_minus_half_pi():
    """Convention: elbow yaw is +pi/2 towards the robot's left, -pi/2 towards its right, both arms."""
    for arm in ("left", "right"):
        col = ARM_COLUMNS[arm].start + 2
        assert angles(pose(**{arm: (DOWN, FORWARD)}))[col] == pytest.approx(0.0, abs=1e-12)
        assert angles(pose(**{arm: (DOWN, LEFT)}))[col] == pytest.approx(PI / 2)
        assert angles(pose(**{arm: (DOWN, RIGHT)}))[col] == pytest.approx(-PI / 2)
        assert angles(pose(**{arm: (DOWN, FORWARD + LEFT)}))[col] == pytest.approx(PI / 4)


def test_turned_demonstrator_is_measured_from_their_own_front():
    frame = pose(left=(FORWARD, UP), right=(DOWN, FORWARD + RIGHT), turn=0.5)
    square = angles(pose(left=(FORWARD, UP), right=(DOWN, FORWARD + RIGHT)))
    np.testing.assert_allclose(angles(frame), square, atol=1e-9)
    np.testing.assert_allclose(angles(pose(left=(FORWARD, UP)), heading="sensor"), angles(pose(left=(FORWARD, UP))))
    assert not np.allclose(angles(frame, heading="sensor"), square, atol=1e-3)


def test_limit_arrays_follow_the_demonstration_columns():
    # The arrays clip a demonstration's joints column by column, so their order is the columns'.
    assert list(ARM_JOINT_LIMITS) == list(JOINT_NAMES)
    for k, (lo, hi) in enumerate(ARM_JOINT_LIMITS.values()):
        assert ARM_LOWER[k] == lo < hi == ARM_UPPER[k]


def test_missing_or_collapsed_joints_give_a_nan_frame():
    frame = pose()
    frame["left_hand"] = np.array([np.nan, 0.0, 2.0])
    assert np.isnan(angles(frame)).all()
    frame = pose()
    frame["right_elbow"] = frame["right_shoulder"].copy()
    assert np.isnan(angles(frame)).all()
    with pytest.raises(ValueError, match="left_elbow"):
        retarget({k: v for k, v in pose().items() if k != "left_elbow"})


# -- random poses (Hypothesis) -------------------------------------------------------
direction = st.tuples(*[st.floats(-1, 1)] * 3).map(np.array).filter(lambda v: np.linalg.norm(v) > 0.1)
length = st.floats(0.2, 0.4)
offset = st.tuples(*[st.floats(-3, 3)] * 3).map(np.array)


def _regular(upper: np.ndarray, fore: np.ndarray) -> bool:
    """Away from the documented discontinuities, for a demonstrator facing the sensor.

    The shoulder's: upper arm straight sideways, straight behind. The elbow's: a
    forearm bent backward in the plane the shoulder swings in.
    """
    u, b = unit(upper), unit(fore)
    if math.hypot(u[1], u[2]) <= 0.05 or (u[2] > 0 and abs(u[1]) < 0.05):
        return False
    sh = math.atan2(-u[2], -u[1])
    sh = np.clip(sh + 2 * PI if sh < -PI / 2 else sh, 0, PI)
    bend = math.cos(sh) * FORWARD + math.sin(sh) * UP
    return not (b @ bend < -0.1 and abs(b[0]) < 0.1)


@settings(max_examples=200, deadline=None)
@given(direction, direction, direction, direction, length, length, offset, st.booleans())
def test_random_poses_give_finite_angles_within_limits(ul, fl, ur, fr, l1, l2, torso, mirror):
    got = angles(pose(left=(ul, fl), right=(ur, fr), torso=torso, lengths=(l1, l2)), mirror=mirror)
    assert np.isfinite(got).all()
    assert (got >= ARM_LOWER).all() and (got <= ARM_UPPER).all()


@settings(max_examples=100, deadline=None)
@given(direction, direction, direction, direction, offset, offset, length, length, length, length)
def test_translation_and_segment_length_do_not_matter(ul, fl, ur, fr, torso, shift, l1, l2, l3, l4):
    assume(_regular(ul, fl) and _regular(ur, fr))
    base = angles(pose(left=(ul, fl), right=(ur, fr), torso=torso))
    moved = angles(pose(left=(ul, fl), right=(ur, fr), torso=torso + shift))
    np.testing.assert_allclose(moved, base, atol=1e-9)
    frame = pose(left=(ul, fl), right=(ur, fr), torso=torso, lengths=(l1, l2))
    other = pose(left=(ul, fl), right=(ur, fr), torso=torso, lengths=(l3, l4))
    np.testing.assert_allclose(angles(frame), angles(other), atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(direction, direction, direction, direction, st.floats(-1.4, 1.4))
def test_turning_about_the_vertical_does_not_matter(ul, fl, ur, fr, turn):
    assume(_regular(ul, fl) and _regular(ur, fr))
    np.testing.assert_allclose(
        angles(pose(left=(ul, fl), right=(ur, fr), turn=turn)), angles(pose(left=(ul, fl), right=(ur, fr))), atol=1e-9
    )


@settings(max_examples=100, deadline=None)
@given(direction, direction, direction, direction)
def test_mirror_is_the_reflected_skeleton_and_its_own_inverse(ul, fl, ur, fr):
    assume(_regular(ul, fl) and _regular(ur, fr))
    reflect = np.array([-1.0, 1.0, 1.0])
    frame = pose(left=(ul, fl), right=(ur, fr))
    image = pose(left=(reflect * ur, reflect * fr), right=(reflect * ul, reflect * fl))
    np.testing.assert_allclose(angles(frame, mirror=True), angles(image), atol=1e-9)
    np.testing.assert_allclose(mirror_joints(mirror_joints(retarget(frame))), retarget(frame))


# -- CSV files -------------------------------------------------------------------------
def write_csv(path, frames, *, times=None, extra=True, shuffle=None, header="frame,joint,x,y,z"):
    """A long-format CSV of ``frames`` (a list of frame dicts; None = frame not written)."""
    header = header + (",time" if times is not None else "")
    lines = []
    for i, frame in enumerate(frames):
        if frame is None:
            continue
        items = dict(frame)
        if extra:
            items["head"] = items["torso"] + np.array([0.0, 0.7, 0.0])
        for joint, (x, y, z) in items.items():
            t = f",{times[i]:.6f}" if times is not None else ""
            lines.append(f"{i},{joint},{float(x)!r},{float(y)!r},{float(z)!r}{t}")
    if shuffle is not None:
        shuffle.shuffle(lines)
    path.write_text("\n".join([header, *lines]) + "\n", encoding="utf-8")
    return path


def raising(n, *, start=0.2, stop=1.4):
    """Frames raising the left arm forward at a constant rate: shoulder angle linear in time."""
    out = []
    for theta in np.linspace(start, stop, n):
        upper = np.array([0.0, -math.cos(theta), -math.sin(theta)])
        out.append(pose(left=(upper, upper + FORWARD), right=(DOWN, FORWARD)))
    return out


def stack(frames):
    return {k: np.stack([f[k] for f in frames]) for k in frames[0]}


@pytest.mark.parametrize("with_time", [False, True])
def test_csv_round_trip(tmp_path, with_time):
    frames = raising(40)
    times = 5.0 + np.arange(40) / 15.0 if with_time else None
    path = write_csv(tmp_path / "skel.csv", frames, times=times, shuffle=np.random.default_rng(0))
    result = ingest_skeleton(path)
    np.testing.assert_allclose(result.joints, retarget(stack(frames)), atol=1e-12)
    assert result.joints.shape == (40, 6)
    assert result.rate_hz == (15.0 if with_time else 30.0)
    np.testing.assert_allclose(result.times, times if with_time else np.arange(40) / 30.0, atol=1e-9)
    assert result.usable and result.lost_frames == 0 and result.gaps == ()
    assert result.ignored_joints == ("head", "torso")
    out = tmp_path / "skel.json"
    write_joint_track_json(result, out)
    data = json.loads(out.read_text())
    assert data["joint_names"] == list(JOINT_NAMES) and data["rate_hz"] == result.rate_hz
    np.testing.assert_allclose(data["joints"], result.joints)
    assert data["report"]["lost_fraction"] == 0.0 and data["usable"] is True


@pytest.mark.parametrize(("period", "rate"), [(1000.0, "0.001"), (1e-4, "10000")])
def test_times_giving_a_rate_no_tracker_has_name_the_file_and_rate_hz(tmp_path, period, rate):
    # Times in milliseconds read as seconds, or the other way round: the replay's timing would follow them.
    path = write_csv(tmp_path / "skel.csv", raising(5), times=np.arange(5) * period)
    with pytest.raises(SkeletonError, match=rf"skel.csv: field 'rate_hz': the times \(line 2 to line \d+\): "
                                            rf"expected a frame rate of 1 to 1000 Hz .*got {rate}"):
        ingest_skeleton(path)


def test_names_ignore_case_spaces_extra_columns_and_the_torso(tmp_path):
    lines = ["Frame , JOINT,x,y,z,confidence"]
    for joint, p in pose(left=(FORWARD, FORWARD)).items():
        if joint != "torso":
            lines.append(f"0, {joint.upper()} ,{p[0]},{p[1]},{p[2]},1")
    (tmp_path / "s.csv").write_text("\n".join(lines) + "\n")
    np.testing.assert_allclose(ingest_skeleton(tmp_path / "s.csv").joints[0], [PI / 2, 0, 0, 0, 0, 0], atol=1e-9)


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


# -- bad files ---------------------------------------------------------------------------------
GOOD = "frame,joint,x,y,z\n" + "".join(
    f"0,{j},{p[0]},{p[1]},{p[2]}\n" for j, p in pose().items()
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "skel.csv: file is empty"),
        ("frame,joint,x,y,z\n", "skel.csv: line 1: no data rows"),
        ("frame,joint,x,y\n0,left_hand,1,2\n", "skel.csv: line 1: field 'z': missing column"),
        (GOOD + "1,left_hand,abc,0,2\n", "skel.csv: line 9: field 'x': 'abc' is not a number"),
        (GOOD + "1,left_hand,0,0,inf\n", "skel.csv: line 9: field 'z': 'inf' is not a finite number"),
        (GOOD + "1.5,left_hand,0,0,2\n", "skel.csv: line 9: field 'frame': '1.5' is not an integer"),
        (GOOD + "1,left_hand,0,0\n", "skel.csv: line 9: field 'z': expected 5 fields"),
        (GOOD + "0,left_hand,0,0,2\n", "skel.csv: line 9: field 'joint': joint 'left_hand' of frame 0 is also on line"),
        (GOOD.replace("left_elbow", "left_elbw"), "skel.csv: field 'joint': no row for joint 'left_elbow'"),
        ("frame,joint,x,y,z,time\n0,left_hand,0,0,2,1.0\n1,left_hand,0,0,2,0.5\n", "skel.csv: line 3: field 'time'"),
        ("frame,joint,x,y,z,time\n0,left_hand,0,0,2,1.0\n0,head,0,0,2,2.0\n", "line 3: field 'time': 2.0 differs"),
    ],
)
def test_bad_csv_names_file_line_and_field(tmp_path, text, expected):
    path = tmp_path / "skel.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SkeletonError) as info:
        read_skeleton_csv(path)
    message = str(info.value)
    assert "\n" not in message
    assert expected.replace("skel.csv", str(path)) in message


def test_misspelt_joint_message_suggests_the_right_name(tmp_path):
    path = tmp_path / "skel.csv"
    path.write_text(GOOD.replace("left_elbow", "left_elbw"), encoding="utf-8")
    hint = r"unknown joint names in the file: 'left_elbw' \(did you mean 'left_elbow'\?\)"
    with pytest.raises(SkeletonError, match=hint):
        ingest_skeleton(path)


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
