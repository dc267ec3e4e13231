"""The exact MDP of a user model: value iteration and policy evaluation.

The learner never sees this; it is the yardstick. Convergence is measured against
the optimal policy's expected return computed here from the tables, not eyeballed
from a curve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..states import N_ACTIVITY, N_FUNCTIONING
from .model import COMPLETED, FOCUSED, UserModel


@dataclass(frozen=True, eq=False)
class TabularMDP:
    """Dense tables of an episodic MDP whose terminal transitions leave the state space.

    Attributes
    ----------
    P
        ``P[s, a, s']``; rows sum to one minus the probability of terminating.
    R
        ``R[s, s']``: reward of the transition (terminating transitions: ``R_exit``).
    P_exit, R_exit
        ``P_exit[s, a]``: probability of terminating; ``R_exit[s]`` its reward.
    start
        The start state.
    """

    P: np.ndarray
    R: np.ndarray
    P_exit: np.ndarray
    R_exit: np.ndarray
    start: int

    @classmethod
    def from_model(cls, model: UserModel) -> TabularMDP:
        act = model.activity
        M, A = act.n_steps, act.n_actions
        F, C = N_FUNCTIONING, N_ACTIVITY
        # J[k, f, ac, a, f2, ac2] = T_fnc[f, k, a, f2] * T_ac[f2, ac, k, ac2]
        J = np.einsum("fkaF,FckC->kfcaFC", model.T_fnc, model.T_ac)
        P = np.zeros((M, F, C, A, M, F, C))
        ks = np.arange(M)
        P[ks, :, :, :, ks] = J.transpose(0, 4, 5, 1, 2, 3).reshape(M, F, C, F, C, A).transpose(0, 3, 4, 5, 1, 2)
        # Success (focused, completed): move to the next step instead of staying.
        success = J[..., FOCUSED, COMPLETED]  # (k, f, ac, a)
        P[ks, :, :, :, ks, FOCUSED, COMPLETED] = 0.0
        P[..., FOCUSED, COMPLETED] += np.einsum("kfca,kj->kfcaj", success, model.step_next)
        S = M * F * C
        P = P.reshape(S, A, S)
        P_exit = np.zeros((M, F, C, A))
        P_exit[M - 1] = success[M - 1]
        reward = UserModel.reward_table(M)  # [k, f2, ac2]
        R = np.broadcast_to(reward[:, None, None, None, :, :], (M, F, C, M, F, C)).reshape(S, S).copy()
        R_exit = np.full(S, reward[M - 1, FOCUSED, COMPLETED])
        return cls(P, R, P_exit.reshape(S, A), R_exit, act.encode(*act.start))

    @property
    def n_states(self) -> int:
        return self.P.shape[0]

    @property
    def n_actions(self) -> int:
        return self.P.shape[1]

    def expected_reward(self) -> np.ndarray:
        """``r[s, a]``: the expected immediate reward."""
        return np.einsum("sat,st->sa", self.P, self.R) + self.P_exit * self.R_exit[:, None]

    def value_iteration(
        self, gamma: float, mask: np.ndarray | None = None, tol: float = 1e-12, max_iter: int = 100_000
    ) -> tuple[np.ndarray, np.ndarray]:
        """Optimal ``(V, Q)`` with discount ``gamma < 1`` over the allowed actions ``mask[s, a]``."""
        if not 0 <= gamma < 1:
            raise ValueError(f"value iteration needs 0 <= gamma < 1, got {gamma}")
        r = self.expected_reward()
        allowed = np.ones(r.shape, bool) if mask is None else np.asarray(mask, bool)
        if not allowed.any(axis=1).all():
            raise ValueError("every state needs at least one allowed action")
        V = np.zeros(self.n_states)
        for _ in range(max_iter):
            Q = r + gamma * self.P @ V
            V_new = np.where(allowed, Q, -np.inf).max(axis=1)
            if np.abs(V_new - V).max() < tol:
                V = V_new
                break
            V = V_new
        Q = np.where(allowed, r + gamma * self.P @ V, -np.inf)
        return V, Q

    def greedy_policy(self, Q: np.ndarray) -> np.ndarray:
        return np.argmax(Q, axis=1)

    def evaluate(self, policy: np.ndarray, gamma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation of the return of a deterministic policy, per start state.

        With ``gamma = 1`` (the cumulative reward per episode of the paper's
        Figure 8) the policy must terminate with probability one; otherwise
        ``ValueError``.
        """
        s = np.arange(self.n_states)
        Pp = self.P[s, policy]  # (S, S)
        exit_p = self.P_exit[s, policy]
        r = (Pp * self.R).sum(1) + exit_p * self.R_exit
        A = np.eye(self.n_states) - gamma * Pp
        try:
            mean = np.linalg.solve(A, r)
        except np.linalg.LinAlgError:
            raise ValueError("the policy does not terminate: its undiscounted return is undefined") from None
        if not np.isfinite(mean).all() or np.abs(A @ mean - r).max() > 1e-6:
            raise ValueError("the policy does not terminate: its undiscounted return is undefined")
        # Second moment: E[G^2] = sum P (R^2 + 2 gamma R m' + gamma^2 M2') + exit R_exit^2.
        b = (Pp * (self.R**2 + 2 * gamma * self.R * mean[None, :])).sum(1) + exit_p * self.R_exit**2
        second = np.linalg.solve(np.eye(self.n_states) - gamma**2 * Pp, b)
        return mean, np.sqrt(np.maximum(second - mean**2, 0.0))


@dataclass(frozen=True)
class OptimalSolution:
    """What the optimum of a user model is, for reports and the convergence criterion."""

    discounted_value: float
    """Optimal expected discounted return from the start state (value iteration)."""
    expected_return: float
    """Expected cumulative (undiscounted) reward per episode of that policy."""
    return_std: float
    """Standard deviation of the cumulative reward per episode of that policy."""
    policy: np.ndarray
    Q: np.ndarray
    optimal_actions: np.ndarray
    """``(S, A)`` bool: the actions within ``1e-9`` of the optimal value in each state."""
    reach: np.ndarray
    """``(S,)`` bool: states reachable from the start when only optimal actions are taken."""


def optimal_support(mdp: TabularMDP, Q: np.ndarray, atol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """The optimal actions of ``Q`` and the states an optimal policy can reach."""
    best = Q.max(axis=1, keepdims=True)
    optimal = np.isfinite(Q) & (Q >= best - atol)
    reach = np.zeros(mdp.n_states, dtype=bool)
    reach[mdp.start] = True
    frontier = [mdp.start]
    while frontier:
        s = frontier.pop()
        nxt = np.flatnonzero((mdp.P[s, optimal[s]] > 0).any(axis=0) & ~reach)
        reach[nxt] = True
        frontier.extend(nxt.tolist())
    return optimal, reach


def solve(model: UserModel, gamma: float = 0.8, mask: np.ndarray | None = None) -> OptimalSolution:
    """Optimal policy of a user model over the allowed labeled behaviors ``mask``."""
    mdp = TabularMDP.from_model(model)
    V, Q = mdp.value_iteration(gamma, mask)
    policy = mdp.greedy_policy(Q)
    mean, std = mdp.evaluate(policy, gamma=1.0)
    optimal, reach = optimal_support(mdp, Q)
    return OptimalSolution(float(V[mdp.start]), float(mean[mdp.start]), float(std[mdp.start]), policy, Q, optimal, reach)
