"""Skeleton positions -> Casper's arm angles (Eqs 8-12): exact geometry of known poses, and invariances
of random ones (Hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from skeleton_support import BACK, DOWN, FORWARD, LEFT, PI, RIGHT, UP, pose, unit

from assistlearn.casper import ARM_JOINT_LIMITS, ARM_LOWER, ARM_UPPER
from assistlearn.demonstrations.record import JOINT_NAMES
from assistlearn.ingest.retarget import mirror_joints, retarget

ARM_COLUMNS = {"left": slice(0, 3), "right": slice(3, 6)}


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
