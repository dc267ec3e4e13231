"""Our default learner: pooled Bayesian evidence of what helps this user.

People differ in *how* a behavior helps them (which speech and movement labels),
and the difference may follow their functioning state, the step of the
activity, the behavior, all of these, or none; and it changes as the disease
progresses. The learner does not assume one of these: it keeps evidence of
P(helped | state, labeled behavior) at every grouping at once (including one
learned for this user: a product of step and functioning-state blocks,
:mod:`.blocks`), weighs each grouping by how well it has predicted this user
(Bayesian model averaging with forgetting), lets a state's own evidence take
over as it accumulates, and
forgets a group's evidence when a change test says the user changed there
(the rules are :mod:`.evidence`). It keeps the LfD machinery unchanged: the
proposer's ranking, the candidate sets and their fallback (:mod:`.candidates`).

Why a one-turn target, not Q values: in the user model (and in the paper's
reward) a labeled behavior's effect is a mixture of "the user is helped" and the
state's own unhelped outcome, so the behavior most likely to help is also the
one with the largest return; estimating that probability directly needs no
bootstrapped values and pools across states, which values do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..states import N_ACTIVITY, N_FUNCTIONING, N_LABELS
from . import blocks, evidence, rules
from .base import TabularAgent
from .candidates import CandidateSpec

LEVELS = ("all", "functioning", "step", "behavior", "step_functioning", "blocks")
"""The groupings of states whose evidence about a label is pooled (plus the state's own);
``blocks`` is learned per user (:mod:`.blocks`)."""


@dataclass(frozen=True)
class PooledConfig:
    """Parameters of the pooled learner, set from first principles (docs/personalization.md)."""

    levels: tuple[str, ...] = LEVELS
    """Groupings pooled, first is the base (``all``, or ``given``: a partition of the states supplied per run)."""
    state_level: bool = True
    """Let each state's own evidence update the pooled estimate."""
    kappa_state: float = 2.0
    """Smallest weight (in tries) of the pooled estimate in a state's estimate (also 4x and 16x are weighed)."""
    rho: float = 0.995
    """Forgetting of the groupings' predictive scores per try: a memory of about 200 tries (15
    episodes), long enough to tell groupings apart at 90% compliance; changes of the user are
    the CUSUM's job, not this one's."""
    z: float = 1.0
    """Optimism: a candidate's index is its estimate's upper confidence bound at ``z sqrt(2 ln(1 + visits))``
    deviations (:func:`.evidence.optimism`; UCB's rate of exploration for ``z = 1``)."""
    threshold: float = math.log(1e5)
    """CUSUM threshold: a run of outcomes 10^5 times likelier under a fresh start (learned on the run) than under what was known.

    A false alarm (forgetting a user who did not change) comes at most once in ``e**threshold``
    tries of a cell (Lorden's bound on the CUSUM's run length); the busiest cell, a label over all
    states, is tried about 25 times an episode, so 10^5 is one false alarm in some 4000 episodes.
    (Session 6's 1000, one in 40 episodes, made a 90% compliant user lose what it had learned,
    at random, several times a study.) A real change still shows within a few tries: a label
    that helped 40 times running and now fails crosses it at the fifth failure."""
    fallback_after: int = 2
    """Admit the next proposed behavior once the candidates were tried this often each (on average) and none helped."""
    forget_on_change: bool = False
    """Forget everything when the user's phase changes (only a learner told the change points: the information limit)."""

    def __post_init__(self) -> None:
        unknown = set(self.levels) - set(LEVELS) - {"given"}
        if not self.levels or unknown or self.levels[0] not in ("all", "given"):
            raise ValueError(f"levels must start with 'all' or 'given' and be among {LEVELS}, got {self.levels}")
        if "blocks" in self.levels and ("step_functioning" not in self.levels or "given" in self.levels):
            raise ValueError(f"level 'blocks' is learned from 'step_functioning' and excludes 'given', got {self.levels}")
        for name in ("kappa_state", "z", "threshold"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value}")
        if not 0 < self.rho <= 1:
            raise ValueError(f"rho must be in (0, 1], got {self.rho}")
        if self.fallback_after < 1:
            raise ValueError(f"fallback_after must be >= 1, got {self.fallback_after}")


def level_cells(config: PooledConfig, n_steps: int, n_behaviors: int, groups: np.ndarray | None = None) -> np.ndarray:
    """``cells[level, s, a]``: the evidence cell of each (state, action) at each level, numbered apart.

    ``groups`` (``(n_states,)`` ints) is the partition of level ``given``.
    """
    S = n_steps * N_FUNCTIONING * N_ACTIVITY
    A = n_behaviors * N_LABELS
    s = np.arange(S)[:, None]
    a = np.arange(A)[None, :]
    k, f = s // (N_FUNCTIONING * N_ACTIVITY), (s // N_ACTIVITY) % N_FUNCTIONING
    label, behavior = a % N_LABELS, a // N_LABELS
    if "given" in config.levels and groups is None:
        raise ValueError("level 'given' needs the partition of the states (groups)")
    keyed = {
        "all": (np.zeros_like(s), 1),
        "functioning": (f, N_FUNCTIONING),
        "step": (k, n_steps),
        "behavior": (behavior, n_behaviors),
        "step_functioning": (k * N_FUNCTIONING + f, n_steps * N_FUNCTIONING),
        "blocks": (k * N_FUNCTIONING + f, n_steps * N_FUNCTIONING),  # pointed at its blocks by remap
    }
    if groups is not None:
        groups = np.asarray(groups, dtype=np.int64)
        keyed["given"] = (groups[:, None], int(groups.max()) + 1)
    tables, offset = [], 0
    for name in config.levels:
        key, n = keyed[name]
        tables.append(offset + np.broadcast_to(key * N_LABELS + label, (S, A)))
        offset += n * N_LABELS
    if config.state_level:
        tables.append(offset + s * A + a)
    return np.ascontiguousarray(np.stack(tables), dtype=np.int64)


def block_layout(config: PooledConfig, cells: np.ndarray) -> tuple[int, int]:
    """First cells of the ``step_functioning`` and ``blocks`` levels (-1, -1 without ``blocks``)."""
    if "blocks" not in config.levels:
        return -1, -1
    return (int(cells[config.levels.index("step_functioning")].min()), int(cells[config.levels.index("blocks")].min()))


def n_scores(config: PooledConfig) -> int:
    """Scores kept: one per group level, and one per trust in a state's own evidence."""
    return len(config.levels) + (evidence.N_TRUST if config.state_level else 0)


def n_cells(cells: np.ndarray) -> int:
    return int(cells.max()) + 1


class PooledLearner(TabularAgent):
    """The pooled learner over a candidate set of labeled behaviors (see the module docstring).

    ``groups`` is the partition of the states for a config whose levels include
    ``given`` (the information limit is told the user's structure this way).
    """

    FORMAT = "assistlearn.pooled_policy/1"
    CONFIG = PooledConfig
    LEARNED = ("succ", "fail", "cusum", "score", "remap", "cells")

    def __init__(
        self, candidates: CandidateSpec, config: PooledConfig | None = None, seed: int | None = None,
        groups: np.ndarray | None = None,
    ) -> None:
        super().__init__(candidates, config, seed)
        self._use_cells(level_cells(self.config, self._n_steps, candidates.n_behaviors, groups))
        C = n_cells(self.cells)
        self.succ = np.zeros(C)
        self.fail = np.zeros(C)
        self.cusum = np.zeros((C, evidence.TEST_COLUMNS))
        self.score = np.zeros(n_scores(self.config))

    @property
    def _n_steps(self) -> int:
        return self.n_states // (N_FUNCTIONING * N_ACTIVITY)

    def _use_cells(self, cells: np.ndarray) -> None:
        # The cells, where the blocks level lies in them, and its initial remap (one block).
        self.cells = cells
        self._layout = block_layout(self.config, cells)
        self.remap = blocks.initial_remap(n_cells(cells), self._layout[1], self._n_steps * N_FUNCTIONING)

    def _derived(self) -> set[str]:
        # The cells follow from the config, unless they hold a given partition of the states.
        return super()._derived() | ({"cells"} if "given" not in self.config.levels else set())

    def _choose(self, state: int, cand: np.ndarray) -> int:
        c = self.config
        return evidence.choose(self.cells, self.remap, self.succ, self.fail, self.score, state, cand, self.keys[state],
                               c.kappa_state, c.state_level, evidence.optimism(c.z, self.visits[state]), False)

    def _learn(self, state: int, action: int, reward: float, next_state: int, terminated: bool) -> None:
        c = self.config
        rules.record(self.counts, self.helped, self.visits, self.label_helped, state, action, reward)
        proposed = rules.proposed(self.spec.rank_position[state], self.spec.initial_depth, action)
        evidence.update(self.cells, self.remap, self.succ, self.fail, self.cusum, self.score, state, action, reward >= 0,
                        proposed, c.kappa_state, c.state_level, c.rho, c.threshold)
        if blocks.due(self.succ, self.fail, self._layout[0], state, reward >= 0, proposed, terminated):  # learn the groupings again (:mod:`.blocks`)
            blocks.relearn(self.remap, self.succ, self.fail, self.cusum, *self._layout, self._n_steps)

    def helped_probability(self, state: int, action: int) -> float:
        """The learner's estimate that ``action`` keeps the user out of an undesirable state in ``state``."""
        c = self.config
        return float(evidence.predict(self.cells, self.remap, self.succ, self.fail, self.score, state, action,
                                      c.kappa_state, c.state_level)[0])

    def greedy_policy(self) -> np.ndarray:
        c = self.config
        cand = self.candidate_mask(np.arange(self.n_states))
        return evidence.greedy_table(self.cells, self.remap, self.succ, self.fail, self.score, cand, self.keys,
                                     c.kappa_state, c.state_level)

    def forget(self) -> None:
        """Forget the evidence (the user changed, and the learner was told)."""
        evidence.forget(self.succ, self.fail, self.cusum, self.score)

    @classmethod
    def _from_arrays(cls, arrays: dict, meta: dict) -> PooledLearner:
        config = PooledConfig(**{**meta["config"], "levels": tuple(meta["config"]["levels"])})
        spec = CandidateSpec(arrays["rank_position"], arrays["available"].astype(bool), int(meta["initial_depth"]))
        agent = cls.__new__(cls)
        TabularAgent.__init__(agent, spec, config, meta["seed"])  # the partition of 'given' is in the file's cells
        agent._take(arrays, cls._COMMON)
        cells = arrays["cells"] if "cells" in arrays else level_cells(config, agent._n_steps, spec.n_behaviors)
        cells = cells.astype(np.int64)
        levels = len(config.levels) + config.state_level
        if cells.ndim != 3 or cells.shape != (levels, *agent.counts.shape) or cells.min() < 0:
            raise ValueError("cells")
        agent._use_cells(cells)
        C = n_cells(cells)
        test = arrays["cusum"]
        if test.ndim == 1:  # saved before the change test kept its run: the run starts empty
            arrays = {**arrays, "cusum": np.column_stack([test, np.zeros((len(test), evidence.TEST_COLUMNS - 1))])}
        for name, shape in (("succ", (C,)), ("fail", (C,)), ("cusum", (C, evidence.TEST_COLUMNS)),
                            ("score", (n_scores(config),))):
            if arrays[name].shape != shape or not np.isfinite(arrays[name]).all():
                raise ValueError(name)
            if name != "score" and arrays[name].min() < 0:  # counts and the statistic are never negative
                raise ValueError(name)
            setattr(agent, name, arrays[name].astype(np.float64))
        if "remap" in arrays:  # a policy saved before the blocks level has none: the identity
            remap = arrays["remap"]
            if remap.shape != agent.remap.shape or remap.min() < 0 or remap.max() >= n_cells(cells):
                raise ValueError("remap")
            agent.remap = remap.astype(np.int64)
        agent.episodes = int(meta["episodes"])
        return agent
