"""The pooled learner: its rules, the plain agent against the batched trainer, drift, saving."""

from __future__ import annotations

import io

import gymnasium as gym
import numpy as np
import pytest
import yaml

import assistlearn  # noqa: F401  (registers the environments)
from assistlearn.agents import blocks, evidence
from assistlearn.agents.batched import RunSpec, train_batch
from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.learners import learner_config, load_agent, make_agent
from assistlearn.agents.pooled import PooledConfig, PooledLearner, block_layout, level_cells, n_scores
from assistlearn.agents.qlearning import QLearningUCB
from assistlearn.errors import ModelFileError
from assistlearn.states import N_FUNCTIONING, N_LABELS
from assistlearn.users import build_phases, load_profile, preference_groups
from assistlearn.users.drift import phase_at


@pytest.fixture(scope="module")
def profiles(tmp_path_factory):
    root = tmp_path_factory.mktemp("profiles")
    by_f = {"name": "byf", "preferred": {"speech": "assertive", "movement": "medium"}, "noise": 0.2, "seed": 3,
            "overrides": [
                {"when": {"functioning": ["distracted", "apathetic"]}, "preferred": {"speech": "suggestive", "movement": "high"}},
                {"when": {"functioning": ["memory_lapse", "misjudgment"]}, "preferred": {"speech": "suggestive", "movement": "low"}},
            ]}
    drift = {"name": "drifter", "preferred": {"speech": "assertive", "movement": "high"}, "seed": 4,
             "partial_success": {"speech_only": 0.4},
             "drift": [{"from_episode": 6, "preferred": {"speech": "other", "movement": "low"}},
                       {"from_episode": 11, "preferred": {"movement": "medium"}, "compliance": 0.8}]}
    paths = {}
    for p in (by_f, drift):
        paths[p["name"]] = root / f"{p['name']}.yaml"
        paths[p["name"]].write_text(yaml.safe_dump(p))
    return paths


class _MistakenProposer:
    """The activity's answer, except in every third state, where it proposes its second choice first."""

    def rank_behaviors(self, activity):
        ranking = np.array(GroundTruthProposer().rank_behaviors(activity))
        ranking[::3, [0, 1]] = ranking[::3, [1, 0]]
        return ranking


def _spec(activity, method):
    if method == "rl_only":
        return CandidateSpec.all_actions(activity)
    return CandidateSpec.from_proposer(activity, _MistakenProposer() if method == "mistaken" else GroundTruthProposer())


def _groups(activity, profile, compliance):
    return tuple(preference_groups(activity, p) for _, p in load_profile(profile).phases())


def _plain(activity, user, compliance, method, env_seed, agent_seed, n, config, max_steps=10_000, snapshot=None):
    env = gym.make("assistlearn/Assistance-v0", activity=activity, user=user, compliance=compliance, max_episode_steps=max_steps)
    groups = _groups(activity, user, compliance) if "given" in config.levels else (None,)
    agent = PooledLearner(_spec(activity, method), config, seed=agent_seed, groups=groups[0])
    snaps = {}
    phases = env.unwrapped.phases

    def after(episode, stats):
        if episode + 1 == snapshot:
            snaps[snapshot] = agent.greedy_policy()
        new, old = phase_at(phases, episode + 1), phase_at(phases, episode)
        if new != old:  # told the change (only the information limit is)
            if config.forget_on_change:
                agent.forget()
            if groups[0] is not None:
                agent.cells = level_cells(config, activity.n_steps, activity.n_behaviors, groups[min(new, len(groups) - 1)])

    history = agent.learn(env, n, env_seed=env_seed, callback=after).history_
    return agent, history, snaps


def _run(activity, user, compliance, method, env_seed, agent_seed, config):
    phases = build_phases(activity, load_profile(user), compliance)
    groups = _groups(activity, user, compliance) if "given" in getattr(config, "levels", ()) else ()
    return RunSpec(phases[0].model, _spec(activity, method), env_seed, agent_seed, phases=phases, groups=groups)


COMBOS = [
    ("user1", 1.0, "oracle", 0, 10, 25, PooledConfig()),
    ("user4", 0.9, "oracle", 1, 11, 25, PooledConfig()),
    ("byf", 0.9, "oracle", 2, 12, 25, PooledConfig()),
    ("drifter", 1.0, "oracle", 3, 13, 18, PooledConfig()),
    ("user6", 0.9, "rl_only", 4, 14, 6, PooledConfig()),
    ("byf", 1.0, "oracle", 5, 15, 20, PooledConfig(levels=("all", "step"), state_level=False, z=0.5)),
    ("drifter", 0.9, "oracle", 6, 16, 18, learner_config("limit")),
    ("user3", 0.9, "mistaken", 7, 17, 25, PooledConfig()),
    ("drifter", 1.0, "mistaken", 8, 18, 18, PooledConfig()),
]


@pytest.mark.parametrize("user, compliance, method, env_seed, agent_seed, n, config", COMBOS)
def test_batched_equals_the_plain_pooled_agent(tea, profiles, user, compliance, method, env_seed, agent_seed, n, config):
    user = profiles.get(user, user)
    agent, history, snaps = _plain(tea, user, compliance, method, env_seed, agent_seed, n, config, snapshot=5)
    runs = [_run(tea, user, compliance, method, env_seed, agent_seed, config)] * 2
    result = train_batch(runs, n, config, snapshots=(5,))
    for row in range(2):
        assert result.steps[row].tolist() == [h.steps for h in history]
        assert result.returns[row].tolist() == [h.total_reward for h in history]
        assert result.undesirable[row].tolist() == [h.undesirable for h in history]
        for name in ("succ", "fail", "cusum", "score", "remap"):
            np.testing.assert_allclose(getattr(result, name)[row][: getattr(agent, name).size], getattr(agent, name), rtol=0, atol=1e-9)
        assert np.array_equal(result.counts[row], agent.counts)
        assert np.array_equal(result.depth[row], agent.depth)
        assert np.array_equal(result.greedy_at[5][row], snaps[5])
        assert np.array_equal(result.greedy_policy()[row], agent.greedy_policy())
    if method == "mistaken":  # the proposer's mistakes were met and the fallback widened them, alike
        assert (agent.depth > 1).any()
    if "drifter" in str(user) and compliance == 1.0:  # the change test fired and forgot, alike in both
        own = agent.cells[-1].ravel()
        assert agent.succ[own].sum() + agent.fail[own].sum() < agent.visits.sum()


def test_the_paper_learner_meets_a_drifting_user_the_same_way_in_both(tea, profiles):
    config = learner_config("paper")
    env = gym.make("assistlearn/Assistance-v0", activity=tea, user=profiles["drifter"], compliance=1.0)
    agent = QLearningUCB(_spec(tea, "oracle"), config, seed=9)
    history = agent.learn(env, 14, env_seed=8).history_
    result = train_batch([_run(tea, profiles["drifter"], 1.0, "oracle", 8, 9, config)], 14, config)
    assert result.returns[0].tolist() == [h.total_reward for h in history]
    np.testing.assert_allclose(result.q[0], agent.q, rtol=0, atol=1e-12)


def test_a_drifting_user_changes_at_the_episode_the_profile_says(tea, profiles):
    # Greedy play of a policy learned on phase 0 keeps helping until episode 6, then fails.
    phases = build_phases(tea, load_profile(profiles["drifter"]), 1.0)
    assert [p.from_episode for p in phases] == [0, 6, 11]
    assert phases[2].model.profile.compliance == 0.8
    assert phases[1].model.profile.preferred_speech.value == "other"


def test_level_cells_are_numbered_apart_and_group_as_named(tea):
    cells = level_cells(PooledConfig(), tea.n_steps, tea.n_behaviors)
    assert cells.shape == (7, tea.n_states, tea.n_actions)
    s1, s2 = tea.encode("invite", "focused", "idle"), tea.encode("teabag", "focused", "completed")
    s3 = tea.encode("invite", "distracted", "idle")
    assert cells[0, s1, 3] == cells[0, s2, 3 + N_LABELS] != cells[0, s1, 4]  # all states: by label only
    assert cells[1, s1, 3] == cells[1, s2, 3] != cells[1, s3, 3]  # functioning
    assert cells[2, s1, 3] == cells[2, s3, 3] != cells[2, s2, 3]  # step
    assert len(np.unique(cells[6])) == tea.n_states * tea.n_actions  # the state's own
    levels = [set(np.unique(c)) for c in cells]
    assert all(a.isdisjoint(b) for i, a in enumerate(levels) for b in levels[i + 1 :])


def _tiny(config=None):
    config = config or PooledConfig()
    cells = level_cells(config, 1, 1)
    remap = blocks.initial_remap(cells.max() + 1, block_layout(config, cells)[1], N_FUNCTIONING)
    C = cells.max() + 1
    return cells, remap, np.zeros(C), np.zeros(C), np.zeros((C, evidence.TEST_COLUMNS)), np.zeros(n_scores(config))


def test_evidence_pools_a_label_that_helped_into_an_unseen_state():
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    for _ in range(3):
        evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, True, True, config.kappa_state, config.state_level, config.rho, config.threshold)
    seen = evidence.predict(cells, remap, succ, fail, score, 0, 4, config.kappa_state, True)[0]
    unseen = evidence.predict(cells, remap, succ, fail, score, 7, 4, config.kappa_state, True)[0]
    other = evidence.predict(cells, remap, succ, fail, score, 7, 5, config.kappa_state, True)[0]
    assert seen > unseen > other == pytest.approx(0.5)
    cand = np.ones(N_LABELS, bool)
    assert evidence.choose(cells, remap, succ, fail, score, 7, cand, np.zeros(N_LABELS), 2.0, True, config.z, True) == 4


def test_a_run_of_failures_after_success_forgets_the_group():
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    for _ in range(40):
        evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, True, True, config.kappa_state, config.state_level, config.rho, config.threshold)
    c = cells[0, 0, 4]
    assert succ[c] == 40
    evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, False, True, config.kappa_state, config.state_level, config.rho, config.threshold)
    assert succ[c] == 40  # one failure of a user who always complied is not yet a change
    for _ in range(3):
        evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, False, True, config.kappa_state, config.state_level, config.rho, config.threshold)
    # four are not either: 21 * 43/3 * 11 * 9 = 10^4.47 times likelier under a fresh start
    # (Beta(1, 1) learned on the run) than under what was known, not 10^5
    assert succ[c] == 40
    evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, False, True, config.kappa_state, config.state_level, config.rho, config.threshold)
    assert succ[c] == 0 and fail[c] >= 1  # the fifth (x 46/6): the user changed, the old evidence is gone


def test_a_change_seen_by_a_group_forgets_the_states_own_evidence_there():
    # Label 4 helped 40 times in state 0 and 5 times in state 1 (focused, both); then it fails
    # in state 0 until the change test fires. State 1's own five helps are of the user before
    # the change too: forgotten with the group's, not kept until state 1 fails five times itself.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    args = (config.kappa_state, config.state_level, config.rho, config.threshold)
    for s, n in ((0, 40), (1, 5)):
        for _ in range(n):
            evidence.update(cells, remap, succ, fail, cusum, score, s, 4, True, True, *args)
    own_1 = cells[-1, 1, 4]
    assert succ[own_1] == 5
    for _ in range(8):
        evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, False, True, *args)
    assert succ[cells[0, 0, 4]] == 0  # the change was seen
    assert succ[own_1] == 0 and fail[own_1] == 0


def test_a_change_in_a_group_forgets_the_finer_levels_inside_it_and_nothing_else():
    # Label 4 helped in states 0 and 1 (focused) and 7 (distracted). A change seen by the
    # focused states' cell forgets what lies inside it (the focused states' own cells, their
    # step-and-functioning cell) and keeps the distracted state's and the coarser all-states cell.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    args = (config.kappa_state, config.state_level, config.rho, config.threshold)
    for s in (0, 1, 7):
        for _ in range(5):
            evidence.update(cells, remap, succ, fail, cusum, score, s, 4, True, True, *args)
    level = config.levels.index("functioning")
    cusum[cells[level, 0, 4]] = config.threshold  # the next failure there is past the threshold
    evidence._count(cells, remap, succ, fail, cusum, level, 0, 4, False, 0.9, config.threshold)
    sf = config.levels.index("step_functioning")
    forgotten = [cells[-1, 0, 4], cells[-1, 1, 4], cells[sf, 0, 4]]
    kept = [cells[-1, 7, 4], cells[sf, 7, 4], cells[0, 0, 4]]
    assert [succ[c] for c in forgotten] == [0, 0, 0]
    assert [succ[c] for c in kept] == [5, 5, 15]


def test_states_that_differ_are_not_a_change():
    # Label 4 helped 20 times in each of states 0-3 and fails in state 7, tried 30 times
    # running (a robot searching there). The all-states cell's own rate (80 of 80) would
    # read the run as a change; each try is judged by its state's own evidence instead, and
    # state 7 has shown that label 4 fails there: nothing is forgotten.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    args = (config.kappa_state, config.state_level, config.rho, config.threshold)
    for s in range(4):
        for _ in range(20):
            evidence.update(cells, remap, succ, fail, cusum, score, s, 4, True, True, *args)
    for _ in range(30):
        evidence.update(cells, remap, succ, fail, cusum, score, 7, 4, False, True, *args)
    assert succ[cells[0, 0, 4]] == 80 and fail[cells[0, 0, 4]] == 30
    assert succ[cells[-1, 0, 4]] == 20


def test_a_user_helped_half_the_time_never_forgets():
    # 50% compliance, the label tried across 20 states: each state's own estimate is off by
    # chance, and against a fixed 1/2 (session 7's alternative) every such error read as
    # evidence of a change, so the all-states cell forgot everything within a few hundred
    # tries. A fresh start that must learn the rate from the run pays for learning it.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    args = (config.kappa_state, config.state_level, config.rho, config.threshold)
    rng = np.random.default_rng(0)
    for _ in range(3000):
        evidence.update(cells, remap, succ, fail, cusum, score, int(rng.integers(20)), 4, bool(rng.random() < 0.5), True, *args)
    assert succ[cells[0, 0, 4]] + fail[cells[0, 0, 4]] == 3000


def test_failures_in_new_states_the_group_expected_are_not_a_change():
    # Label 4 failed 50 times in states 0-4; then it is tried once in each of states 5-24
    # and fails (a robot searching). Each state's own evidence is empty (1/2), but the
    # group's rate expected the failures: nothing is forgotten.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    args = (config.kappa_state, config.state_level, config.rho, config.threshold)
    for i in range(50):
        evidence.update(cells, remap, succ, fail, cusum, score, i % 5, 4, False, True, *args)
    for s in range(5, 25):
        evidence.update(cells, remap, succ, fail, cusum, score, s, 4, False, True, *args)
    assert fail[cells[0, 0, 4]] == 70


def test_a_usual_failure_rate_never_forgets():
    # 90% compliance: failures are part of the user; a long run keeps its evidence.
    config = PooledConfig()
    cells, remap, succ, fail, cusum, score = _tiny(config)
    rng = np.random.default_rng(0)
    for _ in range(300):
        evidence.update(cells, remap, succ, fail, cusum, score, 0, 4, bool(rng.random() < 0.95), True, config.kappa_state, config.state_level, config.rho, config.threshold)
    assert succ[cells[0, 0, 4]] + fail[cells[0, 0, 4]] > 100


def test_pooled_save_load_round_trips_through_bytes_and_load_agent(tea, tmp_path):
    agent = PooledLearner(_spec(tea, "oracle"), PooledConfig(z=0.7), seed=3)
    s = tea.encode(*tea.start)
    for _ in range(20):
        a = agent.act(s)
        agent.update(s, a, 0.0 if a % 2 else -0.4, s, terminated=False)
    buffer = io.BytesIO()
    agent.save(buffer)
    buffer.seek(0)
    back = load_agent(buffer)
    assert isinstance(back, PooledLearner) and back.config == agent.config
    for name in PooledLearner.LEARNED + PooledLearner._COMMON:
        assert np.array_equal(getattr(back, name), getattr(agent, name)), name
    assert np.array_equal(back.greedy_policy(), agent.greedy_policy())
    path = agent.save(tmp_path / "p.npz")
    assert isinstance(load_agent(path), PooledLearner)
    q = make_agent(_spec(tea, "oracle"), learner_config("paper"), 0).save(tmp_path / "q.npz")
    assert isinstance(load_agent(q), QLearningUCB)
    (tmp_path / "bad.npz").write_bytes(b"not a policy")
    with pytest.raises(ModelFileError, match="bad.npz"):
        load_agent(tmp_path / "bad.npz")


def test_a_policy_saved_before_the_change_test_kept_its_run_loads(tea, tmp_path):
    # Session 7's files hold the statistic alone, one number per cell: it is kept, its run starts empty.
    agent = PooledLearner(_spec(tea, "oracle"), seed=1)
    agent.cusum[:, 0] = np.arange(len(agent.cusum)) % 7
    agent.cusum[:, 1:] = 3.0
    path = agent.save(tmp_path / "p.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    np.savez(tmp_path / "old.npz", **{**arrays, "cusum": agent.cusum[:, 0].copy()})
    back = load_agent(tmp_path / "old.npz")
    assert np.array_equal(back.cusum[:, 0], agent.cusum[:, 0]) and not back.cusum[:, 1:].any()


def test_pooled_config_checks_its_values():
    for bad in ({"rho": 0.0}, {"z": float("nan")}, {"kappa_state": -1.0}, {"threshold": float("inf")}, {"levels": ("step",)}, {"levels": ("nosuch",)}):
        with pytest.raises(ValueError):
            PooledConfig(**bad)
    with pytest.raises(ValueError, match="unknown learner"):
        learner_config("nosuch")


def test_a_tampered_pooled_policy_is_a_clear_error(tea, tmp_path):
    agent = PooledLearner(_spec(tea, "oracle"), seed=1)
    path = agent.save(tmp_path / "p.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    assert "keys" not in arrays and "cells" not in arrays  # rebuilt from the seed and the config on load
    for name, bad in (("succ", np.zeros(3)), ("cells", -np.ones_like(agent.cells)), ("score", np.full(arrays["score"].shape, np.nan)),
                      ("cusum", np.zeros((len(agent.succ), 2))), ("fail", np.full(len(agent.succ), -1.0))):
        np.savez(tmp_path / "bad.npz", **{**arrays, name: bad})
        with pytest.raises(ModelFileError, match=name):
            load_agent(tmp_path / "bad.npz")


@pytest.mark.parametrize("name", ["paper", "pooled"])
def test_learn_returns_the_agent_and_predict_changes_nothing(tea, name):
    agent = make_agent(CandidateSpec.all_actions(tea), learner_config(name), seed=2)
    env = gym.make("assistlearn/TeaMaking-v0", user="user1")
    assert agent.learn(env, 2, env_seed=0) is agent and len(agent.history_) == 2
    before = {k: np.copy(getattr(agent, k)) for k in ("depth", "open_labels", "counts", "visits")}
    for s in range(tea.n_states):
        agent.predict(s, deterministic=False)
        agent.predict(s)
    assert all(np.array_equal(before[k], getattr(agent, k)) for k in before)


def test_a_policy_archive_that_unpacks_too_large_is_refused(tea, tmp_path, monkeypatch):
    agent = PooledLearner(_spec(tea, "oracle"), seed=1)
    path = agent.save(tmp_path / "p.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    np.savez_compressed(tmp_path / "bomb.npz", **arrays, padding=np.zeros(2**19))  # 4 MB of zeros, a few KB zipped
    monkeypatch.setenv("ASSISTLEARN_MAX_FILE_MB", "1")
    assert (tmp_path / "bomb.npz").stat().st_size < 2**20
    with pytest.raises(ModelFileError, match="too large unpacked"):
        load_agent(tmp_path / "bomb.npz")
    with pytest.raises(ModelFileError, match="too large unpacked"):
        load_agent(io.BytesIO((tmp_path / "bomb.npz").read_bytes()))


def test_the_upper_confidence_bound_stays_a_probability_and_tightens_with_tries():
    for p in (0.0, 0.3, 0.9, 1.0):
        assert evidence.upper_bound(p, 5.0, 0.0) == pytest.approx(p)
        bounds = [evidence.upper_bound(p, n, 2.0) for n in (1.0, 4.0, 16.0, 64.0)]
        assert all(p - 1e-12 <= b <= 1.0 + 1e-12 for b in bounds)
        assert bounds == sorted(bounds, reverse=True)
        assert evidence.upper_bound(p, 4.0, 1.0) <= evidence.upper_bound(p, 4.0, 3.0) + 1e-12
    # A behavior that always helped stays above a rival tried twice, whatever the optimism.
    assert evidence.upper_bound(20 / 21, 21.0, 3.0) > evidence.upper_bound(0.5, 3.0, 3.0)


def test_optimism_grows_with_the_log_of_a_states_visits():
    assert evidence.optimism(1.0, 0) == 0.0
    assert evidence.optimism(1.0, np.e - 1.0) == pytest.approx(np.sqrt(2.0))
    values = [evidence.optimism(1.0, v) for v in (1, 10, 100, 1000)]
    assert values == sorted(values) and values[-1] < 4.0
