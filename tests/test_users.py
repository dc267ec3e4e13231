"""Tests of assistlearn.users: profiles and the user cognitive model's tables."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistlearn.errors import ProfileError
from assistlearn.states import (
    N_LABELS,
    ActivityState,
    FunctioningState,
    MovementLabel,
    SpeechLabel,
    label_index,
)
from assistlearn.users import Profile, UserModel, bundled_profiles, load_profile

USERS = ("user1", "user2", "user3", "user4", "user5", "user6")
PAPER_PREFERENCES = {  # section "User Personalization"
    "user1": ("assertive", "high"),
    "user2": ("assertive", "medium"),
    "user3": ("assertive", "low"),
    "user4": ("suggestive", "high"),
    "user5": ("suggestive", "medium"),
    "user6": ("suggestive", "low"),
}
FOCUSED = FunctioningState.FOCUSED.index


def assert_distributions(model: UserModel) -> None:
    """Every row of every table is a probability distribution (checked here, not by ``check``)."""
    for table in (model.T_fnc, model.T_ac, model.step_next[:-1]):
        assert (table >= 0).all()
        np.testing.assert_allclose(table.sum(axis=-1), 1.0, rtol=0, atol=1e-12)
    assert (model.step_next[-1] == 0).all()  # the terminal step goes nowhere


def focus_probability(model: UserModel) -> np.ndarray:
    """``p[f, k, a]`` = P(the user is focused next | f, step k, labeled behavior a)."""
    return model.T_fnc[..., FOCUSED]


def preferred_action(act, model, k, f) -> int:
    speech, movement = model.profile.preferred_for(act.step_ids[k], FunctioningState(FunctioningState.names()[f]))
    return act.encode_action(int(act.appropriate[k, f]), speech, movement)


# -- the bundled users ----------------------------------------------------------------


def test_the_six_paper_users_are_bundled_with_their_preferences():
    assert bundled_profiles() == list(USERS)
    for user, (speech, movement) in PAPER_PREFERENCES.items():
        p = load_profile(user)
        assert (p.name, p.preferred_speech.value, p.preferred_movement.value) == (user, speech, movement)
    # Each user has its own seed, so no two users lapse the same way.
    assert len({load_profile(u).seed for u in USERS}) == 6


@pytest.mark.parametrize("compliance", [1.0, 0.9])
@pytest.mark.parametrize("user", USERS)
def test_tables_are_distributions(tea, user, compliance):
    model = UserModel.build(tea, load_profile(user), compliance)
    assert model.T_fnc.shape == (5, 12, 81, 5)
    assert model.T_ac.shape == (5, 5, 12, 5)
    assert model.step_next.shape == (12, 12)
    assert_distributions(model)
    assert model.profile.compliance == compliance


def strict(profile: Profile) -> Profile:
    """The profile with no partial success: only the preferred labels help."""
    return dataclasses.replace(profile, partial_success={"speech_only": 0.0, "movement_only": 0.0})


@pytest.mark.parametrize("compliance", [1.0, 0.9, 0.37])
@pytest.mark.parametrize("user", ["user1", "user5"])
def test_compliance_is_exactly_the_probability_of_focus(tea, user, compliance):
    model = UserModel.build(tea, strict(load_profile(user)), compliance)
    p = focus_probability(model)
    expected = np.zeros_like(p)
    for f in range(5):
        for k in range(tea.n_steps):
            expected[f, k, preferred_action(tea, model, k, f)] = compliance
    # Exactly c for the appropriate behavior with the preferred labels, exactly 0 for
    # anything else (with partial_success 0); the noise never touches it.
    assert np.array_equal(p, expected)


@pytest.mark.parametrize("user", USERS)
def test_only_the_appropriate_behavior_can_help_whatever_the_partial_success(tea, user):
    model = UserModel.build(tea, load_profile(user), 0.9)
    p = focus_probability(model)
    for f in range(5):
        for k in range(tea.n_steps):
            assert p[f, k, preferred_action(tea, model, k, f)] == 0.9
            wrong = np.arange(tea.n_actions) // N_LABELS != tea.appropriate[k, f]
            assert (p[f, k, wrong] == 0).all()
            assert p[f, k].max() == 0.9


def test_completing_a_step_needs_focus(tea):
    model = UserModel.build(tea, load_profile("user3"), 0.9)
    completed = 0
    assert (model.T_ac[1:, :, :, completed] == 0).all()
    assert (model.T_ac[FOCUSED, :, :, completed] == 1).all()


def test_partial_success(tea):
    profile = dataclasses.replace(load_profile("user1"), partial_success={"speech_only": 0.5, "movement_only": 0.25})
    model = UserModel.build(tea, profile, 0.8)
    p = focus_probability(model)
    k, f = tea.step_index("fill_kettle"), FOCUSED
    b = tea.behavior_index("instruct_next_step")
    assert p[f, k, tea.encode_action(b, "assertive", "high")] == 0.8
    assert p[f, k, tea.encode_action(b, "assertive", "low")] == pytest.approx(0.4)
    assert p[f, k, tea.encode_action(b, "other", "high")] == pytest.approx(0.2)
    assert p[f, k, tea.encode_action(b, "suggestive", "medium")] == 0.0
    # Another behavior with the preferred labels does not help at all.
    assert p[f, k, tea.encode_action("remind", "assertive", "high")] == 0.0
    assert_distributions(model)


def test_same_profile_same_tables_and_the_seed_matters(tea):
    profile = load_profile("user2")
    a = UserModel.build(tea, profile, 0.9)
    b = UserModel.build(tea, load_profile("user2"), 0.9)
    for name in ("T_fnc", "T_ac", "step_next"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    c = UserModel.build(tea, dataclasses.replace(profile, seed=profile.seed + 1), 0.9)
    assert not np.array_equal(a.T_fnc, c.T_fnc)
    assert not np.array_equal(a.T_ac, c.T_ac)
    # The seed only draws the noise: without noise it changes nothing.
    quiet = dataclasses.replace(profile, noise=0.0)
    assert profile.noise > 0
    d = UserModel.build(tea, quiet, 0.9)
    e = UserModel.build(tea, dataclasses.replace(quiet, seed=99), 0.9)
    assert np.array_equal(d.T_fnc, e.T_fnc) and np.array_equal(d.T_ac, e.T_ac)
    # ... and the noise never changes the desirable outcome.
    assert np.array_equal(focus_probability(a), focus_probability(d))


def test_declined_optional_steps_are_skipped(tea):
    profile = dataclasses.replace(load_profile("user1"), declines={"add_sugar": 0.3, "add_milk": 1.0})
    model = UserModel.build(tea, profile)
    nxt = model.step_next
    i = tea.step_index
    assert nxt[i("ask_sugar"), i("add_sugar")] == pytest.approx(0.7)
    assert nxt[i("ask_sugar"), i("ask_milk")] == pytest.approx(0.3)
    assert nxt[i("ask_milk"), i("teabag")] == 1.0
    assert nxt[i("ask_milk"), i("add_milk")] == 0.0
    assert nxt[i("invite"), i("faucet_on")] == 1.0
    assert_distributions(model)


def test_an_override_changes_the_preferred_labels_where_it_applies(tmp_path, tea):
    path = tmp_path / "u.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "u",
                "preferred": {"speech": "assertive", "movement": "high"},
                "overrides": [{"when": {"step": "ask_milk"}, "preferred": {"speech": "suggestive"}}],
            }
        )
    )
    model = UserModel.build(tea, strict(load_profile(path)), 1.0)
    p = focus_probability(model)
    k = tea.step_index("ask_milk")
    assert p[FOCUSED, k, tea.encode_action("ask_milk", "suggestive", "high")] == 1.0
    assert p[FOCUSED, k, tea.encode_action("ask_milk", "assertive", "high")] == 0.0
    k2 = tea.step_index("ask_sugar")
    assert p[FOCUSED, k2, tea.encode_action("ask_sugar", "assertive", "high")] == 1.0


# -- random valid profiles (Hypothesis) ----------------------------------------------

_prob = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def profiles(draw) -> Profile:
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    lapse = rng.dirichlet(np.ones(4))
    return Profile(
        name="random",
        preferred_speech=draw(st.sampled_from(list(SpeechLabel))),
        preferred_movement=draw(st.sampled_from(list(MovementLabel))),
        compliance=draw(_prob),
        partial_success={"speech_only": draw(_prob), "movement_only": draw(_prob)},
        lapse=dict(zip(FunctioningState.names()[1:], lapse.tolist())),
        persistence=draw(_prob),
        activity_persistence=draw(_prob),
        noise=draw(_prob),
        seed=draw(st.integers(0, 2**31)),
        declines={"add_sugar": draw(_prob), "add_milk": draw(_prob)},
    )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(profile=profiles())
def test_random_valid_profiles_give_distributions(tea, profile):
    model = UserModel.build(tea, profile)
    assert_distributions(model)
    p = focus_probability(model)
    c = profile.compliance
    ps = profile.partial_success
    pref = label_index(profile.preferred_speech, profile.preferred_movement)
    for f in range(5):
        for k in (0, 5, 11):
            b = tea.appropriate[k, f]
            for lab in range(N_LABELS):
                s_ok, m_ok = lab // 3 == pref // 3, lab % 3 == pref % 3
                want = c if s_ok and m_ok else c * ps["speech_only"] if s_ok else c * ps["movement_only"] if m_ok else 0
                assert p[f, k, b * N_LABELS + lab] == pytest.approx(want, abs=1e-12)
            others = np.arange(tea.n_actions) // N_LABELS != b
            assert (p[f, k, others] == 0).all()
    # Same profile, same tables.
    again = UserModel.build(tea, profile)
    assert np.array_equal(model.T_fnc, again.T_fnc) and np.array_equal(model.T_ac, again.T_ac)


# -- bad profiles ----------------------------------------------------------------------

BASE = {"name": "u", "preferred": {"speech": "assertive", "movement": "high"}}

BAD_PROFILES = {
    "lapse does not sum to 1": ({"lapse": {"distracted": 0.5, "memory_lapse": 0.3}}, "lapse", "sum"),
    "activity response does not sum to 1": (
        {"activity_response": {"distracted": {"idle": 0.5}}}, "activity_response.distracted", "sum",
    ),
    "unknown label": ({"preferred": {"speech": "shouty", "movement": "high"}}, "preferred.speech", "shouty"),
    "unknown field": ({"colour": "red"}, "colour", "unknown field"),
    "compliance above 1": ({"compliance": 1.5}, "compliance", "1.5"),
    "compliance of the wrong type": ({"compliance": "high"}, "compliance", "number"),
    "seed of the wrong type": ({"seed": 1.5}, "seed", "integer"),
    "unknown functioning in lapse": ({"lapse": {"focused": 1.0}}, "lapse.focused", "unknown field"),
    "a focused user who cannot complete": (
        {"activity_response": {"focused": {"idle": 1.0}}}, "activity_response.focused", "complete",
    ),
    "unknown functioning in an override": (
        {"overrides": [{"when": {"functioning": "sleepy"}, "preferred": {"speech": "other"}}]},
        "overrides.0.when.functioning", "sleepy",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_PROFILES))
def test_bad_profile_names_the_file_and_the_field(tmp_path, case):
    changes, field, fragment = BAD_PROFILES[case]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**BASE, **changes}), encoding="utf-8")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    err = info.value
    assert err.file == str(path) and err.field == field
    assert str(path) in str(err) and f"'{field}'" in str(err)
    assert fragment in str(err)


def test_bad_values_under_keys_of_mixed_types(tmp_path):
    # YAML keys need not be strings; two bad values under an int and a str key.
    path = tmp_path / "bad.yaml"
    path.write_text(
        "name: u\npreferred: {speech: assertive, movement: high}\ndeclines: {1: 2.0, add_sugar: 3.0}\n", encoding="utf-8"
    )
    with pytest.raises(ProfileError, match="maximum") as info:
        load_profile(path)
    assert info.value.field == "declines.1" and str(path) in str(info.value)


def test_missing_preferred_labels(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"name": "u"}), encoding="utf-8")
    with pytest.raises(ProfileError, match="missing") as info:
        load_profile(path)
    assert info.value.field == "preferred" and str(path) in str(info.value)


def test_the_base_profile_loads(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(yaml.safe_dump(BASE), encoding="utf-8")
    p = load_profile(path)
    assert (p.preferred_speech, p.preferred_movement, p.compliance) == (SpeechLabel.ASSERTIVE, MovementLabel.HIGH, 1.0)
    assert p.source == str(path)


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"overrides": [{"when": {"step": "nope"}, "preferred": {"speech": "other"}}]}, "overrides.0.when.step"),
        ({"overrides": [{"when": {"step": ["stir", "nope"]}, "preferred": {"speech": "other"}}]},
         "overrides.0.when.step.1"),  # which of the list, as an activity's rules say
        ({"declines": {"nope": 0.5}}, "declines.nope"),
        ({"declines": {"stir": 0.5}}, "declines.stir"),  # not an optional step
    ],
)
def test_a_profile_naming_steps_the_activity_lacks_fails_when_the_model_is_built(tmp_path, tea, changes, field):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**BASE, **changes}), encoding="utf-8")
    profile = load_profile(path)  # the profile alone does not know the activity
    with pytest.raises(ProfileError) as info:
        UserModel.build(tea, profile)
    assert info.value.field == field
    assert str(path) in str(info.value) and f"'{field}'" in str(info.value)


def test_not_yaml_and_missing_profiles(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [x\n", encoding="utf-8")
    with pytest.raises(ProfileError, match="not valid YAML") as info:
        load_profile(path)
    assert str(path) in str(info.value)
    with pytest.raises(ProfileError, match="user1"):
        load_profile("user7")


@pytest.mark.parametrize("text, said", [
    ("name: a\n---\nname: b\n", "at line 2 (expected a single document in the stream, but found another document)"),
    ("name: a\n\tpreferred: x\n", "at line 2 (while scanning for the next token, found character '\\t' that cannot start"),
])
def test_yaml_a_profile_cannot_be_read_as_says_why(tmp_path, text, said):
    """Was "not valid YAML at line 2" alone: a second document (a stray ``---``) or a tab."""
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    assert str(info.value).startswith(f"{path}: not valid YAML {said}"), str(info.value)


def test_compliance_argument_is_checked(tea):
    with pytest.raises(ValueError, match="1.5"):
        UserModel.build(tea, load_profile("user1"), 1.5)


def test_reward_table_is_table_5():
    R = UserModel.reward_table(3)
    names = FunctioningState.names()
    for k in range(3):
        for f, fname in enumerate(names):
            for a, aname in enumerate(ActivityState.names()):
                if aname in ("repeating", "incorrect", "declining") or (aname == "idle" and fname != "focused"):
                    want = -0.4
                elif k == 2 and fname == "focused" and aname == "completed":
                    want = 1.0
                else:
                    want = 0.0
                assert R[k, f, a] == want, (k, fname, aname)
