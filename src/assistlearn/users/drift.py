"""A drifting user's phases: one user model per stretch of episodes.

A profile's ``drift`` entries change the user from some of their episodes on
(:meth:`Profile.phases`). :func:`build_phases` builds the tables of every phase
once; :func:`phase_at` picks the one in force in an episode, so the environment
and anything else that follows a user over episodes agree on which applies, and
:func:`applying_phases` says which apply at all (an entry at episode 0 shadows the base).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from ..activities import Activity
from .model import UserModel
from .profile import Profile


@dataclass(frozen=True)
class Phase:
    """The user model in force from one of the user's episodes on."""

    from_episode: int
    """The first episode (0-based, over every episode the user has had) of the phase."""
    model: UserModel
    """The tables of the phase; its profile has no drift."""


def build_phases(activity: Activity, profile: Profile, compliance: float | None = None) -> tuple[Phase, ...]:
    """One :class:`Phase` per phase of ``profile`` doing ``activity``.

    ``compliance`` (a command line's override) replaces the base profile's; a
    drift entry that sets its own compliance replaces it from its episode on. A
    profile without drift gives one phase from episode 0, whose model equals
    ``UserModel.build(activity, profile, compliance)``.

    Raises
    ------
    ProfileError
        If a phase names a step the activity lacks, or its tables are not distributions.
    """
    base = profile if compliance is None else profile.with_compliance(compliance)
    return tuple(Phase(episode, UserModel.build(activity, p)) for episode, p in base.phases())


def phase_at(phases: tuple[Phase, ...], episode: int) -> int:
    """Index of the phase in force in ``episode``: the last whose ``from_episode`` is at most it."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    return bisect.bisect_right([p.from_episode for p in phases], episode) - 1


def applying_phases(phases: tuple[Phase, ...], n_episodes: int | None = None) -> tuple[int, ...]:
    """Indices of the phases in force in at least one episode (of the first ``n_episodes``, if given).

    A phase shadowed by a later one from the same episode (a drift entry at episode 0
    shadows the base) never applies, nor does one starting at or after ``n_episodes``.
    """
    return tuple(j for j, p in enumerate(phases) if (n_episodes is None or p.from_episode < n_episodes)
                 and (j + 1 == len(phases) or phases[j + 1].from_episode > p.from_episode))
