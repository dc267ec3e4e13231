"""Personalization records made by hand, for the tests of what reads them."""

from __future__ import annotations

from dataclasses import replace

from assistlearn.experiments.records import PersonalizationRecord, PhaseRecord

BASE = PersonalizationRecord(
    method="lfd_rl", learner="paper", compliance=1.0, user="u", kind=None, convergence_episode=None,
    converged=False, policy_convergence_episode=None, policy_convergence_per_run=[None], first_episode_steps=10.0,
    optimal_return=1.0, optimal_return_std=0.0, optimal_discounted_value=0.5, tolerance=0.05,
    undesirable_before_convergence=0.0, undesirable_total=0.0, steps_before_convergence=0.0, final_return=0.5,
    greedy_return=0.4, greedy_return_at={}, optimal_at={}, undesirable_at={}, phases=(PhaseRecord(0, 1.0, 0.0, None),),
    truncated_episodes=0, n_runs=1, n_episodes=100,
)


def make_record(**fields) -> PersonalizationRecord:
    """:data:`BASE` with ``fields``; ``convergence_episode`` alone also sets ``converged``."""
    if "convergence_episode" in fields:
        fields.setdefault("converged", fields["convergence_episode"] is not None)
    return replace(BASE, **fields)


def phase(from_episode: int, optimal_return: float, recovery_episodes: int | None) -> PhaseRecord:
    return PhaseRecord(from_episode, optimal_return, 0.0, recovery_episodes)
