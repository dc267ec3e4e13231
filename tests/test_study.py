"""The simulated demonstration study: shape of the data, determinism, plausible signals."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assistlearn.activities import load_activity
from assistlearn.activities.wording import gerund
from assistlearn.casper import ARM_LOWER, ARM_UPPER
from assistlearn.demonstrations.gestures import GestureEvent, gesture_keyframes, render_joints
from assistlearn.demonstrations.phrases import phrase_kind
from assistlearn.demonstrations.record import JOINT_NAMES
from assistlearn.demonstrations.study import StudyConfig, simulate_study, simulate_study_with_truth
from assistlearn.labeling import movement_activity

TEA = load_activity("tea-making")


@pytest.fixture(scope="module")
def simulated():
    return simulate_study_with_truth(TEA, StudyConfig())


def test_every_demonstrator_demonstrates_every_entry_once(simulated) -> None:
    demos = simulated.demonstrations
    assert len(demos) == 15 * len(TEA.demonstrations) == 270
    assert len({d.id for d in demos}) == len(demos)
    per_person = Counter(d.demonstrator for d in demos)
    assert len(per_person) == 15 and set(per_person.values()) == {18}
    for person in per_person:
        numbers = sorted(d.number for d in demos if d.demonstrator == person)
        assert numbers == [e.number for e in TEA.demonstrations]


def test_scenarios_come_from_the_activity_file(simulated) -> None:
    entries = {e.number: e for e in TEA.demonstrations}
    for d in simulated.demonstrations:
        e = entries[d.number]
        assert d.behavior == e.behavior and d.activity == TEA.name
        assert d.step in e.scenario.steps
        assert d.functioning in e.scenario.functioning
        assert d.activity_state in e.scenario.activity


def test_unusable_demonstrations(simulated) -> None:
    demos = simulated.demonstrations
    reasons = Counter(d.unusable_reason for d in demos if not d.usable)
    assert set(reasons) <= {"tracking lost", "no speech recorded"}
    assert all(d.unusable_reason is None for d in demos if d.usable)
    # The paper lost 22 of 255 (8.6%); a seeded simulation should be near that, not exact.
    assert 0.03 < sum(reasons.values()) / len(demos) < 0.16
    for d in demos:
        if d.unusable_reason == "no speech recorded":
            assert d.utterances == () and simulated.truth[d.id].speech is None
        if d.unusable_reason == "tracking lost":
            tail = d.joints[-5:]
            assert np.array_equal(tail, np.repeat(tail[:1], 5, axis=0))  # the track froze


def test_several_seeds_give_about_the_papers_unusable_rate() -> None:
    demos = [d for seed in range(4) for d in simulate_study(TEA, StudyConfig(seed=seed))]
    rate = sum(not d.usable for d in demos) / len(demos)
    assert 0.05 < rate < 0.12


def test_utterances_are_plausible(simulated) -> None:
    for d in simulated.demonstrations:
        if not d.usable and not d.utterances:
            continue
        assert 1 <= len(d.utterances) <= 2
        for u in d.utterances:
            assert 0 <= u.start < u.end <= d.duration
            words = len(u.text.split())
            assert 1.0 <= words / (u.end - u.start) <= 4.5  # words per second
            assert u.text[0].isupper() and u.text[-1] in ".?!"
            assert "{" not in u.text
        for a, b in zip(d.utterances, d.utterances[1:]):
            assert b.start - a.end >= 1.0  # the paper splits utterances at 1 s of silence


def test_joint_tracks_are_smooth_and_within_limits(simulated) -> None:
    for d in simulated.demonstrations:
        j = d.joints
        assert j.shape[1] == len(JOINT_NAMES) and j.shape[0] >= 2 and d.rate_hz == 30.0
        assert np.isfinite(j).all()
        assert (j >= ARM_LOWER - 1e-12).all() and (j <= ARM_UPPER + 1e-12).all()
        assert np.abs(np.diff(j, axis=0)).max() < 0.35  # no jumps: < 10 rad/s
        assert 2.0 < d.duration < 20.0


def test_gestures_follow_the_behavior_and_the_amplitude(simulated) -> None:
    usable = [d for d in simulated.demonstrations if d.usable]
    by_gesture: dict[str, list[float]] = {}
    for d in usable:
        by_gesture.setdefault(simulated.truth[d.id].gesture, []).append(movement_activity(d.joints))
    assert set(by_gesture) == {"point", "beckon", "rest"}
    assert np.median(by_gesture["rest"]) < np.median(by_gesture["point"])
    assert np.median(by_gesture["rest"]) < np.median(by_gesture["beckon"])
    # Instructions point more often than social conversation does.
    share = {
        kind: np.mean([simulated.truth[d.id].gesture == "point" for d in usable if phrase_kind(d.behavior) == kind])
        for kind in ("instruct", "social")
    }
    assert share["instruct"] > share["social"]
    # A demonstrator's amplitude style shows in their pointing.
    points = [
        (simulated.truth[d.id].amplitude, movement_activity(d.joints))
        for d in usable
        if simulated.truth[d.id].gesture == "point"
    ]
    amp, act = np.array(points).T
    rank = lambda x: np.argsort(np.argsort(x))  # noqa: E731
    assert np.corrcoef(rank(amp), rank(act))[0, 1] > 0.5


def test_demonstrators_differ_in_style(simulated) -> None:
    styles = np.array([p.speech_style for p in simulated.demonstrators])
    assert np.allclose(styles.sum(axis=1), 1.0)
    assert styles[:, 0].max() - styles[:, 0].min() > 0.3
    amps = np.array([p.amplitude for p in simulated.demonstrators])
    assert amps.max() / amps.min() > 1.5


def test_same_seed_same_study_and_different_seeds_differ() -> None:
    cfg = StudyConfig(n_demonstrators=3, seed=11)
    a, b = simulate_study(TEA, cfg), simulate_study(TEA, cfg)
    assert a == b
    assert all(x.joints.tobytes() == y.joints.tobytes() for x, y in zip(a, b))
    c = simulate_study(TEA, StudyConfig(n_demonstrators=3, seed=12))
    assert a != c
    assert sum(x.text != y.text for x, y in zip(a, c)) > len(a) // 3


def test_more_demonstrators_leave_the_first_ones_unchanged() -> None:
    small = simulate_study(TEA, StudyConfig(n_demonstrators=2, seed=5))
    large = simulate_study(TEA, StudyConfig(n_demonstrators=4, seed=5))
    assert large[: len(small)] == small


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_demonstrators": 0},
        {"p_tracking_lost": 1.5},
        {"p_no_speech": -0.1},
        {"p_tracking_lost": 0.6, "p_no_speech": 0.6},
        {"speech_style": (0.5, 0.5)},
        {"speech_style": (0.0, 0.0, 0.0)},
        {"speech_bias": {"instruct": (1.0, -1.0, 1.0)}},
        {"pause_s": (2.0, 1.0)},
        {"rate_hz": 0.0},
        {"amplitude_sigma": -1.0},
    ],
)
def test_bad_config_is_a_value_error(kwargs) -> None:
    with pytest.raises(ValueError):
        StudyConfig(**kwargs)


def test_all_unusable_when_asked() -> None:
    demos = simulate_study(TEA, StudyConfig(n_demonstrators=1, p_tracking_lost=0.0, p_no_speech=1.0))
    assert demos and all(not d.usable and not d.utterances for d in demos)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 9),
    kind=st.sampled_from(["point", "beckon"]),
    amplitude=st.floats(0.3, 1.2),
    k=st.floats(1.2, 1.5),
)
def test_larger_amplitude_moves_more(seed: int, kind: str, amplitude: float, k: float) -> None:
    """Same gesture, same random draws, larger amplitude: more movement activity, on average.

    Not for every single draw: the rendering's tremor and timing noise can make a 12%
    larger gesture of one draw measure 1% less (seed 248, point, 0.5 x 1.125), so the
    property is checked over eight draws and for at least 20% more amplitude.
    """
    rest = np.array([0.12, 0.35, 0.0] * 2)
    events = [GestureEvent(kind, 1, 0.5, ("kettle", "cup"))]

    def activity(a: float) -> float:
        total = 0.0
        for s in range(seed, seed + 8):
            frames, end = gesture_keyframes(np.random.default_rng(s), events, a, rest)
            joints = render_joints(np.random.default_rng(s), frames, math.ceil((end + 2.0) * 30), 30.0, a, 0.0)
            total += movement_activity(joints)
        return total

    assert activity(amplitude * k) > activity(amplitude)


def test_gerund() -> None:
    assert gerund("stir the tea") == "stirring the tea"
    assert gerund("make a cup of tea") == "making a cup of tea"
    assert gerund("pour the water") == "pouring the water"
    assert gerund("open the fridge") == "opening the fridge"
    assert gerund("put a teabag in the cup") == "putting a teabag in the cup"


def test_unknown_behaviors_fall_back_to_instructions() -> None:
    assert phrase_kind("ask_lemon") == "ask"
    assert phrase_kind("fold_towel") == "instruct"
    assert phrase_kind("remind") == "remind"
