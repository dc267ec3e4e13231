"""The exact MDP of a user model: its tables, policy iteration and policy evaluation.

The learner never sees this; it is the yardstick. Convergence is measured against
the optimal policy's expected return computed here from the tables, not eyeballed
from a curve, and a learner's greedy policy is measured by :func:`policy_return`:
its exact expected cumulative reward per episode from the start state.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from threadpoolctl import ThreadpoolController

from .._budget import check_memory
from ..activities import Activity
from ..states import N_ACTIVITY, N_FUNCTIONING
from .model import COMPLETED, FOCUSED, UserModel


@functools.cache
def _blas() -> ThreadpoolController:
    return ThreadpoolController()


def one_blas_thread(func):
    """Run ``func`` with BLAS on one thread.

    The solves here are small (at most 300 x 300): on one thread each takes about
    a millisecond, while BLAS threads on a busy machine, or beside a parallel
    trainer's threads that still spin, can make it a hundred times slower.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with _blas().limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper


def table_bytes(activity: Activity) -> int:
    """Bytes of one user model's dense ``P`` (states x labeled behaviors x states float64): 58 MB
    on tea-making, growing with the square of the steps."""
    return activity.n_states * activity.n_actions * activity.n_states * 8


def check_table_memory(activity: Activity, tables: int = 1, what: str = "the exact tables of one user") -> None:
    """Refuse ``activity`` in one line (:class:`~assistlearn.errors.TooLargeError`) if ``tables``
    of its dense tables cannot fit in memory (:func:`~assistlearn._budget.check_memory`)."""
    check_memory(tables * table_bytes(activity),
                 f"{what} of activity {activity.name!r} ({activity.n_steps} steps, {activity.n_behaviors} behaviors) "
                 "need about {need}", "use an activity with fewer steps or behaviors")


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
    def from_model(cls, model: UserModel, out: np.ndarray | None = None) -> TabularMDP:
        """The dense tables of ``model``.

        Building them takes a fraction of a second and ``P`` holds ``S * A * S``
        floats (58 MB for tea-making), so build one per user model and reuse it:
        what :func:`policy_return` needs besides ``P`` (the expected immediate
        rewards) is computed on its first call and kept with the tables.

        ``out``: a C-contiguous float64 array of ``S * A * S`` elements to build
        ``P`` in (overwritten; the tables then share it). Memory fresh from the
        system can cost ten times the building itself when many tables are alive
        (each page is faulted in), so an experiment that builds many tables
        reuses the memory of those it no longer needs.
        """
        act = model.activity
        if out is None:
            check_table_memory(act)  # a one-line refusal, not a MemoryError or the OOM killer part-way
        M, A = act.n_steps, act.n_actions
        F, C = N_FUNCTIONING, N_ACTIVITY
        # J[k, f, ac, a, f2, ac2] = T_fnc[f, k, a, f2] * T_ac[f2, ac, k, ac2]
        J = np.einsum("fkaF,FckC->kfcaFC", model.T_fnc, model.T_ac)
        shape = (M, F, C, A, M, F, C)
        if out is None:
            P = np.zeros(shape)
        else:
            if out.dtype != np.float64 or out.size != math.prod(shape) or not out.flags.c_contiguous:
                raise ValueError(f"out must be a C-contiguous float64 array of {math.prod(shape)} elements")
            P = out.reshape(shape)
            P.fill(0.0)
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

    @cached_property
    def _reward_sa(self) -> np.ndarray:
        # Kept for policy_return; the tables never change (frozen, built once).
        return self.expected_reward()

    def policy_return(self, policy: np.ndarray, horizon: int = 10_000) -> float:
        """:func:`policy_return` of ``policy`` on these tables."""
        return policy_return(self, policy, horizon)

    def value_iteration(
        self, gamma: float, mask: np.ndarray | None = None, tol: float = 1e-12, max_iter: int = 100_000
    ) -> tuple[np.ndarray, np.ndarray]:
        """Optimal ``(V, Q)`` with discount ``gamma < 1`` over the allowed actions ``mask[s, a]``."""
        r, allowed = self._discounted_problem(gamma, mask)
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

    @one_blas_thread
    def policy_iteration(self, gamma: float, mask: np.ndarray | None = None, max_iter: int = 1_000) -> tuple[np.ndarray, np.ndarray]:
        """Optimal ``(V, Q)`` as :meth:`value_iteration` gives them, by policy iteration (exact for ``gamma < 1``).

        Evaluate the current policy exactly (one linear solve), improve it greedily,
        and stop when no state's action can be improved by more than rounding: a
        state keeps its action unless another is better by ``1e-12`` (relative), so
        tied actions cannot make it cycle. The result is exact to rounding, where
        value iteration stops within its tolerance; a handful of iterations instead
        of a few hundred sweeps (about 0.03 s against 0.3-0.5 s on tea-making).
        """
        r, allowed = self._discounted_problem(gamma, mask)
        s = np.arange(self.n_states)
        eye = np.eye(self.n_states)
        policy = np.where(allowed, r, -np.inf).argmax(axis=1)
        for _ in range(max_iter):
            V = np.linalg.solve(eye - gamma * self.P[s, policy], r[s, policy])
            Q = np.where(allowed, r + gamma * (self.P @ V), -np.inf)
            best = Q.max(axis=1)
            better = best > Q[s, policy] + 1e-12 * np.maximum(1.0, np.abs(best))
            if not better.any():
                return V, Q
            policy = np.where(better, Q.argmax(axis=1), policy)
        raise RuntimeError(f"policy iteration did not settle in {max_iter} iterations")

    def _discounted_problem(self, gamma: float, mask: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """``(r, allowed)`` of a discounted problem, its arguments checked."""
        if not 0 <= gamma < 1:
            raise ValueError(f"a discounted problem needs 0 <= gamma < 1, got {gamma}")
        r = self.expected_reward()
        allowed = np.ones(r.shape, bool) if mask is None else np.asarray(mask, bool)
        if not allowed.any(axis=1).all():
            raise ValueError("every state needs at least one allowed action")
        return r, allowed

    def greedy_policy(self, Q: np.ndarray) -> np.ndarray:
        return np.argmax(Q, axis=1)

    @one_blas_thread
    def evaluate(self, policy: np.ndarray, gamma: float = 1.0, *, reached: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation of the return of a deterministic policy, per start state.

        With ``gamma = 1`` (the cumulative reward per episode of the paper's
        Figure 8) the policy must terminate with probability one; otherwise
        ``ValueError``. ``reached``: only over the states the policy reaches from
        :attr:`start` (it may loop forever in states it never reaches, such as a
        lapse where the repository lacks every behavior that helps); the others' entries are NaN.
        """
        s = reachable_states(self, policy) if reached else np.arange(self.n_states)
        Pp = self.P[s[:, None], policy[s][:, None], s[None, :]]  # nothing leaves the reached states but exits
        mean, std = _moments(Pp, self.P_exit[s, policy[s]], self.R[s[:, None], s[None, :]], self.R_exit[s], gamma)
        out_mean, out_std = np.full(self.n_states, np.nan), np.full(self.n_states, np.nan)
        out_mean[s], out_std[s] = mean, std
        return out_mean, out_std


def _moments(Pp: np.ndarray, exit_p: np.ndarray, R: np.ndarray, R_exit: np.ndarray,
             gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation, from each state of a chain (``Pp`` among them, ``exit_p`` out), of
    the sum of the rewards ``R`` of its transitions and ``R_exit`` of its exit, discounted by ``gamma``;
    ``ValueError`` if, undiscounted, it may never end (or its sum is beyond a float's precision)."""
    r = (Pp * R).sum(1) + exit_p * R_exit
    # Whether it terminates is read off the tables, not off the solve: a user who
    # almost never finishes has a near-singular system and a huge, exact return.
    terminates = gamma < 1 or _terminates(Pp, exit_p)
    mean = _solve_exactly(np.eye(len(r)) - gamma * Pp, r) if terminates else None
    if mean is None:
        raise ValueError("the policy does not terminate: its undiscounted return is undefined")
    # Second moment: E[G^2] = sum P (R^2 + 2 gamma R m' + gamma^2 M2') + exit R_exit^2.
    b = (Pp * (R**2 + 2 * gamma * R * mean[None, :])).sum(1) + exit_p * R_exit**2
    second = np.linalg.solve(np.eye(len(r)) - gamma**2 * Pp, b)
    return mean, np.sqrt(np.maximum(second - mean**2, 0.0))


@one_blas_thread
def episode_turns(mdp: TabularMDP, policy: np.ndarray) -> tuple[float, float]:
    """Mean and standard deviation of the turns per episode of ``policy`` from ``mdp.start``, over the
    states it reaches (``inf`` if, from one of them, it may never end, or its length is beyond a
    float's precision): the moments of the return with a reward of 1 for every turn."""
    states = reachable_states(mdp, policy)
    P = mdp.P[states[:, None], policy[states][:, None], states[None, :]]
    try:
        mean, std = _moments(P, mdp.P_exit[states, policy[states]], np.ones_like(P), np.ones(states.size), 1.0)
    except (ValueError, np.linalg.LinAlgError):
        return math.inf, math.inf
    start = int(np.searchsorted(states, mdp.start))
    return float(mean[start]), float(std[start])


@one_blas_thread
def policy_return(mdp: TabularMDP, policy: np.ndarray, horizon: int = 10_000) -> float:
    """Exact expected cumulative (undiscounted) reward per episode of ``policy`` from the start state.

    Only the states ``policy`` reaches from ``mdp.start`` matter (``policy`` may
    loop forever elsewhere): the value recursion ``V = r + P V`` is solved on
    them alone. If, within them, ``policy`` does not terminate with probability
    one (some reachable state cannot reach an exit; or, numerically, the system
    is singular or its solution fails it beyond the rounding of its terms' scale),
    the episode would run until the environment's safety limit, so the return
    is instead the exact expected reward of the first ``horizon`` turns, ``sum_{t < horizon} P^t r``: the
    recursion ``V_h = r + P V_(h-1)`` iterated ``horizon`` times, computed by
    repeated squaring. It never raises for a valid policy.

    Parameters
    ----------
    mdp
        The tables; build them once per user model (:meth:`TabularMDP.from_model`).
    policy
        ``(S,)`` integer: the action of each state (a learner's greedy policy).
    horizon
        Turns of the safety limit (``max_episode_steps`` of the environment).

    Returns
    -------
    float
        The expected return. On tea-making one call takes well under a millisecond.
    """
    S, A = mdp.n_states, mdp.n_actions
    policy = np.asarray(policy)
    if policy.shape != (S,) or not np.issubdtype(policy.dtype, np.integer):
        raise ValueError(f"policy must be an integer array of shape ({S},), got {policy.dtype} {policy.shape}")
    if policy.min() < 0 or policy.max() >= A:
        raise ValueError(f"policy actions must be in 0..{A - 1}, got {policy.min()}..{policy.max()}")
    if horizon < 0:
        raise ValueError(f"horizon must be >= 0, got {horizon}")
    states = reachable_states(mdp, policy)
    acts = policy[states]
    P = mdp.P[states[:, None], acts[:, None], states[None, :]]  # (n, n): nothing leaves the reachable set
    r = mdp._reward_sa[states, acts]
    start = int(np.searchsorted(states, mdp.start))
    if _terminates(P, mdp.P_exit[states, acts]):
        V = _solve_exactly(np.eye(states.size) - P, r)
        if V is not None:
            return float(V[start])
    # [[P, r], [0, 1]]^h = [[P^h, sum_{t<h} P^t r], [0, 1]]: the h-turn values in the last column.
    n = states.size
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n], M[n, n] = P, r, 1.0
    return float(np.linalg.matrix_power(M, int(horizon))[start, n])


def _solve_exactly(system: np.ndarray, b: np.ndarray, rtol: float = 1e-10) -> np.ndarray | None:
    """``x`` with ``system @ x = b`` to rounding, or ``None`` if the solve fails or ``x`` does not satisfy it.

    The residual is measured against the scale of the equations' terms (``|system| |x| + |b|``), as
    the solve's own rounding is: a user who almost never finishes (compliance 1e-10) has returns
    near -5e10, whose solution, exact to rounding, leaves a residual of a few 1e-6; a solution
    that fails the equations is off by far more than ``rtol`` of their scale.
    """
    try:
        x = np.linalg.solve(system, b)
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(x).all():
        return None
    scale = np.abs(system).sum(axis=1).max() * np.abs(x).max() + np.abs(b).max()
    return x if np.abs(system @ x - b).max() <= rtol * scale else None


def reachable_states(mdp: TabularMDP, policy: np.ndarray) -> np.ndarray:
    """Sorted states reachable from the start under ``policy`` (``P[s, policy[s]] > 0``)."""
    reach = np.zeros(mdp.n_states, dtype=bool)
    reach[mdp.start] = True
    frontier = np.array([mdp.start])
    while frontier.size:
        nxt = (mdp.P[frontier, policy[frontier]] > 0).any(axis=0) & ~reach
        reach |= nxt
        frontier = np.flatnonzero(nxt)
    return np.flatnonzero(reach)


def _terminates(P: np.ndarray, exit_p: np.ndarray) -> bool:
    """Whether every state of the closed chain ``P`` can reach a state with ``exit_p > 0``."""
    can = exit_p > 0
    step = P > 0
    while True:
        new = step[:, can].any(axis=1) & ~can
        if not new.any():
            return bool(can.all())
        can |= new
