"""Many runs of Q-learning with UCB at once: the fast trainer.

A researcher sweeps users x compliances x methods x seeds; each run is a small
table but they are many. :func:`train_batch` runs them in compiled code
(:mod:`._kernel`, Numba), spread over the cores.

It is the same algorithm as the plain agents (:class:`~assistlearn.agents.qlearning.QLearningUCB`,
:class:`~assistlearn.agents.pooled.PooledLearner`) driving
:class:`~assistlearn.users.env.AssistanceEnv`, made of the same rule functions,
turn for turn: each run's
environment draws its uniforms from a ``numpy.random.Generator`` seeded as the
environment's ``reset(seed=...)`` seeds it (one per reset, three per turn, in the
same order), samples with the same inverse-CDF rule, and the agent breaks ties
with the same keys. The tests check that both give the same episodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..states import N_FUNCTIONING, N_LABELS
from ..users.env import cumulative, step_cdf
from ..users.model import UserModel
from . import _kernel, blocks, evidence
from .candidates import CandidateSpec
from .learners import LearnerConfig
from .pooled import PooledConfig, block_layout, level_cells, n_cells, n_scores
from .qlearning import QLearningConfig

UNIFORM_BLOCK = 1 << 14
"""Uniforms drawn per run at a time; the kernel returns for a refill when a block runs low."""


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run: a user model, a candidate set, the two seeds, and optionally the optimum.

    ``optimal_actions[s, a]`` (bool) marks the optimal actions and ``reach[s]`` the
    states the optimal policy can reach; when given, the trainer records after
    every episode whether the greedy policy is optimal there. A drifting user has
    ``phases`` (:class:`~assistlearn.users.Phase`: ``from_episode`` and ``model``;
    the first is ``model`` from episode 0) and, to track the greedy policy,
    ``phase_optima``: ``(optimal_actions, reach)`` per phase. ``groups`` (one
    ``(n_states,)`` partition per phase) is what the ``limit`` learner is told.
    """

    model: UserModel
    candidates: CandidateSpec
    env_seed: int
    agent_seed: int
    optimal_actions: np.ndarray | None = None
    reach: np.ndarray | None = None
    phases: tuple = ()
    phase_optima: tuple = ()
    groups: tuple = ()

    def phase_list(self) -> list[tuple[int, UserModel]]:
        """``(from_episode, model)`` of every phase; one phase without drift."""
        if not self.phases:
            return [(0, self.model)]
        return [(int(p.from_episode), p.model) for p in self.phases]

    def optima(self) -> list[tuple[np.ndarray, np.ndarray]] | None:
        if self.phase_optima:
            return list(self.phase_optima)
        if self.optimal_actions is None or self.reach is None:
            return None
        return [(self.optimal_actions, self.reach)] * len(self.phase_list())


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-episode statistics of every run, shape ``(n_runs, n_episodes)``, and what was learned."""

    steps: np.ndarray
    returns: np.ndarray
    undesirable: np.ndarray
    """Turns per episode that put the user in an undesirable state."""
    terminated: np.ndarray
    greedy_optimal: np.ndarray | None
    """After each episode, whether the greedy policy was optimal for that episode's phase (``None`` unless asked)."""
    greedy_at: dict[int, np.ndarray]
    """Episodes learned -> ``(n_runs, n_states)`` greedy action of each run then (the snapshots and the end)."""
    learned: _kernel.Learned
    """The final arrays of every run (``q`` for Q-learning, ``succ``/``fail``/... for the pooled learner)."""

    # The learned arrays by name, as the plain agents name them.
    q = property(lambda self: self.learned.q)
    counts = property(lambda self: self.learned.counts)
    depth = property(lambda self: self.learned.depth)
    keys = property(lambda self: self.learned.keys)
    label_helped = property(lambda self: self.learned.label_helped)
    open_labels = property(lambda self: self.learned.open_lab)
    succ = property(lambda self: self.learned.succ)
    fail = property(lambda self: self.learned.fail)
    cusum = property(lambda self: self.learned.cusum)
    remap = property(lambda self: self.learned.remap)
    score = property(lambda self: self.learned.score)

    def greedy_policy(self, specs: Sequence[RunSpec] | None = None) -> np.ndarray:
        """``(n_runs, n_states)`` greedy action of each run at the end, ties broken as the plain agents do."""
        return self.greedy_at[self.returns.shape[1]]


def _stack_unique(objects: list, make) -> tuple[np.ndarray, np.ndarray]:
    unique = list({id(o): o for o in objects}.values())
    index = np.array([next(i for i, u in enumerate(unique) if u is o) for o in objects], dtype=np.int64)
    return np.ascontiguousarray(np.stack([make(u) for u in unique])), index


def _params(config: LearnerConfig) -> tuple[int, tuple, tuple]:
    if isinstance(config, PooledConfig):
        c = config
        return _kernel.POOLED, (0.0, 1.0, 0.0, 0.0, c.fallback_after, False), (
            c.kappa_state, c.rho, c.z, c.threshold, c.state_level, c.forget_on_change)  # + the blocks layout
    c = config
    return _kernel.Q_LEARNING, (c.gamma, c.alpha, c.alpha_power, c.lam, c.fallback_after, c.share_labels), (
        1.0, 1.0, 0.0, 1.0, False, False, -1, -1, 0)


def _world(runs: Sequence[RunSpec]) -> tuple[_kernel.World, list, int]:
    phases = [r.phase_list() for r in runs]
    P = max(len(p) for p in phases)
    models = [m for p in phases for _, m in p]
    cdf_fnc, model_index = _stack_unique(models, lambda m: cumulative(m.T_fnc))
    cdf_ac, _ = _stack_unique(models, lambda m: cumulative(m.T_ac))
    cdf_step, _ = _stack_unique(models, step_cdf)
    start = np.full((len(runs), P), np.iinfo(np.int64).max, dtype=np.int64)
    phase_model = np.zeros((len(runs), P), dtype=np.int64)
    phase_optimal = np.zeros((len(runs), P), dtype=np.int64)
    i = 0
    for r, p in enumerate(phases):
        for j, (first, _) in enumerate(p):
            start[r, j] = first
            phase_model[r, j] = model_index[i]
            phase_optimal[r, j] = i
            i += 1
        phase_model[r, len(p):] = phase_model[r, len(p) - 1]
        phase_optimal[r, len(p):] = phase_optimal[r, len(p) - 1]
    activity = runs[0].model.activity
    world = _kernel.World(cdf_fnc, cdf_ac, cdf_step, UserModel.reward_table(activity.n_steps),
                          activity.encode(*activity.start), start, phase_model, phase_optimal)
    return world, phases, P


def _cells(runs: Sequence[RunSpec], config: LearnerConfig, P: int, n_steps: int, n_behaviors: int):
    """The stacked cells of every run's phases (:func:`_by_pair`) and which one each uses."""
    if not isinstance(config, PooledConfig):
        # Not read by Q-learning; shaped so that it has the pooled learner's array type
        # (strided, see _by_pair): Numba compiles the kernel once for both learners.
        return _by_pair(np.zeros((1, 2, 2, 2), dtype=np.int64)), np.zeros((len(runs), P), dtype=np.int64)
    if "given" not in config.levels:
        return _by_pair(level_cells(config, n_steps, n_behaviors)[None]), np.zeros((len(runs), P), dtype=np.int64)
    tables, index = [], np.zeros((len(runs), P), dtype=np.int64)
    for r, run in enumerate(runs):
        if not run.groups:
            raise ValueError("the 'given' level needs each run's groups")
        for p in range(P):
            tables.append(level_cells(config, n_steps, n_behaviors, run.groups[min(p, len(run.groups) - 1)]))
            index[r, p] = len(tables) - 1
    return _by_pair(np.stack(tables)), index


def _by_pair(cells: np.ndarray) -> np.ndarray:
    """``cells`` (``(tables, levels, S, A)``) indexed as before, with each (state, action)'s cells
    of every level side by side in memory: a prediction reads them all."""
    return np.ascontiguousarray(cells.transpose(0, 2, 3, 1)).transpose(0, 3, 1, 2)


def train_batch(
    runs: Sequence[RunSpec],
    n_episodes: int,
    config: LearnerConfig | None = None,
    max_episode_steps: int = 10_000,
    progress: Callable[[int], None] | None = None,
    snapshots: Sequence[int] = (),
) -> BatchResult:
    """Train every run for ``n_episodes`` episodes (see the module docstring).

    All runs must share one activity's state and action spaces and one learner
    (``config``: :class:`QLearningConfig` or :class:`PooledConfig`). ``progress(n)``
    is called with the number of episodes finished since its last call. The greedy
    policy of every run is kept after each number of episodes in ``snapshots``
    and at the end (:attr:`BatchResult.greedy_at`).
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
    R, S, A = len(runs), activity.n_states, activity.n_actions
    kind, qp, pp = _params(config)
    world, phases, P = _world(runs)

    cand_specs = [r.candidates for r in runs]
    rank_pos, spec_of = _stack_unique(cand_specs, lambda c: c.rank_position.astype(np.int64))
    available, _ = _stack_unique(cand_specs, lambda c: c.available.astype(np.bool_))
    initial, _ = _stack_unique(cand_specs, lambda c: np.int64(c.initial_depth))
    cands = _kernel.Cands(rank_pos, available, initial, spec_of)
    cells, cells_of = _cells(runs, config, P, activity.n_steps, activity.n_behaviors)
    pooled = kind == _kernel.POOLED
    C = n_cells(cells) if pooled else 1
    layout = block_layout(config, cells[0]) if pooled else (-1, -1)
    if pooled:
        pp = (*pp, *layout, activity.n_steps)
    L = n_scores(config) if pooled else 1
    lr = _kernel.Learned(
        q=np.full((R, S, A) if not pooled else (R, 1, 1), 0.0 if pooled else config.q_init),
        counts=np.zeros((R, S, A), dtype=np.int64), helped=np.zeros((R, S, A), dtype=np.int64),
        visits=np.zeros((R, S), dtype=np.int64), depth=np.stack([c.start_depth for c in cand_specs]),
        keys=np.stack([np.random.default_rng(r.agent_seed).random((S, A)) for r in runs]),
        label_helped=np.zeros((R, N_LABELS), dtype=np.int64), open_lab=np.zeros((R, S), dtype=np.bool_),
        succ=np.zeros((R, C)), fail=np.zeros((R, C)), cusum=np.zeros((R, C, evidence.TEST_COLUMNS)),
        score=np.zeros((R, L)),
        remap=np.stack([blocks.initial_remap(C, layout[1], activity.n_steps * N_FUNCTIONING)] * R), cells=cells,
        cells_of=cells_of,
    )
    rngs = [np.random.default_rng(r.env_seed) for r in runs]
    stream = _kernel.Stream(
        ubuf=np.stack([g.random(UNIFORM_BLOCK) for g in rngs]), upos=np.ones(R, dtype=np.int64),  # the first reset's uniform
        uend=np.full(R, UNIFORM_BLOCK, dtype=np.int64), state=np.full(R, world.start, dtype=np.int64),
        episode=np.zeros(R, dtype=np.int64), t_in=np.zeros(R, dtype=np.int64), ep_ret=np.zeros(R),
        ep_bad=np.zeros(R, dtype=np.int64),
    )
    optima = [r.optima() for r in runs]
    track = all(o is not None for o in optima)
    if track:
        flat = [o for opt, p in zip(optima, phases) for o in opt[: len(p)]]
        optimal = np.stack([np.asarray(a, dtype=np.bool_) for a, _ in flat])
        reach = np.stack([np.asarray(b, dtype=np.bool_) for _, b in flat])
    else:
        optimal, reach = np.zeros((0, S, A), dtype=np.bool_), np.zeros((0, S), dtype=np.bool_)
    out = _kernel.Outputs(
        steps=np.zeros((R, n_episodes), dtype=np.int64), returns=np.zeros((R, n_episodes)),
        bad=np.zeros((R, n_episodes), dtype=np.int64), term=np.zeros((R, n_episodes), dtype=np.bool_),
        greedy_ok=np.zeros((R, n_episodes), dtype=np.bool_), optimal=optimal, reach=reach,
    )

    greedy_at, reported = {}, 0
    for target in sorted({int(t) for t in snapshots if 0 < t < n_episodes} | {n_episodes}):
        while True:
            _kernel.run_kernel(target, max_episode_steps, kind, qp, pp, world, cands, lr, stream, out)
            done = int(stream.episode.sum())
            if progress is not None and done > reported:
                progress(done - reported)
                reported = done
            pending = np.flatnonzero(stream.episode < target)
            if not pending.size:
                break
            for r in pending:  # continue each run's stream where its block ran low
                tail = stream.ubuf[r, stream.upos[r] : stream.uend[r]].copy()
                stream.ubuf[r, : len(tail)] = tail
                stream.ubuf[r, len(tail) :] = rngs[r].random(UNIFORM_BLOCK - len(tail))
                stream.upos[r], stream.uend[r] = 0, UNIFORM_BLOCK
        greedy_at[target] = _greedy_policies(kind, qp, pp, world, cands, lr, stream)
    return BatchResult(out.steps, out.returns, out.bad, out.term, out.greedy_ok if track else None, greedy_at, lr)


def _greedy_policies(kind, qp, pp, world, cands, lr, stream) -> np.ndarray:
    """Every run's greedy action in every state now, by the plain agents' rules."""
    R, S, _ = lr.counts.shape
    policy = np.empty((R, S), dtype=np.int64)
    _kernel.greedy_policies(kind, bool(qp[5]), pp[0], pp[4], world, cands, lr, stream, policy)
    return policy
