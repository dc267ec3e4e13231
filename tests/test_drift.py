"""Tests of drifting users: profiles' ``drift``, ``build_phases``, the environment, ``optimum``.

A drifting user's entries apply cumulatively from their episodes on; the
environment switches tables between resets and nothing else; a profile without
drift behaves exactly as before; a bad entry is one line naming the file and field.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
import yaml

import assistlearn  # noqa: F401  (registers the environments)
from assistlearn.states import FunctioningState, MovementLabel, SpeechLabel
from assistlearn.users import (
    AssistanceEnv,
    DriftEntry,
    UserModel,
    applying_phases,
    build_phases,
    load_profile,
    phase_at,
    phase_in_force,
    preference_groups,
)
from assistlearn.users.env import cumulative
from assistlearn.users.optimum import solve
from cli_support import assert_ok, assert_user_error, run, said_lines

BASE = {"name": "u", "preferred": {"speech": "assertive", "movement": "high"}, "noise": 0.2, "seed": 5}
DRIFT = [
    {"from_episode": 3, "preferred": {"speech": "suggestive"}, "compliance": 0.8},
    {"from_episode": 6, "overrides": [{"when": {"step": "ask_milk"}, "preferred": {"movement": "low"}}]},
]


def write(folder, data: dict, name: str = "u.yaml"):
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture
def drifting(tmp_path):
    return write(tmp_path, {**BASE, "kind": "drifting", "compliance": 0.9, "drift": DRIFT})


# -- the profile ----------------------------------------------------------------------------


def test_drift_entries_apply_cumulatively(drifting):
    p = load_profile(drifting)
    assert p.kind == "drifting"
    assert p.drift[0] == DriftEntry(3, SpeechLabel.SUGGESTIVE, None, None, 0.8)
    assert p.drift[1].preferred_speech is None and p.drift[1].compliance is None
    (e0, base), (e1, one), (e2, two) = p.phases()
    assert (e0, e1, e2) == (0, 3, 6)
    assert all(q.drift == () for q in (base, one, two))
    assert (base.preferred_speech, base.preferred_movement, base.compliance) == ("assertive", "high", 0.9)
    assert (one.preferred_speech, one.preferred_movement, one.compliance) == ("suggestive", "high", 0.8)
    # Entry 2 changes the profile as entry 1 left it: suggestive and 0.8 stay.
    assert (two.preferred_speech, two.compliance) == ("suggestive", 0.8)
    assert two.preferred_for("ask_milk", FunctioningState.FOCUSED) == (SpeechLabel.SUGGESTIVE, MovementLabel.LOW)
    assert two.preferred_for("stir", FunctioningState.FOCUSED) == (SpeechLabel.SUGGESTIVE, MovementLabel.HIGH)
    assert not one.overrides and two.overrides[0].origin == "drift.1.overrides.0"


def test_a_profile_without_drift_has_one_phase(tmp_path):
    p = load_profile(write(tmp_path, BASE))
    assert p.drift == () and p.kind is None
    assert p.phases() == ((0, p),)


def test_build_phases_and_the_compliance_override(tea, drifting):
    profile = load_profile(drifting)
    phases = build_phases(tea, profile)
    assert [ph.from_episode for ph in phases] == [0, 3, 6]
    assert [ph.model.profile.compliance for ph in phases] == [0.9, 0.8, 0.8]
    # A command line's compliance replaces the base's; a drift entry's still applies from its episode.
    assert [ph.model.profile.compliance for ph in build_phases(tea, profile, 1.0)] == [1.0, 0.8, 0.8]
    k, f = tea.step_index("fill_kettle"), FunctioningState.FOCUSED.index
    b = tea.behavior_index("instruct_next_step")
    focus = [ph.model.T_fnc[f, k, :, f] for ph in phases]
    assert focus[0][tea.encode_action(b, "assertive", "high")] == 0.9
    assert focus[1][tea.encode_action(b, "suggestive", "high")] == 0.8
    assert focus[1][tea.encode_action(b, "assertive", "high")] == 0.0
    # Without drift: one phase, the model UserModel.build gives.
    plain = load_profile("user3")
    (only,) = build_phases(tea, plain, 0.9)
    model = UserModel.build(tea, plain, 0.9)
    assert only.from_episode == 0
    assert all(np.array_equal(getattr(only.model, t), getattr(model, t)) for t in ("T_fnc", "T_ac", "step_next"))


def test_phase_at_takes_the_last_phase_that_started(tea, tmp_path):
    phases = build_phases(tea, load_profile(write(tmp_path, {**BASE, "drift": [{"from_episode": 0, "compliance": 0.5}, *DRIFT]})))
    assert [phase_at(phases, e) for e in (0, 1, 2, 3, 5, 6, 100)] == [1, 1, 1, 2, 2, 3, 3]
    with pytest.raises(ValueError, match="-1"):
        phase_at(phases, -1)


def test_the_optimum_of_each_phase(tiny_activity, tmp_path):
    # The tiny activity (two steps a, b; conftest): value iteration is instant.
    tiny, activity = tiny_activity, tiny_activity.source
    drift = [DRIFT[0], {"from_episode": 6, "overrides": [{"when": {"step": "b"}, "preferred": {"movement": "low"}}]}]
    user = write(tmp_path, {**BASE, "compliance": 0.9, "drift": drift})
    phases = build_phases(tiny, load_profile(user))
    sols = [solve(ph.model) for ph in phases]
    # Lower compliance from episode 3 on: a lower optimum.
    assert sols[1].expected_return < sols[0].expected_return
    b_focused = tiny.encode("b", "focused", "idle")
    labels = [tiny.action_names(int(sol.policy[b_focused])) for sol in sols]
    assert [(x["speech"], x["movement"]) for x in labels] == [("assertive", "high"), ("suggestive", "high"), ("suggestive", "low")]
    result = run("optimum", "--user", user, "--activity", activity)
    assert_ok(result)
    out = " ".join(result.stdout.split())
    for ph, sol in zip(phases, sols):
        assert f"from episode {ph.from_episode}: expected cumulative reward {sol.expected_return:.4f}" in out
    assert out.count("Optimal behavior") == 1
    everything = run("optimum", "--user", user, "--activity", activity, "--all-phases")
    assert_ok(everything)
    assert " ".join(everything.stdout.split()).count("Optimal behavior") == 3


def test_optimums_phase_lines_fit_80_columns_with_words_whole(tiny_activity, tmp_path):
    """Each phase's line ("from episode 31: expected cumulative reward ...; discounted value ...") is
    longer than 80 columns; it used to be cut by the terminal inside "discounted value"."""
    user = write(tmp_path, {**BASE, "drift": [{"from_episode": 31, "compliance": 0.9}]})
    result = run("optimum", "--user", user, "--activity", tiny_activity.source, env={"COLUMNS": "80"})
    assert_ok(result)
    lines = result.stdout.splitlines()
    assert all(len(line) <= 80 for line in lines), lines
    said = [line for line in said_lines(result.stdout) if line.startswith("from episode")]
    assert len(said) == 2 and all(re.fullmatch(r"from episode \d+: expected cumulative reward -?\d\.\d{4} \(std "
                                               r"\d\.\d{4}\); discounted value -?\d\.\d{4}", line) for line in said), said


def test_a_drift_entry_at_episode_0_shadows_the_base_in_optimum_and_the_experiments(tiny_activity, tmp_path):
    # The base never applies: optimum shows the entry's phase from episode 0, once, as the experiments run it.
    from assistlearn.experiments.cases import UserCase

    drift = [{"from_episode": 0, "compliance": 0.5}, DRIFT[0]]
    user = write(tmp_path, {**BASE, "compliance": 0.9, "drift": drift})
    phases = build_phases(tiny_activity, load_profile(user))
    assert applying_phases(phases) == (1, 2) and applying_phases(phases, 3) == (1,)
    assert UserCase.build(tiny_activity, load_profile(user), 0, 0, 0.9, 3).phase_ids == (1,)
    result = run("optimum", "--user", user, "--activity", tiny_activity.source, "--all-phases")
    assert_ok(result)
    out = " ".join(result.stdout.split())
    shadowed, first = (solve(phases[j].model).expected_return for j in (0, 1))
    assert out.count("from episode 0:") == 1 and out.count("Optimal behavior") == 2
    assert f"from episode 0: expected cumulative reward {first:.4f}" in out
    assert f"{shadowed:.4f}" not in out


def test_the_phase_in_force_is_named_among_the_phases_that_apply(drifting, tmp_path):
    named = [str(phase_in_force(load_profile(drifting), e)) for e in (0, 2, 3, 5, 6, 99)]
    assert named == ["phase 1 of 3, from episode 0"] * 2 + ["phase 2 of 3, from episode 3"] * 2 + [
        "phase 3 of 3, from episode 6"] * 2
    assert phase_in_force(load_profile("user1"), 5) is None  # no drift, no phase
    # An entry at episode 0 shadows the base, which is never in force: not counted.
    shadowing = write(tmp_path, {**BASE, "drift": [{"from_episode": 0, "compliance": 0.5}, DRIFT[0]]}, "s.yaml")
    assert phase_in_force(load_profile(shadowing), 0).to_dict() == {"number": 1, "of": 2, "from_episode": 0}
    assert phase_in_force(load_profile(shadowing), 3).to_dict() == {"number": 2, "of": 2, "from_episode": 3}


# -- the environment ----------------------------------------------------------------------------


def rollout(env, seed, n_episodes: int, n_steps: int = 60) -> list:
    actions = np.random.default_rng(1).integers(0, 81, size=n_steps)
    out = []
    for e in range(n_episodes):
        obs, _ = env.reset(seed=seed if e == 0 else None)
        out.append(obs)
        for a in actions:
            obs, reward, terminated, truncated, _ = env.step(int(a))
            out.append((obs, reward))
            if terminated or truncated:
                break
    return out


def test_the_env_switches_to_the_phase_of_each_reset(tea, drifting):
    env = AssistanceEnv(tea, drifting)
    assert [ph.from_episode for ph in env.phases] == [0, 3, 6]
    seen = []
    for _ in range(8):
        env.reset(seed=0)
        seen.append((env.user_episode, env.model is env.phases[phase_at(env.phases, env.user_episode)].model))
        assert np.array_equal(env._cdf_fnc, cumulative(env.model.T_fnc))
        assert np.array_equal(env._cdf_ac, cumulative(env.model.T_ac))
    assert seen == [(e, True) for e in range(8)]
    assert env.model is env.phases[2].model and env.compliance == 0.8
    # Phase 1's tables from the fourth reset (episode 3) on, not before.
    env = AssistanceEnv(tea, drifting)
    models = []
    for _ in range(4):
        env.reset()
        models.append(env.model)
    assert models[:3] == [env.phases[0].model] * 3 and models[3] is env.phases[1].model


def test_learning_in_chunks_is_learning_at_once(tea, drifting):
    # One reset per episode: learn(env, 2) then learn(env, 3) meets the user's episodes 0-4,
    # and so the phases, as learn(env, 5) does (an extra reset between would bring a change early).
    from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
    from assistlearn.agents.pooled import PooledLearner

    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer())
    agents, envs = [PooledLearner(spec, seed=1) for _ in range(2)], [AssistanceEnv(tea, drifting) for _ in range(2)]
    agents[0].learn(envs[0], 5, env_seed=3)
    agents[1].learn(envs[1], 2, env_seed=3)
    first = agents[1].history_
    agents[1].learn(envs[1], 3)
    assert first + agents[1].history_ == agents[0].history_
    assert envs[0].user_episode == envs[1].user_episode == 4 and envs[1].model is envs[1].phases[1].model
    assert np.array_equal(agents[0].succ, agents[1].succ) and agents[1].episodes == 5


def test_episode_offset(tea, drifting):
    env = gym.make("assistlearn/TeaMaking-v0", user=str(drifting), episode_offset=5).unwrapped
    assert env.user_episode == 5 and env.model is env.phases[1].model  # before the first reset too
    env.reset(seed=0)
    assert (env.user_episode, env.model) == (5, env.phases[1].model)
    env.reset()
    assert (env.user_episode, env.model) == (6, env.phases[2].model)
    with pytest.raises(ValueError, match="episode_offset"):
        AssistanceEnv(tea, drifting, episode_offset=-1)


def test_no_drift_behaves_as_before(tea, tmp_path):
    """Without drift, or before it, the same seed gives the same trajectory (one uniform per reset)."""
    plain = write(tmp_path, BASE, "plain.yaml")
    empty = write(tmp_path, {**BASE, "drift": []}, "empty.yaml")
    later = write(tmp_path, {**BASE, "drift": [{"from_episode": 4, "preferred": {"movement": "low"}}]}, "later.yaml")
    reference = rollout(AssistanceEnv(tea, plain, 0.9), 11, 4)
    assert rollout(AssistanceEnv(tea, empty, 0.9), 11, 4) == reference
    assert rollout(AssistanceEnv(tea, later, 0.9), 11, 4) == reference
    assert rollout(gym.make("assistlearn/TeaMaking-v0", user=str(plain), compliance=0.9), 11, 4) == reference
    env = AssistanceEnv(tea, plain, 0.9)
    assert len(env.phases) == 1 and env.model is env.phases[0].model
    # The model's tables are UserModel.build's, whatever the episode.
    model = UserModel.build(tea, load_profile(plain), 0.9)
    for _ in range(3):
        env.reset()
        assert np.array_equal(env._cdf_fnc, cumulative(model.T_fnc)) and np.array_equal(env.model.T_ac, model.T_ac)


# -- preference groups ----------------------------------------------------------------------------


def test_preference_groups(tea, tmp_path):
    assert (preference_groups(tea, load_profile("user1")) == 0).all()
    p = load_profile(write(tmp_path, {**BASE, "overrides": [
        {"when": {"step": ["ask_sugar", "add_sugar"]}, "preferred": {"speech": "other"}},
        {"when": {"functioning": "apathetic"}, "preferred": {"movement": "low"}},
        {"when": {"step": "stir"}, "preferred": {"speech": "other"}},
    ]}))  # fmt: skip
    groups = preference_groups(tea, p)
    assert groups.shape == (tea.n_states,) and groups.dtype.kind == "i"
    # invite/focused (assertive, high), invite/apathetic (assertive, low), ask_sugar (other, high).
    assert groups[: 2 * 25].max() == 1 and sorted(set(groups.tolist())) == [0, 1, 2]  # by first appearance
    for s in range(tea.n_states):
        k, f, _ = tea.decode(s)
        for t in range(0, tea.n_states, 7):
            k2, f2, _ = tea.decode(t)
            same = p.preferred_for(tea.step_ids[k], f) == p.preferred_for(tea.step_ids[k2], f2)
            assert (groups[s] == groups[t]) == same
    assert groups[tea.encode("stir", "focused", "idle")] == groups[tea.encode("ask_sugar", "distracted", "idle")]
    graded = load_profile(write(tmp_path, {**BASE, "partial_success": {"speech_only": 0.5}}, "graded.yaml"))
    assert (preference_groups(tea, graded) == 0).all()


# -- bad drift entries through the command ------------------------------------------------------------

BAD_DRIFT = {
    "episode below 0": ([{"from_episode": -1, "compliance": 0.5}], "drift.0.from_episode", "minimum"),
    "episode not an integer": ([{"from_episode": 2.5, "compliance": 0.5}], "drift.0.from_episode", "integer"),
    "no episode": ([{"compliance": 0.5}], "drift.0.from_episode", "missing"),
    "unknown field": ([{"from_episode": 3, "colour": "red"}], "drift.0.colour", "unknown field"),
    "nothing changes": ([{"from_episode": 3}], "drift.0", "at least one"),
    "unknown label": ([DRIFT[0], {"from_episode": 9, "preferred": {"speech": "shouty"}}], "drift.1.preferred.speech", "shouty"),
    "unknown step": ([{"from_episode": 3, "overrides": [{"when": {"step": "dance"}, "preferred": {"speech": "other"}}]}],
                     "drift.0.overrides.0.when.step", "dance"),
    "unknown functioning": ([{"from_episode": 3, "overrides": [{"when": {"functioning": "sleepy"}, "preferred": {"speech": "other"}}]}],
                            "drift.0.overrides.0.when.functioning", "sleepy"),
    "an override that never applies": ([{"from_episode": 3, "overrides": [
        {"when": {"step": "stir"}, "preferred": {"speech": "other"}},
        {"when": {"step": "stir", "functioning": "apathetic"}, "preferred": {"movement": "low"}}]}],
        "drift.0.overrides.1.when", "matched first by drift.0.overrides.0"),
    "episodes not increasing": ([DRIFT[0], {**DRIFT[1], "from_episode": 3}], "drift.1.from_episode", "increasing"),
    "compliance above 1": ([{"from_episode": 3, "compliance": 1.5}], "drift.0.compliance", "1.5"),
    "compliance not finite": ([{"from_episode": 3, "compliance": float("nan")}], "drift.0.compliance", "finite"),
    "kind not a label": ("kind", "kind", "match"),
    # each entry is a phase whose tables every command builds: 80,000 of them took assist about 60 GB
    "more entries than allowed": ([{"from_episode": e, "compliance": 0.5 + e % 2 / 4} for e in range(1001)], "drift",
                                  "1,001 entries, more than the 1,000 allowed"),
}  # fmt: skip


@pytest.mark.parametrize("case", BAD_DRIFT)
def test_a_bad_drift_entry_is_one_line_naming_the_file_and_field(tmp_path, case):
    drift, field, fragment = BAD_DRIFT[case]
    data = {**BASE, "kind": "two words"} if drift == "kind" else {**BASE, "drift": drift}
    bad = write(tmp_path, data, "bad.yaml")
    line = assert_user_error(run("optimum", "--user", bad), bad, f"field '{field}'", fragment)
    assert line.count(str(bad)) == 1
