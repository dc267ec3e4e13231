"""Tests of assistlearn.users.env: the Gymnasium environment of one user doing one activity."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import assistlearn  # noqa: F401  (registers the environments)
from assistlearn.activities import activity_path
from assistlearn.users import AssistanceEnv, load_profile
from assistlearn.users.env import cumulative
from assistlearn.users.step import sample
from assistlearn.users.profile import profile_path

USERS = ("user1", "user2", "user3", "user4", "user5", "user6")
UNDESIRABLE = {"repeating", "incorrect", "declining"}


def table5(step: str, functioning: str, activity: str, terminal: str = "stir") -> float:
    """Table 5 written out independently of the package."""
    if activity in UNDESIRABLE or (activity == "idle" and functioning != "focused"):
        return -0.4
    if step == terminal and functioning == "focused" and activity == "completed":
        return 1.0
    return 0.0


def ground_truth_action(env, obs: int) -> int:
    """The appropriate behavior with the user's preferred labels."""
    act, profile = env.unwrapped.activity, env.unwrapped.model.profile
    k, f, _ = act.decode(obs)
    speech, movement = profile.preferred_for(act.step_ids[k], f)
    return act.encode_action(int(act.appropriate[k, f.index]), speech, movement)


def rollout(env, seed: int, actions) -> list:
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(int(a))
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


# -- the real checkers ----------------------------------------------------------------


def _no_warnings(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fn(*args, **kwargs)


def test_tea_making_passes_gymnasiums_checker():
    env = gym.make("assistlearn/TeaMaking-v0", user="user1", compliance=1.0)
    _no_warnings(check_env, env.unwrapped)


def test_tea_making_passes_stable_baselines3s_checker():
    env = gym.make("assistlearn/TeaMaking-v0", user="user4", compliance=0.9)
    _no_warnings(sb3_check_env, env.unwrapped)


def test_assistance_env_from_files_passes_the_checkers():
    env = gym.make(
        "assistlearn/Assistance-v0",
        activity=str(activity_path("tea-making")),
        user=str(profile_path("user3")),
    )
    assert env.unwrapped.activity.name == "tea-making"
    assert env.unwrapped.model.profile.name == "user3"
    _no_warnings(check_env, env.unwrapped)
    _no_warnings(sb3_check_env, env.unwrapped)


def test_registration():
    env = gym.make("assistlearn/TeaMaking-v0")
    assert env.spec.max_episode_steps == 10_000
    assert env.observation_space == gym.spaces.Discrete(300)
    assert env.action_space == gym.spaces.Discrete(81)
    assert env.unwrapped.compliance == 1.0


# -- determinism ----------------------------------------------------------------------


@pytest.mark.parametrize("compliance", [1.0, 0.9])
def test_same_seed_same_trajectory(compliance):
    actions = np.random.default_rng(7).integers(0, 81, size=200)
    a = rollout(gym.make("assistlearn/TeaMaking-v0", user="user2", compliance=compliance), 11, actions)
    b = rollout(gym.make("assistlearn/TeaMaking-v0", user="user2", compliance=compliance), 11, actions)
    assert a == b
    c = rollout(gym.make("assistlearn/TeaMaking-v0", user="user2", compliance=compliance), 12, actions)
    assert [t[0] for t in a] != [t[0] for t in c]


def test_reset_with_a_seed_restarts_the_stream():
    env = gym.make("assistlearn/TeaMaking-v0", user="user5", compliance=0.9)
    actions = np.random.default_rng(0).integers(0, 81, size=100)
    first = rollout(env, 3, actions)
    rollout(env, None, actions)  # advance the stream
    assert rollout(env, 3, actions) == first


# -- the world's rules ----------------------------------------------------------------


def test_reset_starts_at_the_activity_start_and_info_has_names():
    env = gym.make("assistlearn/TeaMaking-v0", user="user1")
    obs, info = env.reset(seed=0)
    act = env.unwrapped.activity
    assert obs == act.encode("invite", "focused", "idle")
    assert info == {"step": "invite", "functioning": "focused", "activity": "idle"}


def test_every_reward_follows_table_5_and_info_decodes_the_state():
    env = gym.make("assistlearn/TeaMaking-v0", user="user6", compliance=0.9)
    act = env.unwrapped.activity
    rng = np.random.default_rng(1)
    obs, info = env.reset(seed=5)
    seen_not_focused_idle = 0
    for _ in range(3000):
        # Mostly helpful, sometimes not, so the episode both fails and advances.
        a = ground_truth_action(env, obs) if rng.random() < 0.7 else int(rng.integers(81))
        step_before = info["step"]
        obs, reward, terminated, truncated, info = env.step(a)
        assert {k: info[k] for k in ("step", "functioning", "activity")} == act.state_names(obs)
        # The reward is for the state entered at the step the robot acted in.
        want = table5(step_before, info["functioning"], info["activity"])
        assert reward == want, (step_before, info)
        assert info["undesirable"] == (want < 0)
        assert terminated == (want == 1.0)
        seen_not_focused_idle += info["activity"] == "idle" and info["functioning"] != "focused"
        if terminated:
            obs, info = env.reset()
    assert seen_not_focused_idle > 0


def test_entering_idle_while_not_focused_costs_and_focused_idle_is_free(tmp_path):
    # A user who sometimes idles even when focused, so that "focused and idle" is entered.
    path = tmp_path / "idler.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "idler",
                "preferred": {"speech": "assertive", "movement": "high"},
                "activity_response": {"focused": {"completed": 0.5, "idle": 0.5}},
            }
        )
    )
    env = gym.make("assistlearn/Assistance-v0", activity="tea-making", user=str(path), compliance=1.0)
    obs, info = env.reset(seed=0)
    rewards = {}
    for t in range(400):
        a = ground_truth_action(env, obs) if t % 2 else env.unwrapped.activity.encode_action("motivate", "other", "low")
        obs, reward, terminated, _, info = env.step(a)
        rewards.setdefault((info["functioning"] == "focused", info["activity"]), set()).add(reward)
        if terminated:
            obs, info = env.reset()
    assert rewards[(False, "idle")] == {-0.4}
    assert rewards[(True, "idle")] == {0.0}
    assert rewards[(True, "completed")] == {0.0, 1.0}


@pytest.mark.parametrize("user", USERS)
def test_the_ground_truth_finishes_in_12_steps_with_return_1(user):
    env = gym.make("assistlearn/TeaMaking-v0", user=user, compliance=1.0)
    obs, info = env.reset(seed=123)
    steps, total, visited = 0, 0.0, [info["step"]]
    while True:
        obs, reward, terminated, truncated, info = env.step(ground_truth_action(env, obs))
        steps += 1
        total += reward
        visited.append(info["step"])
        assert not truncated
        if terminated:
            break
        assert reward == 0.0 and info["functioning"] == "focused" and info["activity"] == "completed"
    assert (steps, total, reward) == (12, 1.0, 1.0)
    assert visited[:-1] == list(env.unwrapped.activity.step_ids)


def test_declined_optional_steps_are_skipped():
    profile = dataclasses.replace(load_profile("user1"), declines={"add_sugar": 1.0, "add_milk": 1.0})
    env = AssistanceEnv("tea-making", profile, compliance=1.0)
    obs, info = env.reset(seed=0)
    steps, visited = 0, {info["step"]}
    while True:
        obs, reward, terminated, _, info = env.step(ground_truth_action(env, obs))
        steps += 1
        visited.add(info["step"])
        if terminated:
            break
    assert steps == 10
    assert not visited & {"add_sugar", "add_milk"}


def test_a_wrong_behavior_never_advances_a_fully_compliant_user():
    env = gym.make("assistlearn/TeaMaking-v0", user="user1", compliance=1.0, max_episode_steps=50)
    act = env.unwrapped.activity
    obs, info = env.reset(seed=0)
    wrong = act.encode_action("invite", "suggestive", "low")  # right behavior at the start, wrong labels
    for t in range(50):
        obs, reward, terminated, truncated, info = env.step(wrong)
        assert info["step"] == "invite" and reward == -0.4 and not terminated
    assert truncated  # the registration's safety limit


@pytest.mark.parametrize("bad", [81, -1, 1.5, "3", None])
def test_invalid_action_raises_value_error(bad):
    env = gym.make("assistlearn/TeaMaking-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not in Discrete"):
        env.step(bad)


def test_numpy_integer_actions_are_accepted():
    env = gym.make("assistlearn/TeaMaking-v0").unwrapped
    env.reset(seed=0)
    obs, *_ = env.step(np.int64(0))
    assert env.observation_space.contains(obs)


def test_ansi_render_and_bad_render_mode():
    env = AssistanceEnv(render_mode="ansi")
    env.reset(seed=0)
    env.step(0)
    text = env.render()
    assert text.endswith("\n") and "invite" in text and "r=" in text
    assert AssistanceEnv().render() is None
    with pytest.raises(ValueError, match="render_mode"):
        AssistanceEnv(render_mode="human")


def sample_index(cdf, u):
    return np.array([sample(cdf, float(x)) for x in np.atleast_1d(u)])


def test_sample_is_inverse_cdf():
    p = np.array([0.2, 0.0, 0.5, 0.3, 0.0])
    cdf = cumulative(p)
    assert cdf[-1] == 1.0
    u = np.array([0.0, 0.1999, 0.2, 0.6999, 0.7, 0.9999999])
    assert sample_index(cdf, u).tolist() == [0, 0, 2, 2, 3, 3]
    # Zero-probability entries are never drawn.
    draws = sample_index(cdf, np.random.default_rng(0).random(10_000))
    assert set(np.unique(draws)) == {0, 2, 3}
    np.testing.assert_allclose(np.bincount(draws, minlength=5) / 10_000, p, atol=0.02)
