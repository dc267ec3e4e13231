"""Many runs of Q-learning with UCB at once, vectorized across runs with NumPy.

A researcher sweeps users x compliances x methods x seeds; each run is small
(a 300 x 81 table) but they are many. :func:`train_batch` advances every active
run by one turn per iteration with array operations, so the per-turn cost of
Python is paid once for all runs.

The result is the same algorithm as :class:`~assistlearn.agents.qlearning.QLearningUCB`
driving :class:`~assistlearn.users.env.AssistanceEnv`, step for step: each run's
environment draws its uniforms from a ``numpy.random.Generator`` seeded like the
environment's ``reset(seed=...)`` (one per reset, three per turn, consumed in the
same order), samples with the same inverse-CDF function, and the agent breaks
ties with the same keys. The tests check that both give the same episodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..states import N_ACTIVITY, N_FUNCTIONING, N_LABELS
from ..users.env import cumulative
from ..users.model import COMPLETED, FOCUSED, UserModel
from .candidates import CandidateSpec, needs_expansion
from .qlearning import QLearningConfig
from .ucb import argmax_tiebreak, ucb_scores


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run: a user model, a candidate set, and the two seeds."""

    model: UserModel
    candidates: CandidateSpec
    env_seed: int
    agent_seed: int


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-episode statistics of every run, shape ``(n_runs, n_episodes)``, and final tables."""

    steps: np.ndarray
    returns: np.ndarray
    undesirable: np.ndarray
    terminated: np.ndarray
    q: np.ndarray
    counts: np.ndarray
    depth: np.ndarray
    keys: np.ndarray

    def greedy_policy(self, specs: Sequence[RunSpec]) -> np.ndarray:
        """``(n_runs, n_states)`` greedy action of each run (ties as the plain agent breaks them)."""
        out = np.empty(self.q.shape[:2], dtype=np.int64)
        S = self.q.shape[1]
        for r, spec in enumerate(specs):
            cand = spec.candidates.mask(np.arange(S), self.depth[r])
            out[r] = argmax_tiebreak(np.where(cand, self.q[r], -np.inf), self.keys[r])
        return out


class _Uniforms:
    """Per-run uniform streams read in blocks, in exactly the order the env draws them."""

    def __init__(self, seeds: Sequence[int], block: int = 4096) -> None:
        self.rngs = [np.random.default_rng(s) for s in seeds]
        self.block = block
        self.buf = np.stack([g.random(block) for g in self.rngs])
        self.pos = np.zeros(len(self.rngs), dtype=np.int64)
        self.end = np.full(len(self.rngs), block, dtype=np.int64)

    def take(self, runs: np.ndarray, n: int) -> np.ndarray:
        low = runs[self.pos[runs] + n > self.end[runs]]
        for r in low:  # refill rarely: keep the unread tail, then continue the stream
            tail = self.buf[r, self.pos[r] : self.end[r]].copy()
            self.buf[r, : len(tail)] = tail
            self.buf[r, len(tail) :] = self.rngs[r].random(self.block - len(tail))
            self.pos[r], self.end[r] = 0, self.block
        idx = self.pos[runs, None] + np.arange(n)
        self.pos[runs] += n
        return self.buf[runs[:, None], idx]


def train_batch(
    runs: Sequence[RunSpec],
    n_episodes: int,
    config: QLearningConfig | None = None,
    max_episode_steps: int = 10_000,
    progress: Callable[[int], None] | None = None,
) -> BatchResult:
    """Train every run for ``n_episodes`` episodes; see the module docstring.

    All runs must share one activity (the same state and action spaces).
    ``progress(n)`` is called with the number of episodes finished since its last call.
    """
    config = config or QLearningConfig()
    if not runs:
        raise ValueError("no runs to train")
    activity = runs[0].model.activity
    if any(r.model.activity.n_states != activity.n_states or r.model.activity.n_actions != activity.n_actions for r in runs):
        raise ValueError("all runs must share one activity")
    R, S, A, M = len(runs), activity.n_states, activity.n_actions, activity.n_steps
    B = activity.n_behaviors

    # Environment tables, one copy per distinct user model.
    models = list({id(r.model): r.model for r in runs}.values())
    model_of = np.array([models.index(r.model) for r in runs])
    cdf_fnc = np.stack([cumulative(m.T_fnc) for m in models])  # (U, 5, M, A, 5)
    cdf_ac = np.stack([cumulative(m.T_ac) for m in models])  # (U, 5, 5, M, 5)
    cdf_step = np.stack(
        [cumulative(np.where(m.step_next.sum(1, keepdims=True) > 0, m.step_next, 1.0)) for m in models]
    )  # (U, M, M)
    reward = UserModel.reward_table(M)
    start = activity.encode(*activity.start)

    specs = list({id(r.candidates): r.candidates for r in runs}.values())
    spec_of = np.array([specs.index(r.candidates) for r in runs])
    rank_pos = np.stack([s.rank_position for s in specs])  # (C, S, B)
    available = np.stack([s.available for s in specs])  # (C, A)

    q = np.full((R, S, A), config.q_init)
    counts = np.zeros((R, S, A), dtype=np.int64)
    helped = np.zeros((R, S, A), dtype=np.int64)
    visits = np.zeros((R, S), dtype=np.int64)
    depth = np.stack([np.full(S, runs[r].candidates.initial_depth, dtype=np.int64) for r in range(R)])
    keys = np.stack([np.random.default_rng(r.agent_seed).random((S, A)) for r in runs])
    uniforms = _Uniforms([r.env_seed for r in runs])

    steps = np.zeros((R, n_episodes), dtype=np.int64)
    returns = np.zeros((R, n_episodes))
    bad = np.zeros((R, n_episodes), dtype=np.int64)
    terminated_out = np.zeros((R, n_episodes), dtype=bool)

    state = np.full(R, start, dtype=np.int64)
    episode = np.zeros(R, dtype=np.int64)
    t_in_episode = np.zeros(R, dtype=np.int64)
    ep_return = np.zeros(R)
    ep_bad = np.zeros(R, dtype=np.int64)
    everyone = np.arange(R)
    uniforms.take(everyone, 1)  # the first reset
    active = everyone

    def cand_mask(run: np.ndarray, s: np.ndarray) -> np.ndarray:
        pos = rank_pos[spec_of[run], s]  # (n, B)
        admitted = pos < depth[run, s][:, None]
        return np.repeat(admitted, N_LABELS, axis=1) & available[spec_of[run]]

    while active.size:
        s = state[active]
        cand = cand_mask(active, s)
        grow = needs_expansion(cand, counts[active, s], helped[active, s], depth[active, s], B, config.fallback_after)
        while grow.any():
            depth[active[grow], s[grow]] += 1
            cand = cand_mask(active, s)
            grow = needs_expansion(cand, counts[active, s], helped[active, s], depth[active, s], B, config.fallback_after)
        scores = ucb_scores(q[active, s], counts[active, s], visits[active, s], config.lam, cand)
        a = argmax_tiebreak(scores, keys[active, s])

        # The environment's step, as AssistanceEnv.step does it.
        u = uniforms.take(active, 3)
        k, rest = np.divmod(s, N_FUNCTIONING * N_ACTIVITY)
        f, ac = np.divmod(rest, N_ACTIVITY)
        mo = model_of[active]
        f2 = _sample(cdf_fnc[mo, f, k, a], u[:, 0])
        ac2 = _sample(cdf_ac[mo, f2, ac, k], u[:, 1])
        r = reward[k, f2, ac2]
        success = (f2 == FOCUSED) & (ac2 == COMPLETED)
        term = success & (k == M - 1)
        k2 = np.where(success & ~term, _sample(cdf_step[mo, k], u[:, 2]), k)
        s2 = (k2 * N_FUNCTIONING + f2) * N_ACTIVITY + ac2

        # Q-learning update, as QLearningUCB.update does it.
        next_best = np.where(cand_mask(active, s2), q[active, s2], -np.inf).max(axis=1)
        target = np.where(term, r, r + config.gamma * np.where(term, 0.0, next_best))
        q[active, s, a] += config.alpha * (target - q[active, s, a])
        counts[active, s, a] += 1
        helped[active, s, a] += r >= 0
        visits[active, s] += 1

        t_in_episode[active] += 1
        ep_return[active] += r
        ep_bad[active] += r < 0
        state[active] = s2
        done = term | (t_in_episode[active] >= max_episode_steps)
        if done.any():
            fin = active[done]
            e = episode[fin]
            steps[fin, e] = t_in_episode[fin]
            returns[fin, e] = ep_return[fin]
            bad[fin, e] = ep_bad[fin]
            terminated_out[fin, e] = term[done]
            episode[fin] += 1
            t_in_episode[fin] = 0
            ep_return[fin] = 0.0
            ep_bad[fin] = 0
            state[fin] = start
            uniforms.take(fin, 1)  # the reset after the episode
            if progress is not None:
                progress(int(done.sum()))
            active = active[episode[active] < n_episodes]
    return BatchResult(steps, returns, bad, terminated_out, q, counts, depth, keys)


def _sample(cdf: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Same rule as :func:`assistlearn.users.env.sample_index`, on rows of a 2-D array."""
    return np.minimum((cdf <= u[:, None]).sum(axis=1), cdf.shape[1] - 1)
