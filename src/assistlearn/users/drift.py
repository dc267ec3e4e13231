"""A drifting user's phases: one user model per stretch of episodes.

A profile's ``drift`` entries change the user from some of their episodes on
(:meth:`Profile.phases`). :func:`build_phases` builds the tables of every phase
once; :func:`phase_at` picks the one in force in an episode, so the environment
and anything else that follows a user over episodes agree on which applies.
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
