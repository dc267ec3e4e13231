"""The paper's personalization experiment: LfD+RL against RL-only (Figures 8 and 9).

For each user profile and compliance, each method learns ``n_runs`` times from
scratch for ``n_episodes`` episodes. Runs of different methods (and, in
:func:`run_learners`, of different learners) with the same (user, compliance,
run) share their environment seed, so they meet the same user randomness
(paired comparison). A drifting user changes during the runs; every phase has its
own exact optimum. The experiment returns records
(:class:`~.records.PersonalizationRecord`) and curves; figures and tables read
only those.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .._budget import check_memory
from ..activities import Activity
from ..agents.batched import train_batch
from ..agents.candidates import BehaviorProposer, CandidateSpec
from ..agents.learners import LearnerConfig, learner_name
from ..agents.pooled import PooledConfig
from ..agents.qlearning import QLearningConfig
from ..users import load_profile
from ..users.mdp import check_table_memory
from .cases import SolvedCase, TablePool, UserCase, build_cases, chunks, phase_budget, solve_case
from .convergence import ConvergenceCriterion
from .paper import PAPER_USERS
from .records import GREEDY_EPISODES, Curve, CurveKey, PersonalizationRecord, curves_to_dict, measure, policy_convergence
from .summary import speedups, summarize

__all__ = [
    "PAPER_USERS", "PersonalizationConfig", "PersonalizationResult", "policy_convergence",
    "run_learners", "run_personalization", "run_seeds", "speedups", "summarize",
]


@dataclass(frozen=True)
class PersonalizationConfig:
    """Settings of the personalization experiment (paper values by default)."""

    users: tuple[str | Path, ...] = PAPER_USERS
    """Bundled profile names or profile files."""
    compliances: tuple[float, ...] = (1.0, 0.9)
    """The paper's two cases: the user always complies, or 90% of the time."""
    n_runs: int = 5
    """Independent learning runs per (method, user, compliance); the paper uses 5."""
    n_episodes: int = 500
    """Episodes per run (an episode is one whole tea-making)."""
    seed: int = 0
    """Root seed; every run's seeds derive from it."""
    learner: LearnerConfig = field(default_factory=QLearningConfig)
    """The learner (:class:`QLearningConfig`: the paper's Q-learning with UCB; or a
    :class:`~assistlearn.agents.pooled.PooledConfig`)."""
    gamma: float = 0.8
    """Discount of the exact optimum every learner is measured against (the paper's)."""
    criterion: ConvergenceCriterion = field(default_factory=ConvergenceCriterion)
    """The convergence criterion."""
    max_episode_steps: int = 10_000
    """Safety limit of one episode."""

    def __post_init__(self) -> None:
        if self.n_runs < 1:
            raise ValueError(f"n_runs must be >= 1, got {self.n_runs}")
        if self.n_episodes < self.criterion.window:
            raise ValueError(f"n_episodes must be >= {self.criterion.window} (one convergence window), got {self.n_episodes}")
        if len(set(self.compliances)) != len(self.compliances):
            raise ValueError(f"each compliance once, got {self.compliances}")
        for c in self.compliances:
            if not 0 < c <= 1:
                raise ValueError(f"compliance must be in (0, 1], got {c}")

    def check_memory(self, series: int, what: str, activity: Activity) -> None:
        """Refuse ``what`` ("this study") of ``series`` learners-and-methods over these users,
        compliances, runs and episodes if its per-episode records (about four float64 per
        episode of every run) cannot fit in memory, or ``activity``'s dense tables (those of
        :func:`~.cases.phase_budget` phases at once, at least one) cannot
        (:func:`~assistlearn._budget.check_memory`)."""
        runs = series * len(self.users) * len(self.compliances) * self.n_runs
        check_memory(runs * self.n_episodes * 4 * 8,
                     f"{what} needs about {{need}} for its per-episode records ({self.n_runs} runs x "
                     f"{self.n_episodes} episodes)", "use fewer --episodes or --runs")
        check_table_memory(activity, phase_budget(activity), f"{what}: the exact tables")


@dataclass
class PersonalizationResult:
    """Records (one per method, compliance, user) and mean curves per episode."""

    records: list[PersonalizationRecord]
    curves: dict[CurveKey, Curve]
    config: dict

    def to_dict(self) -> dict:
        """As ``results.json`` holds it (the records by their ``to_dict``, the curves by
        :func:`~.records.curves_to_dict`)."""
        return {"config": self.config, "records": [r.to_dict() for r in self.records],
                "curves": curves_to_dict(self.curves)}


def run_seeds(seed: int, user_index: int, compliance_index: int, run: int) -> tuple[int, int]:
    """(env seed, agent seed) of one run; the same for every method (paired runs)."""
    state = np.random.SeedSequence(seed, spawn_key=(user_index, compliance_index, run)).generate_state(2)
    return int(state[0]), int(state[1])


def run_personalization(
    activity: Activity,
    methods: Mapping[str, BehaviorProposer | None],
    config: PersonalizationConfig | None = None,
    available: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
    optima_cache: dict | None = None,
) -> PersonalizationResult:
    """Run the experiment with ``config.learner``.

    Parameters
    ----------
    activity
        The activity (tea-making in the paper).
    methods
        Method name -> behavior proposer; ``None`` means RL-only (every labeled
        behavior is a candidate). The study uses ``{"lfd_rl": <CART>, "rl_only": None}``.
    available
        ``(n_actions,)`` bool: labeled behaviors that have a demonstration. Both
        the learners and the optimum are restricted to them.
    progress
        Called with the number of episodes finished since its last call.
    optima_cache
        A dict to keep the exact optima in across calls; keyed by user,
        compliance, phase, gamma and the available labeled behaviors.
    """
    config = config or PersonalizationConfig()
    name = learner_name(config.learner)
    return run_learners(activity, methods, {name: config.learner}, config, available, progress, optima_cache)[name]


def experiment_cases(activity: Activity, config: PersonalizationConfig) -> list[UserCase]:
    """The experiment's users read and fitted to ``activity`` (:func:`~.cases.build_cases`): a user's
    file that cannot serve is told here, so a command reads them before it compiles its learners."""
    return build_cases(activity, [load_profile(u) for u in config.users], config.compliances, config.n_episodes)


def run_learners(
    activity: Activity,
    methods: Mapping[str, BehaviorProposer | None],
    learners: Mapping[str, LearnerConfig],
    config: PersonalizationConfig,
    available: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
    optima_cache: dict | None = None,
    on_solved: Callable[[SolvedCase], None] | None = None,
    cases: Sequence[UserCase] | None = None,
) -> dict[str, PersonalizationResult]:
    """:func:`run_personalization` for each of ``learners`` (name -> config) on the same paired runs.

    ``on_solved`` is called with each case once its tables, optima and preference
    groups are built (the idealised searcher of ``compare-learners --ideal``).
    ``cases`` are :func:`experiment_cases`, when the caller read the users already.

    ``config.learner`` is not used. The users are met a few at a time
    (:func:`~.cases.chunks`): each phase's tables are built once, solved, shared by
    every learner, and dropped once the learners' greedy policies are measured.
    """
    specs = {
        m: CandidateSpec.all_actions(activity, available) if p is None else CandidateSpec.from_proposer(activity, p, available)
        for m, p in methods.items()
    }
    mask = np.broadcast_to(next(iter(specs.values())).available, (activity.n_states, activity.n_actions))
    with_groups = on_solved is not None or any(isinstance(c, PooledConfig) and "given" in c.levels for c in learners.values())
    cases = experiment_cases(activity, config) if cases is None else cases
    found: dict[str, dict[_Cell, PersonalizationRecord]] = {name: {} for name in learners}
    curves: dict[str, dict[_Cell, Curve]] = {name: {} for name in learners}
    pool = TablePool()
    for chunk in chunks(cases):
        solved = [solve_case(case, config.gamma, mask, optima_cache, with_groups, pool, config.max_episode_steps)
                  for case in chunk]
        for name, learner in learners.items():
            _train(solved, specs, name, learner, config, progress, found[name], curves[name])
        if on_solved is not None:
            for s in solved:
                on_solved(s)
        pool.release(solved)
    cells = sorted(found[next(iter(learners))], key=lambda c: (list(specs).index(c.method), c.compliance, c.user))
    out = {}
    for name, learner in learners.items():
        cfg = asdict(replace(config, learner=learner))
        cfg["users"] = [str(u) for u in config.users]  # files as their paths
        cfg["learner_name"] = name
        cfg["methods"] = {m: (None if p is None else p.name) for m, p in methods.items()}
        out[name] = PersonalizationResult(
            [found[name][c] for c in cells],
            {CurveKey(c.method, config.compliances[c.compliance], found[name][c].user): curves[name][c] for c in cells},
            cfg,
        )
    return out


@dataclass(frozen=True)
class _Cell:
    """The runs of one method on one user at one compliance (indices into the experiment's lists)."""

    method: str
    user: int
    compliance: int


def _train(solved: list[SolvedCase], specs: Mapping[str, CandidateSpec], name: str, learner: LearnerConfig,
           config: PersonalizationConfig, progress: Callable[[int], None] | None, records: dict, curves: dict) -> None:
    """Train ``learner`` on every run of the ``solved`` cases; add their records and mean curves."""
    runs, rows, of = [], defaultdict(list), {}
    for s in solved:
        for method, spec in specs.items():
            cell = _Cell(method, s.case.user_index, s.case.compliance_index)
            of[cell] = s
            for run in range(config.n_runs):
                rows[cell].append(len(runs))
                runs.append(s.run_spec(spec, *run_seeds(config.seed, cell.user, cell.compliance, run)))
    batch = train_batch(runs, config.n_episodes, learner, config.max_episode_steps, progress, GREEDY_EPISODES)
    for cell, index in rows.items():
        index = np.array(index)
        records[cell] = measure(cell.method, name, of[cell], batch, index, config.criterion, config.max_episode_steps)
        curves[cell] = Curve(batch.returns[index].mean(axis=0).round(6).tolist(),
                             batch.steps[index].mean(axis=0).round(3).tolist())
