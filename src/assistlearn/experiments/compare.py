"""Learners compared over a population of users (``assistlearn compare-learners``).

Every learner learns every user of the population (by default the bundled one,
10 users of each kind) at each compliance, ``n_runs`` times, with the candidate
behaviors of one proposer (LfD+RL only). The runs are paired: the same (user,
compliance, run) has the same environment and agent seeds for every learner.
Beside the chosen learners always runs the information limit (:data:`LIMIT_METHOD`).
:func:`run_compare` returns one record per (learner, compliance, user)
(:class:`~.records.PersonalizationRecord`) and their summaries per kind of user
(:class:`~.compare_report.KindSummary`); :func:`write_compare` writes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from .._files import recorded_path, write_json
from .._outputs import COMPARE_RESULTS, staged_outputs
from .._text import plural
from ..activities import Activity
from ..agents.candidates import BehaviorProposer
from ..agents.learners import LEARNER_NAMES, learner_config
from ..errors import UsageError
from ..users import bundled_population
from .cases import SolvedCase, UserCase
from .compare_report import KindSummary, summarize_kinds
from .convergence import ConvergenceCriterion
from .ideal import IDEAL_LEGEND, IdealRecord, ideal_search, ideal_tables
from .methods import LIMIT, LIMIT_METHOD
from .personalization import PersonalizationConfig, experiment_cases, run_learners
from .progress import Progress, Silent
from .records import GREEDY_EPISODES, PersonalizationRecord
from .warmup import compile_learners

FILES = {"results": COMPARE_RESULTS, "figure": "compare.png", "page": "compare.html"}
"""The files of a comparison, by name, within its output folder."""

@dataclass(frozen=True)
class CompareConfig:
    """Settings of ``assistlearn compare-learners``."""

    users: tuple[str | Path, ...] = ()
    """Bundled profile names or profile files; empty: the bundled population."""
    learners: tuple[str, ...] = ("paper", "shared", "pooled")
    """Learners compared (names of :func:`~assistlearn.agents.learners.learner_config`); the limit is added."""
    compliances: tuple[float, ...] = (1.0, 0.9)
    n_runs: int = 5
    """Runs per (learner, user, compliance)."""
    n_episodes: int = 200
    seed: int = 0
    """Root seed; every run's seeds derive from it (the same for every learner)."""
    criterion: ConvergenceCriterion = field(default_factory=ConvergenceCriterion)
    max_episode_steps: int = 10_000
    ideal: bool = False
    """Run the idealised searcher beside the learners (:mod:`.ideal`)."""

    def __post_init__(self) -> None:
        if not self.learners:
            raise UsageError("no learner to compare")
        for name in self.learners:
            if name not in (*LEARNER_NAMES, LIMIT):
                raise UsageError(f"unknown learner {name!r} (choose from {', '.join(LEARNER_NAMES)})")

    @property
    def all_learners(self) -> tuple[str, ...]:
        """The chosen learners, then the limit (once)."""
        return tuple(dict.fromkeys((*self.learners, LIMIT)))

    def personalization(self) -> PersonalizationConfig:
        """The same settings as the personalization experiment's (its ``learner`` is unused)."""
        users = self.users or tuple(sorted(bundled_population().glob("*.yaml")))
        return PersonalizationConfig(
            users=tuple(users), compliances=self.compliances, n_runs=self.n_runs, n_episodes=self.n_episodes,
            seed=self.seed, criterion=self.criterion, max_episode_steps=self.max_episode_steps,
        )

    def to_dict(self) -> dict[str, Any]:
        p = self.personalization()
        return {
            "users": [str(u) for u in p.users], "learners": list(self.all_learners),
            "compliances": list(self.compliances), "n_runs": self.n_runs, "n_episodes": self.n_episodes,
            "seed": self.seed, "criterion": {"window": self.criterion.window, "z": self.criterion.z,
                                             "floor": self.criterion.floor},
            "max_episode_steps": self.max_episode_steps, "greedy_episodes": list(GREEDY_EPISODES),
            "gamma_of_the_optimum": p.gamma, "ideal": self.ideal,
        }


@dataclass
class CompareResult:
    """One record per (learner, compliance, user), and their summaries per kind of user."""

    records: list[PersonalizationRecord]
    summaries: list[KindSummary]
    config: dict[str, Any]
    ideal: list[IdealRecord] = field(default_factory=list)
    """The idealised searcher's records (``ideal``), one per (user, compliance)."""

    def to_dict(self) -> dict[str, Any]:
        """As ``compare.json`` holds it."""
        out = {"limit_method": LIMIT_METHOD, "config": self.config,
               "summaries": [s.to_dict() for s in self.summaries], "records": [r.to_dict() for r in self.records]}
        if self.config.get("ideal"):
            out["ideal"] = [r.to_dict() for r in self.ideal]
        return out


def total_episodes(config: CompareConfig) -> int:
    """Episodes :func:`run_compare` learns in all (for a progress bar)."""
    p = config.personalization()
    return len(config.all_learners) * len(p.users) * len(p.compliances) * p.n_runs * p.n_episodes


def run_compare(activity: Activity, proposer: BehaviorProposer, method: str, config: CompareConfig | None = None,
                progress: Callable[[int], None] | None = None, cases: Sequence[UserCase] | None = None) -> CompareResult:
    """Run every learner of ``config`` on every user and compliance with ``proposer``'s candidates.

    ``method`` names the candidates in the records (``lfd_rl`` for a CART,
    ``oracle_rl`` for the activity's ground truth). ``progress(n)`` is called
    with the episodes finished since its last call; ``cases``, the users already read
    (:func:`~.personalization.experiment_cases`).
    """
    config = config or CompareConfig()
    learners = {name: learner_config(name) for name in config.all_learners}
    ideal: list[IdealRecord] = []
    episodes = tuple(e for e in GREEDY_EPISODES if e <= config.n_episodes)

    def searched(solved: SolvedCase) -> None:
        ideal.append(ideal_search(solved, config.n_runs, config.seed, episodes, config.max_episode_steps))

    results = run_learners(activity, {method: proposer}, learners, config.personalization(), None, progress,
                           on_solved=searched if config.ideal else None, cases=cases)
    records = [r for result in results.values() for r in result.records]
    ideal.sort(key=lambda r: (-r.compliance, r.user))
    return CompareResult(records, summarize_kinds(records, config.criterion.window), {**config.to_dict(), "method": method,
                                                              "proposer": proposer.name}, ideal)


def compare_learners(activity: Activity, proposer: BehaviorProposer, method: str, config: CompareConfig,
                     out: str | Path, progress: Progress | None = None) -> tuple[CompareResult, dict[str, Path]]:
    """:func:`run_compare`, then :func:`write_compare` into ``out``: all its files at once or none
    (:func:`~assistlearn._outputs.staged_outputs`); the paths of ``compare.json`` relative to ``out``.

    A run too big for memory is refused before ``out`` is touched
    (:meth:`~.personalization.PersonalizationConfig.check_memory`); another run writing ``out``, and a
    file of the user's at one of its outputs' names (:data:`FILES`), are refused at once, before the
    learners compile.
    """
    out, progress = Path(out), progress or Silent()
    config.personalization().check_memory(len(config.all_learners), "this comparison", activity)
    cases = experiment_cases(activity, config.personalization())  # a bad user's file is told before compiling
    with staged_outputs(out, "compare", FILES.values()) as work:
        compile_learners(activity, progress)
        progress.stage(f"{', '.join(config.all_learners)} on {plural(len(config.personalization().users), 'user')}",
                       total_episodes(config))
        result = run_compare(activity, proposer, method, config, progress.advance, cases)
        result.config["users"] = [recorded_path(u, out) for u in result.config["users"]]
        files = write_compare(result, work)
    return result, {name: out / path.relative_to(work) for name, path in files.items()}


def write_compare(result: CompareResult, out: str | Path) -> dict[str, Path]:
    """Write ``compare.json``, the figure and the page ``compare.html`` into ``out``; return their paths."""
    from .compare_report import plot_compare, render_compare_html  # matplotlib only now

    out = Path(out)
    files = {"results": write_json(out / FILES["results"], result.to_dict())}
    files["figure"] = plot_compare(result.summaries, out / FILES["figure"])
    meta = {
        "learners": ", ".join(result.config["learners"]),
        "candidates": f"{result.config['method']} (proposer {result.config['proposer']})",
        "users": len(result.config["users"]),
        "runs x episodes": f"{result.config['n_runs']} x {result.config['n_episodes']}",
        "seed": result.config["seed"],
        "limit": LIMIT_METHOD,
    }
    extra = ideal_tables(result.ideal, result.summaries) if result.ideal else []
    files["page"] = render_compare_html(result.summaries, files["figure"], out / FILES["page"], meta, extra,
                                        IDEAL_LEGEND)
    return files
