"""Tests of assistlearn.users.mdp.policy_return: the exact return of a learner's greedy policy."""

from __future__ import annotations

import numpy as np
import pytest

from assistlearn.states import FunctioningState
from assistlearn.users import UserModel, load_profile
from assistlearn.users.mdp import TabularMDP, policy_return
from assistlearn.users.optimum import solve

NEVER_HELPS = ("social_conversation", "other", "low")
"""A labeled behavior that is appropriate nowhere: the user is never helped by it."""


@pytest.fixture(scope="module", params=[1.0, 0.9], ids=["c1.0", "c0.9"])
def user1(request, tea):
    """(tables, optimum) of user1 at both compliances, the tables built once."""
    model = UserModel.build(tea, load_profile("user1"), request.param)
    mdp = TabularMDP.from_model(model)
    return mdp, solve(model, mdp=mdp)


def three_states(p_success: float = 0.5) -> TabularMDP:
    """A hand-made MDP: 0 (start) -> +1 and the end, or a lapse 1; 2 is unreachable.

    In 0 action 0 ends the episode (+1) with probability ``p_success``, else goes to
    the lapse 1 (-0.4); action 1 does the same as 0. In 1, action 0 helps (back to
    0, reward 0) and action 1 does not (stay in 1, -0.4). State 2 can never be left.
    """
    P = np.zeros((3, 2, 3))
    P[0, :, 1] = 1 - p_success
    P[1, 0, 0] = 1.0
    P[1, 1, 1] = 1.0
    P[2, :, 2] = 1.0
    R = np.zeros((3, 3))
    R[:, 1] = -0.4
    P_exit = np.zeros((3, 2))
    P_exit[0] = p_success
    return TabularMDP(P, R, P_exit, np.array([1.0, 1.0, 1.0]), start=0)


def test_known_answer_on_a_hand_made_mdp():
    mdp = three_states(0.5)
    # V0 = 0.5 * 1 + 0.5 * (-0.4 + V1), V1 = V0: V0 = 0.6.
    assert policy_return(mdp, np.array([0, 0, 0])) == pytest.approx(0.6, abs=1e-12)
    assert policy_return(mdp, np.array([1, 0, 1])) == pytest.approx(0.6, abs=1e-12)
    # Unreachable state 2 never terminates; evaluate() over every state refuses it.
    with pytest.raises(ValueError, match="does not terminate"):
        mdp.evaluate(np.array([0, 0, 0]))
    # Never helped in the lapse: h turns are worth 0.5 * 1 + 0.5 * (-0.4) * h.
    for h in (1, 2, 10, 10_000):
        assert policy_return(mdp, np.array([0, 1, 0]), horizon=h) == pytest.approx(0.5 - 0.2 * h, abs=1e-9)
    assert policy_return(mdp, np.array([0, 1, 0]), horizon=0) == 0.0
    assert policy_return(mdp, np.array([0, 1, 0])) == pytest.approx(0.5 - 0.2 * 10_000, rel=1e-12)


def test_known_answer_on_the_tiny_activity(tiny_model):
    for c in (1.0, 0.9, 0.6):
        model = tiny_model(c)
        mdp = TabularMDP.from_model(model)
        # Two geometric numbers of failures, each with mean (1 - c) / c and reward -0.4.
        assert policy_return(mdp, solve(model, mdp=mdp).policy) == pytest.approx(1 - 0.8 * (1 - c) / c, abs=1e-9)


def test_the_optimal_policy_earns_evaluates_return(user1):
    mdp, sol = user1
    want = mdp.evaluate(sol.policy, 1.0)[0][mdp.start]
    assert policy_return(mdp, sol.policy) == pytest.approx(want, abs=1e-9)
    assert mdp.policy_return(sol.policy) == policy_return(mdp, sol.policy)
    assert sol.expected_return == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("compliance", [1e-9, 1e-10])
def test_a_user_who_almost_never_complies_is_measured_untruncated(tea, compliance):
    # Returns near -5e9 solve exactly to a residual above any absolute tolerance: a check that ignored
    # their scale refused the optimum (evaluate) or fell back to 10,000 turns (-4000, above the optimum).
    model = UserModel.build(tea, load_profile("user1"), compliance)
    mdp = TabularMDP.from_model(model)
    sol = solve(model, mdp=mdp)
    assert sol.expected_return == pytest.approx(-4.8 / compliance, rel=1e-3)  # 12 steps, each failed ~1/c times at -0.4
    assert policy_return(mdp, sol.policy) == pytest.approx(sol.expected_return, rel=1e-5)  # rounding of cond ~1/c


def test_what_unreachable_states_do_does_not_matter(tea, user1):
    mdp, sol = user1
    rng = np.random.default_rng(1)
    for _ in range(3):
        policy = sol.policy.copy()
        policy[~sol.reach] = rng.integers(0, mdp.n_actions, (~sol.reach).sum())
        assert policy_return(mdp, policy) == pytest.approx(sol.expected_return, abs=1e-9)


def test_a_loop_in_an_unreachable_state_does_not_matter(tea):
    # A fully compliant user never lapses under the optimal policy: every lapse state
    # is unreachable, and never helping there loops for ever.
    model = UserModel.build(tea, load_profile("user1"), 1.0)
    mdp = TabularMDP.from_model(model)
    sol = solve(model, mdp=mdp)
    policy = sol.policy.copy()
    policy[~sol.reach] = tea.encode_action(*NEVER_HELPS)
    with pytest.raises(ValueError, match="does not terminate"):
        mdp.evaluate(policy)
    assert policy_return(mdp, policy) == pytest.approx(1.0, abs=1e-12)


def stuck_at(tea, step: str) -> np.ndarray:
    """``(S,)`` bool: the states of ``step`` whose user is not focused."""
    k = tea.step_index(step)
    return np.array([tea.decode(s)[0] == k and tea.decode(s)[1] != FunctioningState.FOCUSED for s in range(tea.n_states)])


def value_recursion(mdp: TabularMDP, policy: np.ndarray, horizon: int) -> float:
    """``V_h = r + P V_(h-1)`` over every state, turn by turn: an independent check."""
    s = np.arange(mdp.n_states)
    Pp, r = mdp.P[s, policy], mdp.expected_reward()[s, policy]
    V = np.zeros(mdp.n_states)
    for _ in range(horizon):
        V = r + Pp @ V
    return float(V[mdp.start])


def test_never_helping_in_a_reachable_lapse_gives_the_horizons_value(tea, user1):
    mdp, sol = user1
    policy = sol.policy.copy()
    # At "kettle_on" a user who is not focused is never helped again.
    policy[stuck_at(tea, "kettle_on")] = tea.encode_action(*NEVER_HELPS)
    values = {h: policy_return(mdp, policy, horizon=h) for h in (1000, 2000, 3000, 10_000)}
    for h in (1000, 10_000):
        assert values[h] == pytest.approx(value_recursion(mdp, policy, h), rel=1e-9, abs=1e-9)
    if mdp.P_exit.max() == 1.0:
        # A fully compliant user never lapses under the optimal policy: it still terminates.
        assert values[10_000] == pytest.approx(sol.expected_return, abs=1e-9)
        return
    # Once stuck, -0.4 per turn: the return falls linearly with the horizon, at -0.4
    # times the probability of ever being stuck.
    slope = (values[3000] - values[2000]) / 1000
    assert slope == pytest.approx((values[2000] - values[1000]) / 1000, rel=1e-9)
    assert -0.4 < slope < 0
    assert values[10_000] == pytest.approx(slope * 10_000, rel=0.01)


def test_perturbed_policies_agree_with_the_turn_by_turn_recursion(tea, user1):
    """Terminating or not, on one set of tables built once (as experiments call it)."""
    mdp, sol = user1
    rng = np.random.default_rng(0)
    kinds = set()
    for i in range(8):
        policy = np.where(rng.random(mdp.n_states) < 0.1, rng.integers(0, mdp.n_actions, mdp.n_states), sol.policy)
        if i % 2:  # nobody is helped at one step (not an optional one: it is always reached)
            k = rng.choice([k for k, step in enumerate(tea.steps) if not step.optional])
            policy[np.arange(tea.n_states) // (tea.n_states // tea.n_steps) == k] = tea.encode_action(*NEVER_HELPS)
        got = policy_return(mdp, policy, horizon=3000)
        # A terminating policy's tail after 3000 turns is negligible here.
        assert got == pytest.approx(value_recursion(mdp, policy, 3000), rel=1e-7, abs=1e-7)
        kinds.add(got < -100)
    assert kinds == {True, False}


def test_bad_arguments():
    mdp = three_states()
    with pytest.raises(ValueError, match="shape"):
        policy_return(mdp, np.array([0, 0]))
    with pytest.raises(ValueError, match="integer"):
        policy_return(mdp, np.array([0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="0..1"):
        policy_return(mdp, np.array([0, 2, 0]))
    with pytest.raises(ValueError, match="horizon"):
        policy_return(mdp, np.array([0, 0, 0]), horizon=-1)


@pytest.mark.parametrize("c", [1.0, 0.9, 0.3])
def test_the_optimum_knows_how_many_turns_its_episodes_take(tiny_model, c):
    # Two steps, each a geometric number of tries with success c: mean 2 / c, variance 2 (1 - c) / c^2.
    sol = solve(tiny_model(c))
    assert sol.turns == pytest.approx((2 / c, (2 * (1 - c)) ** 0.5 / c), abs=1e-9)
