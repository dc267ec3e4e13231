"""What a personalization run comes to per method and compliance, and how much faster one method converges.

:func:`summarize` turns a run's records (:class:`~.records.PersonalizationRecord`)
into one :class:`SummaryRow` per (method, compliance); :func:`speedups` compares two
methods' rows, one :class:`Speedup` per compliance. Their ``to_dict`` are ``results.json``'s ``summary`` rows and
``speedup`` entries (:func:`speedups_to_dict`), whose keys are an interface; the
tables read them back with ``from_dict`` (:func:`summary_rows`, :func:`speedups_from_dict`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from .records import PersonalizationRecord


@dataclass(frozen=True)
class SummaryRow:
    """One method at one compliance, over the users of a run (means over users unless said)."""

    method: str
    compliance: float
    users: int
    converged_users: int
    """Users whose mean over runs converged by the criterion."""
    convergence_mean: float
    """Episode of convergence; a user who never converged counts as the episodes run, so the mean
    is then a lower bound (``converged_users < users``)."""
    convergence_min: int
    convergence_max: int
    first_episode_steps: float
    policy_converged_users: int
    """Users all of whose runs' greedy policies became optimal."""
    policy_convergence_mean: float
    """Episode from which the greedy policy stays optimal (the episodes run for a user where it never did)."""
    undesirable_before_convergence: float
    undesirable_total: float
    final_return: float
    greedy_return: float
    last_phase_optimal_return: float
    """The optimum of each user's last phase (the one optimum of a user who does not drift)."""
    optimal_return: float

    @property
    def all_converged(self) -> bool:
        """Did every user converge (so ``convergence_mean`` is not a bound)?"""
        return self.converged_users == self.users

    def to_dict(self) -> dict[str, Any]:
        """The row of ``results.json``'s ``summary``."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SummaryRow:
        """Read a row of ``results.json``'s ``summary`` back (other keys are ignored)."""
        return cls(**{f.name: data[f.name] for f in fields(cls)})


def summarize(records: Iterable[PersonalizationRecord]) -> list[SummaryRow]:
    """One row per (method, compliance) of the records, methods in name order, compliances from the highest."""
    records = list(records)
    rows = []
    for method, compliance in sorted({(r.method, r.compliance) for r in records}, key=lambda k: (k[0], -k[1])):
        group = [r for r in records if r.method == method and r.compliance == compliance]
        conv = [r.convergence_episode if r.converged else r.n_episodes for r in group]

        def mean(key: str) -> float:
            return float(np.mean([getattr(r, key) for r in group]))

        rows.append(SummaryRow(
            method=method,
            compliance=compliance,
            users=len(group),
            converged_users=sum(r.converged for r in group),
            convergence_mean=float(np.mean(conv)),
            convergence_min=int(np.min(conv)),
            convergence_max=int(np.max(conv)),
            first_episode_steps=mean("first_episode_steps"),
            policy_converged_users=sum(r.policy_convergence_episode is not None for r in group),
            policy_convergence_mean=float(np.mean([
                r.n_episodes if r.policy_convergence_episode is None else r.policy_convergence_episode for r in group
            ])),
            undesirable_before_convergence=mean("undesirable_before_convergence"),
            undesirable_total=mean("undesirable_total"),
            final_return=mean("final_return"),
            greedy_return=mean("greedy_return"),
            last_phase_optimal_return=float(np.mean([r.phases[-1].optimal_return for r in group])),
            optimal_return=mean("optimal_return"),
        ))  # fmt: skip
    return rows


def summary_rows(rows: Iterable[Mapping[str, Any]]) -> list[SummaryRow]:
    """``results.json``'s ``summary`` read back."""
    return [SummaryRow.from_dict(r) for r in rows]


@dataclass(frozen=True)
class Speedup:
    """How many times faster one method (``fast``, LfD+RL) converges than another (``slow``, RL-only)."""

    compliance: float
    ratio: float | None
    """The slow method's mean convergence episode over the fast one's, each counted as at least one
    episode (converging at episode 0 still took the first episode: the README's headline is read this
    way; two methods both within it are equally fast, 1x, whichever was nearer 0);
    ``None`` when there is none to tell: both converged at episode 0 for every user (0 over 1), or
    neither converged for every user (two lower bounds)."""
    lower_bound: bool
    """The slow method did not converge for every user: the ratio is at least this."""
    upper_bound: bool
    """The fast method did not converge for every user: the ratio is at most this."""
    converged_users: tuple[int, int]
    """Users converged: the fast method's, the slow method's."""
    users: int
    convergence_mean: tuple[float, float]
    """Mean convergence episode over users: the fast method's, the slow method's (a lower bound where
    the method did not converge for every user)."""

    @property
    def known(self) -> bool:
        """Is there a ratio to tell (not both methods at episode 0, not both short of converging)?"""
        return self.ratio is not None

    def to_dict(self) -> dict[str, Any]:
        """The entry of ``results.json``'s ``speedup`` (its key is the compliance, see :func:`speedups_to_dict`)."""
        return {"ratio": self.ratio, "lower_bound": self.lower_bound, "upper_bound": self.upper_bound,
                "converged_users": list(self.converged_users), "users": self.users,
                "convergence_mean": list(self.convergence_mean)}

    @classmethod
    def from_dict(cls, compliance: float, data: Mapping[str, Any]) -> Speedup:
        fast, slow = data["converged_users"]
        fast_mean, slow_mean = data.get("convergence_mean", (math.nan, math.nan))  # before session 9: not kept
        return cls(compliance, data["ratio"], data["lower_bound"], data["upper_bound"], (fast, slow), data["users"],
                   (fast_mean, slow_mean))


def speedups(summary: Sequence[SummaryRow], fast: str, slow: str = "rl_only") -> dict[float, Speedup]:
    """``slow``'s convergence over ``fast``'s per compliance where the summary has both."""
    out = {}
    for row in summary:
        other = next((r for r in summary if r.method == slow and r.compliance == row.compliance), None)
        if row.method != fast or other is None:
            continue
        told = (row.convergence_mean > 0 or other.convergence_mean > 0) and (row.all_converged or other.all_converged)
        out[row.compliance] = Speedup(
            row.compliance, max(other.convergence_mean, 1.0) / max(row.convergence_mean, 1.0) if told else None,
            not other.all_converged,
            not row.all_converged, (row.converged_users, other.converged_users), row.users,
            (row.convergence_mean, other.convergence_mean),
        )
    return out


def speedups_to_dict(speedups: Mapping[float, Speedup]) -> dict[str, dict[str, Any]]:
    """``results.json``'s ``speedup``: the entries by compliance, written as JSON keys ("1", "0.9")."""
    return {f"{c:g}": s.to_dict() for c, s in speedups.items()}


def speedups_from_dict(data: Mapping[str, Mapping[str, Any]]) -> dict[float, Speedup]:
    """``results.json``'s ``speedup`` read back, by compliance."""
    return {float(c): Speedup.from_dict(float(c), v) for c, v in data.items()}
