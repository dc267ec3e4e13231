"""Tests of assistlearn.agents.qlearning: the Q-learning agent, what it learns, and its saved files.

The UCB score and the candidate sets it draws on are in ``test_agents.py``.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistlearn.activities import load_activity
from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.qlearning import QLearningConfig, QLearningUCB
from assistlearn.errors import ModelFileError
from assistlearn.states import N_LABELS
from assistlearn.users import AssistanceEnv, UserModel, load_profile
from assistlearn.users.optimum import solve


def optimal_path(model, policy) -> list[int]:
    """The states a fully compliant user goes through under ``policy`` (deterministic)."""
    act = model.activity
    env = AssistanceEnv(act, model.profile)
    s, _ = env.reset(seed=0)
    path = [s]
    for _ in range(10 * act.n_steps):
        s, _, terminated, _, _ = env.step(int(policy[s]))
        if terminated:
            return path
        path.append(s)
    raise AssertionError("the policy does not finish")


class WrongFirst:
    """A proposer whose top behavior is wrong in every state (the right one comes second)."""

    name = "wrong-first"

    def rank_behaviors(self, activity):
        ranking = GroundTruthProposer().rank_behaviors(activity)
        ranking[:, [0, 1]] = ranking[:, [1, 0]]
        return ranking


# -- the Q-learning agent --------------------------------------------------------------


def test_config_validation_and_optimistic_start():
    for bad in ({"gamma": 1.0}, {"alpha": 0.0}, {"alpha": 1.5}, {"lam": -1.0}, {"fallback_after": 0}):
        with pytest.raises(ValueError):
            QLearningConfig(**bad)
    assert QLearningConfig().q_init == 0.0
    assert QLearningConfig(optimistic=True).q_init == pytest.approx(1.0 / 0.2)
    agent = QLearningUCB(CandidateSpec.all_actions(load_activity()), QLearningConfig(optimistic=True), seed=0)
    np.testing.assert_allclose(agent.q, 5.0)


def test_update_is_the_corrected_eq_6(tiny_activity):
    agent = QLearningUCB(CandidateSpec.all_actions(tiny_activity), seed=0)
    s, s2, a = 0, 30, 4
    agent.q[s2] = np.linspace(-1, 0.5, agent.q.shape[1])
    agent.update(s, a, 0.2, s2, terminated=False)
    assert agent.q[s, a] == pytest.approx(0.3 * (0.2 + 0.8 * 0.5))
    agent.update(s, a, 1.0, s2, terminated=True)  # terminal: no bootstrap
    q1 = 0.3 * (0.2 + 0.8 * 0.5)
    assert agent.q[s, a] == pytest.approx(q1 + 0.3 * (1.0 - q1))
    assert (agent.counts[s, a], agent.helped[s, a], agent.visits[s]) == (2, 2, 2)
    agent.update(s, a, -0.4, s2, terminated=False)
    assert (agent.counts[s, a], agent.helped[s, a]) == (3, 2)


def test_bootstrap_uses_only_the_next_states_candidates(tiny_activity):
    agent = QLearningUCB(CandidateSpec.from_proposer(tiny_activity, GroundTruthProposer()), seed=0)
    s2 = tiny_activity.encode("b", "focused", "completed")
    agent.q[s2] = 0.0
    agent.q[s2, tiny_activity.encode_action("fix", "other", "low")] = 9.0  # not a candidate there
    agent.q[s2, tiny_activity.encode_action("do_b", "other", "low")] = 0.5
    agent.update(0, 0, 0.0, s2, terminated=False)
    assert agent.q[0, 0] == pytest.approx(0.3 * 0.8 * 0.5)


def test_every_candidate_is_tried_once_first_in_key_order(tea):
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), seed=3)
    s = tea.encode("teabag", "focused", "completed")
    cand = np.flatnonzero(agent.candidate_mask(s))
    tried = []
    for _ in range(len(cand)):
        a = agent.act(s)
        tried.append(a)
        agent.update(s, a, 0.0, s, terminated=False)
    assert sorted(tried) == cand.tolist()
    assert tried == cand[np.argsort(-agent.keys[s, cand])].tolist()
    # The same seed, the same order.
    other = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), seed=3)
    assert other.act(s) == tried[0]


def test_a_never_helping_candidate_set_is_widened(tea):
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, WrongFirst()), seed=0)
    s = tea.encode("teabag", "focused", "completed")
    assert agent.candidate_mask(s).sum() == 9
    for _ in range(agent.config.fallback_after * 9):
        a = agent.act(s)
        agent.update(s, a, -0.4, s, terminated=False)
    assert agent.depth[s] == 1
    a = agent.act(s)  # all tried fallback_after times, none helped: the right behavior is admitted
    assert agent.depth[s] == 2
    assert a // N_LABELS == tea.behavior_index("instruct_next_step")


def test_known_answer_on_the_tiny_activity(tiny_activity, tiny_model):
    model = tiny_model(1.0)
    sol = solve(model)
    path = optimal_path(model, sol.policy)
    assert len(path) == 2
    agent = QLearningUCB(CandidateSpec.all_actions(tiny_activity), seed=1)
    history = agent.learn(AssistanceEnv(tiny_activity, model.profile), 150, env_seed=1).history_
    assert history[0].steps > 2 and history[-1].steps == 2 and history[-1].total_reward == 1.0
    greedy = agent.greedy_policy()
    assert [greedy[s] for s in path] == [sol.policy[s] for s in path]
    # Along the path Q has converged to the exact values: gamma * 1 and 1.
    assert agent.q[path[0], sol.policy[path[0]]] == pytest.approx(0.8, abs=1e-3)
    assert agent.q[path[1], sol.policy[path[1]]] == pytest.approx(1.0, abs=1e-3)
    assert agent.predict(path[0]) == (int(sol.policy[path[0]]), None)


@pytest.mark.parametrize("user, seed", [("user1", 0), ("user5", 1)])
def test_lfd_rl_learns_the_optimal_path_on_tea_making(tea, user, seed):
    model = UserModel.build(tea, load_profile(user), 1.0)
    sol = solve(model)
    path = optimal_path(model, sol.policy)
    assert len(path) == 12
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), seed=seed)
    history = agent.learn(AssistanceEnv(tea, model.profile), 200, env_seed=seed).history_
    greedy = agent.greedy_policy()
    assert [int(greedy[s]) for s in path] == [int(sol.policy[s]) for s in path]
    assert [h.steps for h in history[-5:]] == [12] * 5
    assert history[0].steps > 12 and agent.episodes == 200


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_proposer_mistake_does_not_keep_the_learner_from_the_optimum(tiny_activity, tiny_model, seed):
    model = tiny_model(1.0)
    sol = solve(model)
    agent = QLearningUCB(CandidateSpec.from_proposer(tiny_activity, WrongFirst()), seed=seed)
    history = agent.learn(AssistanceEnv(tiny_activity, model.profile), 300, env_seed=seed).history_
    path = optimal_path(model, sol.policy)
    assert [int(agent.greedy_policy()[s]) for s in path] == [int(sol.policy[s]) for s in path]
    assert history[-1].total_reward == pytest.approx(sol.expected_return)


def test_learn_calls_back_and_reports_episodes(tiny_activity, tiny_model):
    seen = []
    agent = QLearningUCB(CandidateSpec.from_proposer(tiny_activity, GroundTruthProposer()), seed=0)
    history = agent.learn(AssistanceEnv(tiny_activity, tiny_model(0.9).profile), 7, env_seed=0,
                          callback=lambda e, stats: seen.append((e, stats))).history_  # fmt: skip
    assert [e for e, _ in seen] == list(range(7)) and [s for _, s in seen] == history
    for h in history:
        assert h.terminated and h.steps >= 2
        assert h.total_reward == pytest.approx(1.0 - 0.4 * h.undesirable)


# -- persistence -----------------------------------------------------------------------

ARRAYS = ("q", "counts", "helped", "visits", "depth", "keys")


def _trained(activity, profile, seed: int, episodes: int, method: str) -> QLearningUCB:
    spec = CandidateSpec.all_actions(activity) if method == "rl_only" else CandidateSpec.from_proposer(activity, GroundTruthProposer())
    agent = QLearningUCB(spec, QLearningConfig(alpha_power=0.5 if seed % 2 else 0.0), seed=seed)
    agent.learn(AssistanceEnv(activity, profile), episodes, env_seed=seed)
    return agent


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31), episodes=st.integers(1, 6), method=st.sampled_from(["oracle", "rl_only"]))
def test_save_load_round_trips_exactly(tiny_activity, tiny_model, seed, episodes, method):
    profile = tiny_model(0.9).profile
    agent = _trained(tiny_activity, profile, seed, episodes, method)
    with tempfile.TemporaryDirectory() as folder:
        path = agent.save(Path(folder) / "sub" / "policy.npz")
        with np.load(path, allow_pickle=False) as data:  # no pickle anywhere in the file
            assert all(data[k].dtype != object for k in data.files)
        loaded = QLearningUCB.load(path)
    for name in ARRAYS:
        assert np.array_equal(getattr(loaded, name), getattr(agent, name)), name
        assert getattr(loaded, name).dtype == getattr(agent, name).dtype
    assert np.array_equal(loaded.spec.rank_position, agent.spec.rank_position)
    assert np.array_equal(loaded.spec.available, agent.spec.available)
    assert loaded.spec.initial_depth == agent.spec.initial_depth
    assert (loaded.config, loaded.seed, loaded.episodes) == (agent.config, agent.seed, agent.episodes)
    # The same subsequent actions and learning.
    more = [a.learn(AssistanceEnv(tiny_activity, profile), 3, env_seed=seed + 1).history_ for a in (agent, loaded)]
    assert more[0] == more[1]
    for name in ARRAYS:
        assert np.array_equal(getattr(loaded, name), getattr(agent, name)), name


@pytest.fixture()
def saved(tmp_path, tiny_activity, tiny_model) -> Path:
    return _trained(tiny_activity, tiny_model(1.0).profile, 0, 2, "oracle").save(tmp_path / "good.npz")


def _resave(saved: Path, target: Path, meta=None, **changes) -> Path:
    with np.load(saved, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    if meta is not None:
        arrays["meta"] = np.array(meta if isinstance(meta, str) else json.dumps(meta))
    arrays.update(changes)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    np.savez(target, **arrays)
    return target


def _meta(saved: Path) -> dict:
    with np.load(saved, allow_pickle=False) as data:
        return json.loads(str(data["meta"]))


def test_the_base_file_loads(saved):
    assert QLearningUCB.load(saved).episodes == 2


@pytest.mark.parametrize(
    "case",
    ["text", "empty", "random bytes", "truncated", "foreign npz", "pickled meta", "pickled q", "not json", "json list",
     "other format", "missing q", "q of the wrong shape", "bad config", "missing file", "a folder"],
)  # fmt: skip
def test_a_file_that_is_not_a_saved_agent_raises_model_file_error(saved, tmp_path, case):
    target = tmp_path / "bad.npz"
    meta = _meta(saved)
    if case == "text":
        target.write_text("Q-table: all zeros\n")
    elif case == "empty":
        target.write_bytes(b"")
    elif case == "random bytes":
        target.write_bytes(np.random.default_rng(0).bytes(600))
    elif case == "truncated":
        target.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    elif case == "foreign npz":
        np.savez(target, x=np.arange(3))
    elif case == "pickled meta":
        np.savez(target, meta=np.array([{"format": "assistlearn.q_policy/1"}], dtype=object))
    elif case == "pickled q":
        # Valid in every other way: only allow_pickle=False refuses it.
        with np.load(saved, allow_pickle=False) as data:
            _resave(saved, target, q=data["q"].astype(object))
    elif case == "not json":
        _resave(saved, target, meta="{format")
    elif case == "json list":
        _resave(saved, target, meta="[1, 2]")
    elif case == "other format":
        _resave(saved, target, meta={**meta, "format": "someone.else/1"})
    elif case == "missing q":
        _resave(saved, target, q=None)
    elif case == "q of the wrong shape":
        _resave(saved, target, q=np.zeros((3, 3)))
    elif case == "bad config":
        _resave(saved, target, meta={**meta, "config": {**meta["config"], "gamma": 2.0}})
    elif case == "missing file":
        target = tmp_path / "nothing-here.npz"
    elif case == "a folder":
        target.mkdir()
    with pytest.raises(ModelFileError) as info:
        QLearningUCB.load(target)
    assert str(target) in str(info.value)
