"""The robot side: model (FK vs retargeting) and trajectory preparation.

The four backends are tested in ``test_robot_backends.py``, choosing what to display in
``test_robot_display.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from robot_support import RATE, wave_track

from assistlearn.ingest.retarget import retarget
from assistlearn.robot import (
    ARM_JOINT_NAMES,
    JOINT_LIMITS,
    NECK_JOINT_NAMES,
    Expression,
    arm_directions,
    arm_points,
    prepare_trajectory,
)
from assistlearn.robot.model import ARM_LOWER, ARM_UPPER, FOREARM_M, UPPER_ARM_M, shoulder_points

PI = math.pi
# Sensor frame of the skeleton tracker (x to the sensor's right, y up, z away), demonstrator
# facing it: their left +x, front -z. The robot frame is x forward, y left, z up.
DOWN, UP, FORWARD, LEFT = np.array([0, -1.0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, -1.0]), np.array([1.0, 0, 0])


def to_robot(v: np.ndarray) -> np.ndarray:
    return np.array([-v[2], v[0], v[1]])


def skeleton(left=(DOWN, DOWN), right=(DOWN, DOWN)) -> dict[str, np.ndarray]:
    """Tracker joint positions from (upper arm, forearm) directions per arm."""
    out = {}
    for arm, side, (upper, fore) in (("left", 1, left), ("right", -1, right)):
        shoulder = np.array([side * 0.18, 1.4, 2.0])
        elbow = shoulder + 0.3 * upper / np.linalg.norm(upper)
        out |= {f"{arm}_shoulder": shoulder, f"{arm}_elbow": elbow,
                f"{arm}_hand": elbow + 0.25 * fore / np.linalg.norm(fore)}
    return out


# -- model ---------------------------------------------------------------------------------
def test_model_joints_and_limits():
    assert ARM_JOINT_NAMES == ("left_shoulder", "left_elbow_pitch", "left_elbow_yaw",
                               "right_shoulder", "right_elbow_pitch", "right_elbow_yaw")
    assert NECK_JOINT_NAMES == ("neck_pitch", "neck_yaw")
    assert all(lo < 0 < hi for lo, hi in (JOINT_LIMITS[n] for n in NECK_JOINT_NAMES))
    assert [e.value for e in Expression] == ["neutral", "happy", "sad", "surprised", "angry"]
    with pytest.raises(ValueError, match="unknown expression 'grumpy'"):
        Expression.parse("grumpy")


REFERENCE = {
    # name: (upper arm, forearm) in the sensor frame, and the angles of one arm
    "arm down": ((DOWN, DOWN), (0.0, 0.0, 0.0)),
    "upper arm forward": ((FORWARD, FORWARD), (PI / 2, 0.0, 0.0)),
    "forearm forward, upper arm down": ((DOWN, FORWARD), (0.0, PI / 2, 0.0)),
    "forearm to the robot's left": ((DOWN, LEFT), (0.0, PI / 2, PI / 2)),
    "forearm to the robot's right": ((DOWN, -LEFT), (0.0, PI / 2, -PI / 2)),
}


@pytest.mark.parametrize("arm", [0, 1])
@pytest.mark.parametrize("name", list(REFERENCE))
def test_fk_of_the_reference_poses_gives_their_directions(arm, name):
    (upper, fore), angles = REFERENCE[name]
    pose = skeleton(**{("left", "right")[arm]: (upper, fore)})
    joints = retarget(pose)[0]
    np.testing.assert_allclose(joints[3 * arm: 3 * arm + 3], angles, atol=1e-9)
    d = arm_directions(joints)
    np.testing.assert_allclose(d[arm], [to_robot(upper), to_robot(fore)], atol=1e-9)
    np.testing.assert_allclose(d[1 - arm], [[0, 0, -1], [0, 0, -1]], atol=1e-9)  # the other arm hangs
    p = arm_points(joints)
    np.testing.assert_allclose(p[:, 0], shoulder_points())
    np.testing.assert_allclose(p[arm, 2], p[arm, 0] + UPPER_ARM_M * to_robot(upper) + FOREARM_M * to_robot(fore),
                               atol=1e-12)


unit_float = st.floats(-1, 1, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(st.floats(0, PI), unit_float, unit_float, unit_float, st.booleans())
def test_fk_inverts_retargeting_within_the_limits(shoulder, bx, by, bz, right):
    # An upper arm in the sagittal plane (the shoulder's only freedom), a forearm not
    # bent backward and within the elbow's 0.9 pi: the pose is within the limits.
    f, u = FORWARD, UP
    upper = math.sin(shoulder) * f - math.cos(shoulder) * u
    bend = math.cos(shoulder) * f + math.sin(shoulder) * u
    fore = np.array([bx, by, bz])
    assume(np.linalg.norm(fore) > 0.1)
    fore = fore / np.linalg.norm(fore)
    assume(fore @ bend >= 1e-3 and math.acos(np.clip(fore @ upper, -1, 1)) <= 0.9 * PI - 1e-3)
    arm = int(right)
    joints = retarget(skeleton(**{("left", "right")[arm]: (upper, fore)}))[0]
    d = arm_directions(joints)[arm]
    np.testing.assert_allclose(d[0], to_robot(upper), atol=1e-7)
    np.testing.assert_allclose(d[1], to_robot(fore), atol=1e-6)


def test_fk_is_vectorized_and_out_of_reach_yaw_is_clamped():
    track = wave_track()
    np.testing.assert_allclose(arm_points(track)[7], arm_points(track[7]))
    # A straight elbow cannot point sideways: the yaw does nothing then.
    straight = arm_directions(np.array([0.5, 0.0, 1.0, 0, 0, 0]))[0]
    np.testing.assert_allclose(straight[1], straight[0])
    np.testing.assert_allclose(straight[0], [math.sin(0.5), 0, -math.cos(0.5)])
    # A little bent, a large yaw: the forearm goes as far to the left as the bend allows.
    bent = arm_directions(np.array([0.0, 0.3, 1.2, 0, 0, 0]))[0, 1]
    np.testing.assert_allclose(bent, [0, math.sin(0.3), -math.cos(0.3)], atol=1e-12)


# -- prepare_trajectory ------------------------------------------------------------------------
def peak_speed(q: np.ndarray, rate: float) -> float:
    return float(np.abs(np.diff(q, axis=0)).max() * rate) if len(q) > 1 else 0.0


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 70), st.floats(0.3, 5.0), st.integers(0, 2**32 - 1))
def test_prepared_trajectory_is_within_limits_keeps_its_ends_and_speed_limit(n, max_velocity, seed):
    raw = np.random.default_rng(seed).uniform(-4, 4, (n, 6))  # far outside the limits, very fast
    q = prepare_trajectory(raw, RATE, max_velocity=max_velocity)
    assert q.shape[1] == 6 and len(q) >= n
    assert (q >= ARM_LOWER).all() and (q <= ARM_UPPER).all()
    np.testing.assert_array_equal(q[0], np.clip(raw[0], ARM_LOWER, ARM_UPPER))
    np.testing.assert_array_equal(q[-1], np.clip(raw[-1], ARM_LOWER, ARM_UPPER))
    assert peak_speed(q, RATE) <= max_velocity * (1 + 1e-9)


def test_smoothing_keeps_a_slow_quadratic_and_removes_jitter():
    t = np.linspace(0, 1, 40)[:, None]
    smooth = 0.3 + 0.9 * t - 0.5 * t**2 + np.zeros((1, 6))  # Savitzky-Golay order 2 keeps it exactly
    np.testing.assert_allclose(prepare_trajectory(smooth, RATE), smooth, atol=1e-12)
    noisy = smooth + np.random.default_rng(1).normal(0, 0.02, smooth.shape)
    out = prepare_trajectory(noisy, RATE)
    inner = slice(7, -7)  # Savitzky-Golay (7, 2) passes 1/3 of white noise's variance
    assert np.sqrt(((out - smooth)[inner] ** 2).mean()) < 0.7 * np.sqrt(((noisy - smooth)[inner] ** 2).mean())
    unsmoothed = prepare_trajectory(noisy, RATE, window=1, max_velocity=math.inf)
    assert np.array_equal(unsmoothed, np.clip(noisy, ARM_LOWER, ARM_UPPER))


def test_a_too_fast_gesture_is_slowed_down_not_cut_short():
    fast = np.zeros((7, 6))
    fast[:, 3] = np.linspace(0.0, 1.5, 7)  # 1.5 rad in 0.2 s: 7.5 rad/s
    q = prepare_trajectory(fast, RATE, max_velocity=2.0)
    assert len(q) >= 1 + math.ceil(1.5 / 2.0 * RATE)
    assert q[-1, 3] == 1.5 and np.all(np.diff(q[:, 3]) >= 0)
    assert peak_speed(q, RATE) <= 2.0 + 1e-12


def test_only_the_fast_part_is_slowed_and_the_timing_follows_the_poses():
    q = np.full((40, 6), 0.2)
    q[10:17, 3] = np.linspace(0.2, 1.7, 7)  # a 7.5 rad/s flick between two holds
    q[17:, 3] = 1.7
    out, times = prepare_trajectory(q, RATE, window=1, return_timing=True)
    assert len(out) == 1 + math.ceil(33 + 0.75 * RATE)  # 33 steps keep their period, the flick's 6 take 0.75 s
    np.testing.assert_allclose(np.diff(times[:11]), 1 / RATE, rtol=0.05)  # the holds keep their pace
    np.testing.assert_allclose(np.diff(times[17:]), 1 / RATE, rtol=0.05)
    for k in range(40):  # each input pose is reached (within a step) at its time
        reached = np.interp(times[k] * RATE, np.arange(len(out)), out[:, 3])
        assert abs(reached - q[k, 3]) <= 2.0 / RATE + 1e-9


@pytest.mark.parametrize("joints, kw, match", [
    (np.zeros((5, 5)), {}, "shape"),
    (np.full((5, 6), np.nan), {}, "finite"),
    (np.zeros((5, 6)), {"window": 4}, "odd"),
    (np.zeros((5, 6)), {"max_velocity": 0.0}, "max_velocity"),
])
def test_prepare_rejects_bad_arguments(joints, kw, match):
    with pytest.raises(ValueError, match=match):
        prepare_trajectory(joints, RATE, **kw)
