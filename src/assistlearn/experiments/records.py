"""What a personalization experiment reports about one learner, method, user and compliance.

:func:`measure` turns the learning runs of one cell (a learner with one method's
candidates, for one user at one compliance) into a :class:`PersonalizationRecord`;
its :meth:`~PersonalizationRecord.to_dict` is the record of ``results.json`` and
``compare.json``, whose keys are an interface (other programs read them), and
:meth:`~PersonalizationRecord.from_dict` reads one back. Within assistlearn the
records are handed around typed; only the files hold dicts.

For a user who drifts, the convergence criterion's fields (``convergence_episode``,
``optimal_return`` and the rest) are those of the user's first phase: the
criterion on the episodes of that phase against its optimum. ``phases`` gives the
optimum of every phase and how long the learner took to recover after each
change (:meth:`~.convergence.ConvergenceCriterion.recovery`); for a user who does
not drift it holds the one phase, whose recovery is the convergence.

The mean learning curves of a cell are a :class:`Curve`, found by its
:class:`CurveKey`; ``curves.json`` and ``results.json`` write the key as
``method/compliance/user`` (:func:`curves_to_dict`, read back by :func:`read_curves`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ..agents.batched import BatchResult
from .cases import SolvedCase
from .convergence import ConvergenceCriterion

GREEDY_EPISODES = (10, 30, 100)
"""Episodes learned after which the greedy policy's exact return is recorded (those the runs reach)."""
UNDESIRABLE_EPISODES = (1, 2, *GREEDY_EPISODES)
"""The first episodes whose undesirable user states are counted apart (those the runs reach): the
first activity's search, and what the greedy policies after 10, 30 and 100 cost on the way."""


@dataclass(frozen=True)
class PhaseRecord:
    """One phase of a user: from which episode, its optimum, and the learner's recovery."""

    from_episode: int
    optimal_return: float
    optimal_return_std: float
    recovery_episodes: int | None
    """Episodes from the phase's start until the learner converged for the rest of the phase
    (``None``: not within the phase, or the phase is shorter than one window)."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PhaseRecord:
        return cls(**{f.name: data[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class PersonalizationRecord:
    """One learner with one method's candidates on one user at one compliance (means over runs)."""

    method: str
    """``lfd_rl`` (a CART's candidates), ``oracle_rl`` (the activity's ground truth) or ``rl_only``."""
    learner: str
    """The learner's name (:func:`~assistlearn.agents.learners.learner_name`)."""
    compliance: float
    user: str
    kind: str | None
    """The profile's kind (``global``, ``by-step``, ...); ``None`` for a user without one."""
    convergence_episode: int | None
    """First converged episode (0-based) of the mean over runs, or ``None`` (see the module docstring)."""
    converged: bool
    policy_convergence_episode: float | None
    """Mean over runs of the first episode from which the greedy policy stays optimal (``None`` if a run's never did)."""
    policy_convergence_per_run: list[int | None]
    first_episode_steps: float
    optimal_return: float
    optimal_return_std: float
    optimal_discounted_value: float
    tolerance: float
    """The convergence criterion's tolerance for this optimum and number of runs."""
    undesirable_before_convergence: float
    """Undesirable user states per run before the convergence episode (all of them if it never converged)."""
    undesirable_total: float
    """Undesirable user states per run over the whole run."""
    steps_before_convergence: float
    final_return: float
    """Mean cumulative reward of the last window of episodes."""
    greedy_return: float
    """Exact expected cumulative reward per episode of each run's final greedy policy from the start
    state (over the states it reaches), mean over runs, in the last phase."""
    greedy_return_at: dict[int, float]
    """Episodes learned -> the same after that many episodes, in the phase in force then."""
    optimal_at: dict[int, float]
    """Episodes learned -> the optimum of the phase in force then (the keys of ``greedy_return_at``)."""
    undesirable_at: dict[int, float]
    """Episodes -> undesirable user states per run in the first that many (:data:`UNDESIRABLE_EPISODES`;
    empty in a record written before session 17)."""
    phases: tuple[PhaseRecord, ...]
    truncated_episodes: int
    """Episodes stopped by the safety limit, over all runs."""
    n_runs: int
    n_episodes: int

    def to_dict(self) -> dict[str, Any]:
        """The JSON record (episode keys as strings, as JSON has them)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["policy_convergence_per_run"] = list(self.policy_convergence_per_run)
        out["greedy_return_at"] = {str(e): v for e, v in self.greedy_return_at.items()}
        out["optimal_at"] = {str(e): v for e, v in self.optimal_at.items()}
        out["undesirable_at"] = {str(e): v for e, v in self.undesirable_at.items()}
        out["phases"] = [p.to_dict() for p in self.phases]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PersonalizationRecord:
        """:meth:`to_dict`'s record read back (episode keys as numbers again)."""
        out = {f.name: data[f.name] for f in fields(cls) if f.name != "undesirable_at"}
        out["policy_convergence_per_run"] = list(data["policy_convergence_per_run"])
        out["greedy_return_at"] = {int(e): v for e, v in data["greedy_return_at"].items()}
        out["optimal_at"] = {int(e): v for e, v in data["optimal_at"].items()}
        out["undesirable_at"] = {int(e): v for e, v in data.get("undesirable_at", {}).items()}
        out["phases"] = tuple(PhaseRecord.from_dict(p) for p in data["phases"])
        return cls(**out)


@dataclass(frozen=True)
class CurveKey:
    """Whose learning curves: one method on one user at one compliance."""

    method: str
    compliance: float
    """As ``results.json`` writes it (``:g``, six significant digits), so a key read back is equal."""
    user: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "compliance", float(f"{self.compliance:g}"))

    def __str__(self) -> str:
        """The key in ``curves.json``: ``method/compliance/user`` (a user's name may hold ``/``)."""
        return f"{self.method}/{self.compliance:g}/{self.user}"

    @classmethod
    def parse(cls, text: str) -> CurveKey:
        method, compliance, user = text.split("/", 2)
        return cls(method, float(compliance), user)


@dataclass(frozen=True)
class Curve:
    """Mean over runs, per episode, of one cell's cumulative reward and steps."""

    returns: list[float]
    steps: list[float]

    def to_dict(self) -> dict[str, list[float]]:
        return {"returns": self.returns, "steps": self.steps}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Curve:
        return cls(list(data["returns"]), list(data["steps"]))


def curves_to_dict(curves: Mapping[CurveKey, Curve]) -> dict[str, dict[str, list[float]]]:
    """The curves as ``curves.json`` and a result's dict hold them: ``{"method/compliance/user": {...}}``."""
    return {str(k): c.to_dict() for k, c in curves.items()}


def read_curves(data: Mapping[str, Mapping[str, Any]]) -> dict[CurveKey, Curve]:
    """:func:`curves_to_dict`'s form read back."""
    return {CurveKey.parse(k): Curve.from_dict(v) for k, v in data.items()}


def policy_convergence(greedy_optimal: np.ndarray) -> int | None:
    """First episode (0-based) from which a run's greedy policy stays optimal, or ``None``.

    The greedy policy is optimal when its action is an optimal action in every
    state the optimal policy can reach: then it earns the optimal return. Unlike
    the convergence criterion this ignores exploration; it says when the robot
    *knows* what to do for this user, not when it stops trying other things.
    """
    bad = np.flatnonzero(~np.asarray(greedy_optimal, dtype=bool))
    if bad.size == 0:
        return 0
    first = int(bad[-1]) + 1
    return first if first < len(greedy_optimal) else None


def measure(method: str, learner: str, solved: SolvedCase, batch: BatchResult, rows: np.ndarray,
            criterion: ConvergenceCriterion, max_episode_steps: int) -> PersonalizationRecord:
    """The record of the runs ``rows`` of ``batch``, all of ``solved``'s case with one method and learner."""
    case = solved.case
    returns, steps, bad = batch.returns[rows], batch.steps[rows], batch.undesirable[rows]
    n_runs, n_episodes = returns.shape
    phases = tuple(
        PhaseRecord(p.from_episode, opt.expected_return, opt.return_std,
                    criterion.recovery(returns, p.from_episode, end, opt.expected_return, opt.return_std))
        for p, end, opt in zip(case.phases, case.phase_ends(n_episodes), solved.optima)
    )
    first = solved.optima[0]
    conv = phases[0].recovery_episodes
    until = n_episodes if conv is None else conv
    policy_conv = [policy_convergence(row) for row in batch.greedy_optimal[rows]]
    at = [e for e in GREEDY_EPISODES if e <= n_episodes]  # after the last episode too: the final policy
    return PersonalizationRecord(
        method=method,
        learner=learner,
        compliance=case.compliance,
        user=case.profile.name,
        kind=case.profile.kind,
        convergence_episode=conv,
        converged=conv is not None,
        policy_convergence_episode=None if None in policy_conv else float(np.mean(policy_conv)),
        policy_convergence_per_run=policy_conv,
        first_episode_steps=float(steps[:, 0].mean()),
        optimal_return=first.expected_return,
        optimal_return_std=first.return_std,
        optimal_discounted_value=first.discounted_value,
        tolerance=float(criterion.tolerance(first.return_std, n_runs)),
        undesirable_before_convergence=float(bad[:, :until].sum(axis=1).mean()),
        undesirable_total=float(bad.sum(axis=1).mean()),
        steps_before_convergence=float(steps[:, :until].sum(axis=1).mean()),
        final_return=float(returns[:, -criterion.window:].mean()),
        greedy_return=solved.greedy_return(batch.greedy_at[n_episodes][rows], n_episodes, max_episode_steps),
        greedy_return_at={e: solved.greedy_return(batch.greedy_at[e][rows], e, max_episode_steps) for e in at},
        optimal_at={e: solved.optima[case.phase_at(e)].expected_return for e in at},
        undesirable_at={e: float(bad[:, :e].sum(axis=1).mean()) for e in UNDESIRABLE_EPISODES if e <= n_episodes},
        phases=phases,
        truncated_episodes=int((~batch.terminated[rows]).sum()),
        n_runs=n_runs,
        n_episodes=n_episodes,
    )
