"""The batched trainer against the plain agent: the same algorithm, turn for turn."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import assistlearn  # noqa: F401  (registers the environments)
from assistlearn.agents.batched import UNIFORM_BLOCK, RunSpec, train_batch
from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.qlearning import QLearningConfig, QLearningUCB
from assistlearn.users import UserModel, load_profile

# (user, compliance, method, env seed, agent seed, episodes, max episode steps, config)
COMBOS = [
    ("user1", 1.0, "oracle", 0, 10, 40, 10_000, QLearningConfig()),
    ("user4", 0.9, "oracle", 1, 11, 40, 10_000, QLearningConfig()),
    ("user2", 1.0, "rl_only", 2, 12, 12, 10_000, QLearningConfig()),
    ("user6", 0.9, "rl_only", 3, 13, 12, 10_000, QLearningConfig()),
    # Truncated episodes: the safety limit cuts most RL-only episodes short.
    ("user3", 0.9, "rl_only", 4, 14, 25, 60, QLearningConfig()),
    # The other options of the learner.
    ("user5", 0.9, "oracle", 5, 15, 30, 10_000, QLearningConfig(alpha_power=0.6, optimistic=True, lam=0.3)),
    # Labels shared across states (narrowed candidates, states that open all labels).
    ("user2", 0.9, "oracle", 6, 16, 40, 10_000, QLearningConfig(share_labels=True)),
    ("user5", 0.9, "rl_only", 7, 17, 15, 10_000, QLearningConfig(share_labels=True)),
]


def _spec(activity, method: str) -> CandidateSpec:
    return CandidateSpec.all_actions(activity) if method == "rl_only" else CandidateSpec.from_proposer(activity, GroundTruthProposer())


def _plain(user, compliance, method, env_seed, agent_seed, n_episodes, max_steps, config):
    env = gym.make("assistlearn/TeaMaking-v0", user=user, compliance=compliance, max_episode_steps=max_steps)
    agent = QLearningUCB(_spec(env.unwrapped.activity, method), config, seed=agent_seed)
    return agent, agent.learn(env, n_episodes, env_seed=env_seed).history_


def _assert_same(result, runs, row, agent, history):
    n = len(history)
    assert result.steps[row, :n].tolist() == [h.steps for h in history]
    assert result.returns[row, :n].tolist() == [h.total_reward for h in history]
    assert result.undesirable[row, :n].tolist() == [h.undesirable for h in history]
    assert result.terminated[row, :n].tolist() == [h.terminated for h in history]
    np.testing.assert_allclose(result.q[row], agent.q, rtol=0, atol=1e-12)
    assert np.array_equal(result.counts[row], agent.counts)
    assert np.array_equal(result.depth[row], agent.depth)
    assert np.array_equal(result.keys[row], agent.keys)
    assert np.array_equal(result.label_helped[row], agent.label_helped)
    assert np.array_equal(result.open_labels[row], agent.open_labels)
    assert np.array_equal(result.greedy_policy(runs)[row], agent.greedy_policy())


@pytest.mark.parametrize("combo", COMBOS, ids=[f"{c[0]}-{c[1]}-{c[2]}-{c[6]}" for c in COMBOS])
def test_batched_equals_the_plain_agent(tea, combo):
    user, compliance, method, env_seed, agent_seed, n_episodes, max_steps, config = combo
    agent, history = _plain(*combo)
    spec = _spec(tea, method)
    model = UserModel.build(tea, load_profile(user), compliance)
    run = RunSpec(model, spec, env_seed, agent_seed)
    result = train_batch([run], n_episodes, config, max_steps)
    assert result.steps.shape == (1, n_episodes)
    _assert_same(result, [run], 0, agent, history)
    if max_steps == 60:
        assert not result.terminated.all() and (result.steps <= 60).all()


def test_many_runs_in_one_batch_equal_their_plain_agents(tea):
    """Runs sharing a model and a candidate set, or not, mixed in one call."""
    combos = [c for c in COMBOS if c[6] == 10_000 and c[7] == QLearningConfig()]
    n_episodes = 12
    models = {(u, c): UserModel.build(tea, load_profile(u), c) for u, c, *_ in combos}
    specs = {m: _spec(tea, m) for m in ("oracle", "rl_only")}
    runs, plain = [], []
    for user, compliance, method, env_seed, agent_seed, *_ in combos:
        for extra in (0, 100):  # two runs per model and spec, other seeds
            runs.append(RunSpec(models[user, compliance], specs[method], env_seed + extra, agent_seed + extra))
            plain.append(_plain(user, compliance, method, env_seed + extra, agent_seed + extra, n_episodes, 10_000, QLearningConfig()))
    reported = []
    result = train_batch(runs, n_episodes, progress=reported.append)
    assert sum(reported) == len(runs) * n_episodes
    assert result.q.shape == (len(runs), 300, 81)
    for row, (agent, history) in enumerate(plain):
        _assert_same(result, runs, row, agent, history)
    # The uniform blocks were refilled at least once (RL-only runs are long).
    assert result.steps[[i for i, r in enumerate(runs) if r.candidates is specs["rl_only"]]].sum() * 3 > UNIFORM_BLOCK


def test_same_seeds_same_result(tea):
    model = UserModel.build(tea, load_profile("user2"), 0.9)
    spec = _spec(tea, "oracle")
    a = train_batch([RunSpec(model, spec, 7, 8), RunSpec(model, spec, 7, 8)], 10)
    assert np.array_equal(a.steps[0], a.steps[1]) and np.array_equal(a.q[0], a.q[1])
    b = train_batch([RunSpec(model, spec, 7, 9)], 10)
    assert not np.array_equal(a.q[0], b.q[0])


def test_train_batch_rejects_bad_arguments(tea, tiny_activity, tiny_model):
    model = UserModel.build(tea, load_profile("user1"), 1.0)
    run = RunSpec(model, _spec(tea, "oracle"), 0, 0)
    with pytest.raises(ValueError, match="no runs"):
        train_batch([], 5)
    with pytest.raises(ValueError, match="n_episodes"):
        train_batch([run], 0)
    other = RunSpec(tiny_model(1.0), _spec(tiny_activity, "oracle"), 0, 0)
    with pytest.raises(ValueError, match="one activity"):
        train_batch([run, other], 5)


@pytest.mark.parametrize("method", ["oracle", "rl_only"])
def test_batched_equals_the_plain_agent_with_shared_labels_and_gaps_in_the_repository(tea, method):
    """Labeled behaviors missing, the user's preferred ones among them: narrowed sets fall back to every label."""
    model = UserModel.build(tea, load_profile("user1"), 0.9)
    available = np.random.default_rng(4).random(tea.n_actions) < 0.7
    preferred = tea.encode_action("social_conversation", model.profile.preferred_speech, model.profile.preferred_movement)
    available[preferred] = False
    if method == "rl_only":
        spec = CandidateSpec.all_actions(tea, available)
    else:
        spec = CandidateSpec.from_proposer(tea, GroundTruthProposer(), available)
    config = QLearningConfig(share_labels=True)
    env = gym.make("assistlearn/TeaMaking-v0", user="user1", compliance=0.9, max_episode_steps=10_000)
    agent = QLearningUCB(spec, config, seed=21)
    history = agent.learn(env, 25, env_seed=20).history_
    run = RunSpec(model, spec, 20, 21)
    result = train_batch([run], 25, config)
    _assert_same(result, [run], 0, agent, history)
    assert np.isfinite(agent.q).all()
