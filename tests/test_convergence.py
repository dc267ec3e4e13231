"""Tests of assistlearn.experiments.convergence: the one convergence criterion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from assistlearn.activities import load_activity
from assistlearn.experiments.convergence import ConvergenceCriterion
from assistlearn.users import AssistanceEnv, UserModel, load_profile
from assistlearn.users.optimum import solve

CRITERION = ConvergenceCriterion()


def test_defaults_and_tolerance():
    c = ConvergenceCriterion()
    assert (c.window, c.z, c.floor) == (20, 4.0, 0.05)
    assert c.tolerance(0.0, 5) == 0.05  # a fully compliant user: the floor
    assert c.tolerance(0.5, 5) == pytest.approx(4.0 * 0.5 / math.sqrt(100))
    assert c.tolerance(0.5, 1) == pytest.approx(4.0 * 0.5 / math.sqrt(20))
    assert c.tolerance(0.01, 5) == 0.05  # the floor wins over a small band
    assert ConvergenceCriterion(window=10, z=2.0, floor=0.0).tolerance(1.0, 10) == pytest.approx(0.2)


def test_at_the_optimum_from_the_start():
    assert CRITERION.episode(np.ones((5, 50)), 1.0, 0.0) == 0


@pytest.mark.parametrize("step", [0, 1, 7, 30, 80])
def test_a_step_function_converges_at_the_step(step):
    returns = np.full((5, 100), -1.0)
    returns[:, step:] = 1.0
    assert CRITERION.episode(returns, 1.0, 0.0) == step


def test_a_step_by_less_than_a_window_tolerance():
    # From 0 to 1: a window holding one of the 0s averages 0.95, exactly the floor.
    returns = np.zeros((3, 100))
    returns[:, 40:] = 1.0
    assert ConvergenceCriterion(floor=0.04).episode(returns, 1.0, 0.0) == 40
    assert ConvergenceCriterion(floor=0.06).episode(returns, 1.0, 0.0) == 39
    # The mean over runs is what counts: one run late by ten episodes.
    late = returns.copy()
    late[0, 40:50] = 0.0
    assert ConvergenceCriterion(floor=0.01).episode(late, 1.0, 0.0) == 50


@pytest.mark.parametrize(
    "series",
    [
        np.zeros(100),  # never near the optimum
        np.r_[np.ones(80), np.zeros(20)],  # near it, then not: the last window is off
        np.r_[np.ones(85), np.zeros(15)],  # the last full window still holds the lapse
        np.where(np.arange(100) % 2 == 0, 1.0, -1.0),  # oscillating around a wrong level
    ],
)
def test_never_converging_series(series):
    assert CRITERION.episode(np.tile(series, (5, 1)), 1.0, 0.0) is None


def test_the_band_widens_with_the_optimal_policys_noise_and_narrows_with_runs():
    # tolerance = max(0.05, 4 * 1.0 / sqrt(5 * 20)) = 0.4 for 5 runs.
    inside, outside = np.full((5, 60), 0.65), np.full((5, 60), 0.55)
    assert CRITERION.episode(inside, 1.0, 1.0) == 0
    assert CRITERION.episode(outside, 1.0, 1.0) is None
    # One run: 4 / sqrt(20) = 0.894.
    assert CRITERION.episode(outside[:1], 1.0, 1.0) == 0
    assert CRITERION.episode(np.full((1, 60), 0.1), 1.0, 1.0) is None
    # A 1-D series is one run; deviations on either side count alike.
    assert CRITERION.episode(np.full(60, 1.85), 1.0, 1.0) == 0
    assert CRITERION.episode(np.full(60, 1.9 + 0.01), 1.0, 1.0) is None


def test_too_few_episodes():
    with pytest.raises(ValueError, match="20"):
        CRITERION.episode(np.ones((5, 19)), 1.0, 0.0)
    assert CRITERION.episode(np.ones((5, 20)), 1.0, 0.0) == 0


def test_the_optimal_policy_itself_is_converged_at_episode_0():
    """The calibration claim of the module docstring, at 90% compliance.

    The optimal policy (from ``solve``) acts in the environment for 5 runs x 300
    episodes; the criterion must judge it converged from episode 0 for at least
    19 of 20 seeds.
    """
    tea = load_activity("tea-making")
    model = UserModel.build(tea, load_profile("user1"), 0.9)
    opt = solve(model)
    assert opt.return_std > 0.3  # the band is not the floor: this is the interesting case
    env = AssistanceEnv(tea, model.profile)
    policy = opt.policy.tolist()
    n_runs, n_episodes = 5, 300
    verdicts = []
    for seed in range(20):
        returns = np.empty((n_runs, n_episodes))
        for run, run_seed in enumerate(np.random.SeedSequence(seed).generate_state(n_runs)):
            obs, _ = env.reset(seed=int(run_seed))
            for e in range(n_episodes):
                total, terminated = 0.0, False
                while not terminated:
                    obs, reward, terminated, _, _ = env.step(policy[obs])
                    total += reward
                returns[run, e] = total
                obs, _ = env.reset()
        verdicts.append(CRITERION.episode(returns, opt.expected_return, opt.return_std))
    assert sum(v == 0 for v in verdicts) >= 19, verdicts


# -- recovery after a change (a drifting user) ---------------------------------------


def drifting(change: int, back: int, n_episodes: int = 200) -> np.ndarray:
    """Optimal (1.0) until ``change``, then -1.0 until ``back``, then the new optimum 0.5."""
    returns = np.full((5, n_episodes), 1.0)
    returns[:, change:back] = -1.0
    returns[:, back:] = 0.5
    return returns


@pytest.mark.parametrize("delay", [0, 1, 13, 40])
def test_a_step_function_recovers_at_the_step(delay):
    returns = drifting(100, 100 + delay)
    assert CRITERION.recovery(returns, 0, 100, 1.0, 0.0) == 0
    assert CRITERION.recovery(returns, 100, 200, 0.5, 0.0) == delay
    # The same as the criterion on the phase alone, wherever the phase ends.
    assert CRITERION.recovery(returns, 100, 180, 0.5, 0.0) == CRITERION.episode(returns[:, 100:180], 0.5, 0.0)


def test_never_recovering_gives_none():
    assert CRITERION.recovery(drifting(100, 200), 100, 200, 0.5, 0.0) is None
    # Near the new optimum, then not again before the phase ends.
    relapse = drifting(100, 110)
    relapse[:, 190:] = -1.0
    assert CRITERION.recovery(relapse, 100, 200, 0.5, 0.0) is None
    # Judged only up to the end of its phase: a later relapse does not count.
    assert CRITERION.recovery(relapse, 100, 190, 0.5, 0.0) == 10


def test_a_too_short_phase_gives_none():
    returns = drifting(100, 100)
    assert CRITERION.recovery(returns, 100, 119, 0.5, 0.0) is None
    assert CRITERION.recovery(returns, 100, 120, 0.5, 0.0) == 0
    assert CRITERION.recovery(returns, 200, 200, 0.5, 0.0) is None
    with pytest.raises(ValueError, match="start"):
        CRITERION.recovery(returns, 150, 140, 0.5, 0.0)
    with pytest.raises(ValueError, match="start"):
        CRITERION.recovery(returns, 100, 201, 0.5, 0.0)
