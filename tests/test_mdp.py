"""Tests of assistlearn.users.mdp: the exact MDP, value iteration and policy evaluation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from assistlearn.users import AssistanceEnv, UserModel, bundled_population, load_profile
from assistlearn.users.mdp import TabularMDP
from assistlearn.users.optimum import optimal_support, solve

GAMMA = 0.8


@pytest.fixture(scope="module")
def user1_09(tea):
    return UserModel.build(tea, load_profile("user1"), 0.9)


@pytest.fixture(scope="module")
def user1_09_solution(user1_09):
    return solve(user1_09)


def test_rows_of_p_plus_exit_sum_to_one(tea, user1_09):
    declining = dataclasses.replace(load_profile("user4"), declines={"add_sugar": 0.4, "add_milk": 0.7})
    for model in (user1_09, UserModel.build(tea, load_profile("user2"), 1.0), UserModel.build(tea, declining, 0.9)):
        mdp = TabularMDP.from_model(model)
        assert mdp.P.shape == (300, 81, 300) and mdp.P_exit.shape == (300, 81)
        assert (mdp.P >= 0).all() and (mdp.P_exit >= 0).all()
        np.testing.assert_allclose(mdp.P.sum(axis=2) + mdp.P_exit, 1.0, rtol=0, atol=1e-12)
        # Only the terminal step can exit, and only by the focused user completing it.
        steps = np.arange(300) // 25
        assert (mdp.P_exit[steps != 11] == 0).all()
        assert mdp.P_exit[steps == 11].max() == pytest.approx(model.profile.compliance)
        assert mdp.start == tea.encode("invite", "focused", "idle")


def test_p_agrees_with_the_user_model_tables(tea, user1_09):
    mdp = TabularMDP.from_model(user1_09)
    m = user1_09
    s = tea.encode("kettle_on", "distracted", "idle")
    a = tea.encode_action("reengage", "assertive", "high")
    k = tea.step_index("kettle_on")
    # Leaving the step: focused and completed, onto the next step.
    nxt = tea.encode("converse", "focused", "completed")
    assert mdp.P[s, a, nxt] == pytest.approx(m.T_fnc[1, k, a, 0] * m.T_ac[0, 4, k, 0] * 1.0)
    # Staying: distracted and idle at the same step.
    stay = tea.encode("kettle_on", "distracted", "idle")
    assert mdp.P[s, a, stay] == pytest.approx(m.T_fnc[1, k, a, 1] * m.T_ac[1, 1, k, 1])
    # A focused and completed user never stays at a non-terminal step.
    assert mdp.P[:, :, tea.encode("kettle_on", "focused", "completed")][np.arange(300) // 25 == k].sum() == 0


@pytest.mark.parametrize("user", ["user1", "user6"])
def test_solve_at_full_compliance(tea, user):
    sol = solve(UserModel.build(tea, load_profile(user), 1.0))
    assert sol.expected_return == pytest.approx(1.0, abs=1e-9)
    assert sol.return_std == pytest.approx(0.0, abs=1e-6)
    # Eleven steps of reward 0, then +1 on the twelfth.
    assert sol.discounted_value == pytest.approx(GAMMA**11, rel=1e-9)


def tiny_optimum(c: float, gamma: float = GAMMA) -> dict:
    """The tiny activity's optimum by hand (see ``conftest.tiny_model``).

    In every state of step k the best the robot can do is the appropriate behavior
    with the preferred labels: success with probability c (step a: on to b, reward 0;
    step b: +1 and the end), else the user is distracted and idle (-0.4) at the
    same step, which is worth the same again:
    ``V_b = c + (1-c)(-0.4 + g V_b)``, ``V_a = c g V_b + (1-c)(-0.4 + g V_a)``.
    Undiscounted, the number of failures is the sum of two geometric variables
    with mean ``(1-c)/c`` and variance ``(1-c)/c^2`` each.
    """
    v_b = (c - 0.4 * (1 - c)) / (1 - gamma * (1 - c))
    v_a = (c * gamma * v_b - 0.4 * (1 - c)) / (1 - gamma * (1 - c))
    return {
        "v_a": v_a,
        "v_b": v_b,
        "return": 1 - 0.4 * 2 * (1 - c) / c,
        "std": 0.4 * math.sqrt(2 * (1 - c)) / c,
    }


@pytest.mark.parametrize("c", [1.0, 0.9, 0.6])
def test_known_answer_on_the_tiny_activity(tiny_activity, tiny_model, c):
    act = tiny_activity
    sol = solve(tiny_model(c))
    want = tiny_optimum(c)
    assert sol.discounted_value == pytest.approx(want["v_a"], abs=1e-9)
    assert sol.expected_return == pytest.approx(want["return"], abs=1e-9)
    assert sol.return_std == pytest.approx(want["std"], abs=1e-7)
    mdp = TabularMDP.from_model(tiny_model(c))
    V, Q = mdp.value_iteration(GAMMA)
    np.testing.assert_allclose(V, np.repeat([want["v_a"], want["v_b"]], 25), atol=1e-9)
    for s in range(act.n_states):
        k, f, _ = act.decode(s)
        best = act.encode_action(int(act.appropriate[k, f.index]), "assertive", "high")
        assert sol.policy[s] == best
        # Any other labeled behavior: distracted and idle for sure.
        others = np.delete(Q[s], best)
        np.testing.assert_allclose(others, -0.4 + GAMMA * V[s], atol=1e-9)
    if c == 1.0:
        assert (sol.discounted_value, sol.return_std) == (pytest.approx(GAMMA), pytest.approx(0.0, abs=1e-7))


def test_policy_evaluation_agrees_with_value_iteration(user1_09, user1_09_solution):
    mdp = TabularMDP.from_model(user1_09)
    V = user1_09_solution.Q.max(axis=1)  # solve's value iteration
    assert V[mdp.start] == pytest.approx(user1_09_solution.discounted_value, abs=1e-10)
    mean, _ = mdp.evaluate(user1_09_solution.policy, gamma=GAMMA)
    np.testing.assert_allclose(mean, V, atol=1e-9)


def test_evaluate_matches_monte_carlo_at_compliance_09(user1_09, user1_09_solution):
    sol = user1_09_solution
    assert 0 < sol.expected_return < 1 and sol.return_std > 0
    env = AssistanceEnv("tea-making", user1_09.profile)
    n = 3000
    returns = np.empty(n)
    obs, _ = env.reset(seed=2024)
    for e in range(n):
        total, terminated = 0.0, False
        while not terminated:
            obs, reward, terminated, _, _ = env.step(int(sol.policy[obs]))
            total += reward
        returns[e] = total
        obs, _ = env.reset()
    se = returns.std(ddof=1) / math.sqrt(n)
    assert abs(returns.mean() - sol.expected_return) < 4 * se
    # The standard error of a standard deviation, from the sample's fourth moment.
    m4 = np.mean((returns - returns.mean()) ** 4)
    se_std = math.sqrt(max(m4 - returns.var() ** 2, 0) / n) / (2 * returns.std())
    assert abs(returns.std(ddof=1) - sol.return_std) < 4 * se_std
    assert returns.std(ddof=1) == pytest.approx(sol.return_std, rel=0.1)


def test_a_policy_that_never_finishes_has_no_undiscounted_return(tea):
    model = UserModel.build(tea, load_profile("user1"), 1.0)
    mdp = TabularMDP.from_model(model)
    never = np.full(300, tea.encode_action("social_conversation", "other", "low"))
    with pytest.raises(ValueError, match="does not terminate"):
        mdp.evaluate(never)
    # Discounted, it is well defined: -0.4 forever after the first turn.
    mean, std = mdp.evaluate(never, gamma=GAMMA)
    assert mean[mdp.start] == pytest.approx(-0.4 / (1 - GAMMA))
    assert std[mdp.start] == pytest.approx(0.0, abs=1e-6)


def test_value_iteration_rejects_bad_arguments(tiny_model):
    mdp = TabularMDP.from_model(tiny_model(1.0))
    with pytest.raises(ValueError, match="gamma"):
        mdp.value_iteration(1.0)
    mask = np.ones((mdp.n_states, mdp.n_actions), bool)
    mask[3] = False
    with pytest.raises(ValueError, match="allowed action"):
        mdp.value_iteration(GAMMA, mask)


def test_a_mask_restricts_the_optimum(tiny_activity, tiny_model):
    act = tiny_activity
    # Without the preferred labels a fully compliant user is never helped.
    mask = np.ones((act.n_states, act.n_actions), bool)
    for b in range(act.n_behaviors):
        mask[:, act.encode_action(b, "assertive", "high")] = False
    mdp = TabularMDP.from_model(tiny_model(1.0))
    V, Q = mdp.value_iteration(GAMMA, mask)
    np.testing.assert_allclose(V, -0.4 / (1 - GAMMA), atol=1e-9)
    assert np.isneginf(Q[~mask]).all()
    # Its best policy never finishes, so it has no expected cumulative reward: a named error.
    from assistlearn.errors import UnfinishableError

    with pytest.raises(UnfinishableError, match="can never get past step"):
        solve(tiny_model(1.0), mask=mask)


@pytest.mark.parametrize(
    "user, compliance, masked",
    [("user1", 1.0, False), ("user4", 0.9, False), ("user6", 0.6, True), ("by-step-03", 0.9, False),
     ("mixed-05", 0.9, True), ("graded-03", 1.0, False), ("drifting-02", 0.9, False)],
)
def test_policy_iteration_agrees_with_value_iteration(tea, user, compliance, masked):
    """solve's policy iteration gives value iteration's values, optimal actions (ties within 1e-9) and reach."""
    profile = load_profile(user if user.startswith("user") else bundled_population() / f"{user}.yaml")
    model = UserModel.build(tea, profile, compliance)
    mdp = TabularMDP.from_model(model)
    mask = None
    if masked:  # a repository that lacks a third of the labeled behaviors (the same ones in every state)
        keep = np.random.default_rng(3).random(mdp.n_actions) > 1 / 3
        mask = np.broadcast_to(keep, (mdp.n_states, mdp.n_actions))
    V_vi, Q_vi = mdp.value_iteration(GAMMA, mask)
    V_pi, Q_pi = mdp.policy_iteration(GAMMA, mask)
    np.testing.assert_allclose(V_pi, V_vi, rtol=0, atol=1e-10)
    assert (np.isneginf(Q_pi) == np.isneginf(Q_vi)).all()
    finite = np.isfinite(Q_vi)
    np.testing.assert_allclose(Q_pi[finite], Q_vi[finite], rtol=0, atol=1e-10)
    want_optimal, want_reach = optimal_support(mdp, Q_vi)
    sol = solve(model, GAMMA, mask, mdp=mdp)
    assert sol.discounted_value == pytest.approx(V_vi[mdp.start], abs=1e-10)
    assert sol.optimal_actions[np.arange(mdp.n_states), sol.policy].all()
    unique = want_optimal.sum(axis=1) == 1
    np.testing.assert_array_equal(sol.policy[unique], Q_vi.argmax(axis=1)[unique])
    np.testing.assert_array_equal(sol.optimal_actions, want_optimal)
    np.testing.assert_array_equal(sol.reach, want_reach)


def test_behaviors_that_cannot_get_a_user_through_a_step_are_a_named_error(tea):
    from assistlearn.errors import UnfinishableError
    from assistlearn.users import load_profile
    from assistlearn.users.model import UserModel

    model = UserModel.build(tea, load_profile("user1"), 1.0)
    mask = np.ones((tea.n_states, tea.n_actions), bool)
    mask[:, :] = False
    for k in range(tea.n_steps):  # everything a user could be helped by, except at one step
        for b in range(tea.n_behaviors):
            if tea.behavior_ids[b] != "ask_sugar":
                mask[:, b * 9:(b + 1) * 9] = True
    mask[:, tea.behavior_ids.index("reengage") * 9:(tea.behavior_ids.index("reengage") + 1) * 9] = False
    mask[:, tea.behavior_ids.index("remind") * 9:(tea.behavior_ids.index("remind") + 1) * 9] = False
    mask[:, tea.behavior_ids.index("correct") * 9:(tea.behavior_ids.index("correct") + 1) * 9] = False
    mask[:, tea.behavior_ids.index("motivate") * 9:(tea.behavior_ids.index("motivate") + 1) * 9] = False
    with pytest.raises(UnfinishableError, match="past step 'ask_sugar'.*'ask_sugar'"):
        solve(model, mask=mask)
    assert solve(model).expected_return == pytest.approx(1.0)  # everything allowed: finishable


def test_tables_that_cannot_fit_in_memory_are_refused_before_they_are_built():
    # 2000 steps x 9 behaviors: 1.6 TB of P. Refused in one line (optimum, experiments), not a MemoryError.
    from assistlearn.activities.model import Activity, Behavior, Rule, Step
    from assistlearn.errors import TooLargeError
    from assistlearn.states import ActivityState, FunctioningState

    behaviors = tuple(Behavior(f"b{i}", f"B{i}") for i in range(9))
    steps = tuple(Step(f"s{k}", f"b{k % 9}", f"do {k}") for k in range(2000))
    huge = Activity("huge", "", behaviors, steps, (Rule((), (), "step"),), (0, FunctioningState.FOCUSED, ActivityState.IDLE))
    empty = np.empty(0)  # never read: the refusal comes first
    with pytest.raises(TooLargeError, match=r"'huge' \(2000 steps, 9 behaviors\).*fewer steps or behaviors"):
        TabularMDP.from_model(UserModel(huge, load_profile("user1"), empty, empty, empty))
