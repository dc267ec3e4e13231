"""Many runs of Q-learning with UCB at once: the fast trainer.

A researcher sweeps users x compliances x methods x seeds; each run is a small
table but they are many. :func:`train_batch` runs them in compiled code
(:mod:`._kernel`, Numba), spread over the cores.

It is the same algorithm as :class:`~assistlearn.agents.qlearning.QLearningUCB`
driving :class:`~assistlearn.users.env.AssistanceEnv`, turn for turn: each run's
environment draws its uniforms from a ``numpy.random.Generator`` seeded as the
environment's ``reset(seed=...)`` seeds it (one per reset, three per turn, in the
same order), samples with the same inverse-CDF rule, and the agent breaks ties
with the same keys. The tests check that both give the same episodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..users.env import cumulative
from ..users.model import UserModel
from . import _kernel
from ..states import N_LABELS
from .candidates import CandidateSpec, narrow_to_labels
from .qlearning import QLearningConfig
from .ucb import argmax_tiebreak

UNIFORM_BLOCK = 1 << 14
"""Uniforms drawn per run at a time; the kernel returns for a refill when a block runs low."""


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run: a user model, a candidate set, the two seeds, and optionally the optimum.

    ``optimal_actions[s, a]`` (bool) marks the optimal actions and ``reach[s]`` the
    states the optimal policy can reach; when given, the trainer records after
    every episode whether the greedy policy is optimal there.
    """

    model: UserModel
    candidates: CandidateSpec
    env_seed: int
    agent_seed: int
    optimal_actions: np.ndarray | None = None
    reach: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-episode statistics of every run, shape ``(n_runs, n_episodes)``, and the final tables."""

    steps: np.ndarray
    returns: np.ndarray
    undesirable: np.ndarray
    """Turns per episode that put the user in an undesirable state."""
    terminated: np.ndarray
    greedy_optimal: np.ndarray | None
    """After each episode, whether the greedy policy was optimal (``None`` unless asked)."""
    q: np.ndarray
    counts: np.ndarray
    depth: np.ndarray
    keys: np.ndarray
    label_helped: np.ndarray
    """``(n_runs, N_LABELS)``: tries that helped, per label, over all states."""
    open_labels: np.ndarray
    """``(n_runs, n_states)``: states whose candidates have every label."""
    share_labels: bool

    def greedy_policy(self, specs: Sequence[RunSpec]) -> np.ndarray:
        """``(n_runs, n_states)`` greedy action of each run, ties broken as the plain agent does."""
        out = np.empty(self.q.shape[:2], dtype=np.int64)
        states = np.arange(self.q.shape[1])
        for r, spec in enumerate(specs):
            cand = spec.candidates.mask(states, self.depth[r])
            if self.share_labels:
                cand = narrow_to_labels(cand, self.label_helped[r], self.open_labels[r])
            out[r] = argmax_tiebreak(np.where(cand, self.q[r], -np.inf), self.keys[r])
        return out


def _stack_unique(objects: list, make) -> tuple[np.ndarray, np.ndarray]:
    unique = list({id(o): o for o in objects}.values())
    index = np.array([next(i for i, u in enumerate(unique) if u is o) for o in objects], dtype=np.int64)
    return np.ascontiguousarray(np.stack([make(u) for u in unique])), index


def train_batch(
    runs: Sequence[RunSpec],
    n_episodes: int,
    config: QLearningConfig | None = None,
    max_episode_steps: int = 10_000,
    progress: Callable[[int], None] | None = None,
) -> BatchResult:
    """Train every run for ``n_episodes`` episodes (see the module docstring).

    All runs must share one activity's state and action spaces. ``progress(n)`` is
    called with the number of episodes finished since its last call.
    """
    config = config or QLearningConfig()
    if not runs:
        raise ValueError("no runs to train")
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    activity = runs[0].model.activity
    for r in runs:
        if (r.model.activity.n_states, r.model.activity.n_actions) != (activity.n_states, activity.n_actions):
            raise ValueError("all runs must share one activity")
    R, S, A, M = len(runs), activity.n_states, activity.n_actions, activity.n_steps

    models = [r.model for r in runs]
    cdf_fnc, model_of = _stack_unique(models, lambda m: cumulative(m.T_fnc))
    cdf_ac, _ = _stack_unique(models, lambda m: cumulative(m.T_ac))
    cdf_step, _ = _stack_unique(
        models, lambda m: cumulative(np.where(m.step_next.sum(1, keepdims=True) > 0, m.step_next, 1.0))
    )
    cands = [r.candidates for r in runs]
    rank_pos, spec_of = _stack_unique(cands, lambda c: c.rank_position.astype(np.int64))
    available, _ = _stack_unique(cands, lambda c: c.available.astype(np.bool_))
    reward = UserModel.reward_table(M)
    start = activity.encode(*activity.start)

    q = np.full((R, S, A), config.q_init)
    counts = np.zeros((R, S, A), dtype=np.int64)
    helped = np.zeros((R, S, A), dtype=np.int64)
    visits = np.zeros((R, S), dtype=np.int64)
    depth = np.stack([c.start_depth for c in cands])
    label_helped = np.zeros((R, N_LABELS), dtype=np.int64)
    lab_ok = np.ones((R, N_LABELS), dtype=np.bool_)
    open_lab = np.zeros((R, S), dtype=np.bool_)
    keys = np.stack([np.random.default_rng(r.agent_seed).random((S, A)) for r in runs])

    rngs = [np.random.default_rng(r.env_seed) for r in runs]
    ubuf = np.stack([g.random(UNIFORM_BLOCK) for g in rngs])
    upos = np.ones(R, dtype=np.int64)  # the first reset's uniform
    uend = np.full(R, UNIFORM_BLOCK, dtype=np.int64)

    state = np.full(R, start, dtype=np.int64)
    episode = np.zeros(R, dtype=np.int64)
    t_in = np.zeros(R, dtype=np.int64)
    ep_ret = np.zeros(R)
    ep_bad = np.zeros(R, dtype=np.int64)
    steps = np.zeros((R, n_episodes), dtype=np.int64)
    returns = np.zeros((R, n_episodes))
    bad = np.zeros((R, n_episodes), dtype=np.int64)
    term = np.zeros((R, n_episodes), dtype=np.bool_)

    track = all(r.optimal_actions is not None and r.reach is not None for r in runs)
    if track:
        optimal_actions = np.stack([np.asarray(r.optimal_actions, dtype=np.bool_) for r in runs])
        reach = np.stack([np.asarray(r.reach, dtype=np.bool_) for r in runs])
    else:
        optimal_actions = np.zeros((0, S, A), dtype=np.bool_)
        reach = np.zeros((0, S), dtype=np.bool_)
    greedy_ok = np.zeros((R, n_episodes), dtype=np.bool_)

    reported = 0
    while True:
        _kernel.run_kernel(
            n_episodes, max_episode_steps, config.gamma, config.alpha, config.alpha_power, config.lam, config.fallback_after,
            config.share_labels, cdf_fnc, cdf_ac, cdf_step, reward, start, model_of, spec_of, rank_pos, available,
            q, counts, helped, visits, depth, keys, label_helped, lab_ok, open_lab, ubuf, upos, uend,
            state, episode, t_in, ep_ret, ep_bad, steps, returns, bad, term,
            optimal_actions, reach, greedy_ok,
        )
        done = int(episode.sum())
        if progress is not None and done > reported:
            progress(done - reported)
            reported = done
        pending = np.flatnonzero(episode < n_episodes)
        if not pending.size:
            break
        for r in pending:  # continue each run's stream where its block ran low
            tail = ubuf[r, upos[r] : uend[r]].copy()
            ubuf[r, : len(tail)] = tail
            ubuf[r, len(tail) :] = rngs[r].random(UNIFORM_BLOCK - len(tail))
            upos[r], uend[r] = 0, UNIFORM_BLOCK
    return BatchResult(
        steps, returns, bad, term, greedy_ok if track else None, q, counts, depth, keys, label_helped, open_lab, config.share_labels
    )
