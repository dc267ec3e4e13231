"""A drifting user's phases: one user model per stretch of episodes.

A profile's ``drift`` entries change the user from some of their episodes on
(:meth:`Profile.phases`). :func:`build_phases` builds the tables of every phase
once; :func:`phase_at` picks the one in force in an episode, so the environment
and anything else that follows a user over episodes agree on which applies, and
:func:`applying_phases` says which apply at all (an entry at episode 0 shadows the base), and
:func:`phases_met` how many, before any table is built.
:func:`phase_in_force` names the phase of one episode for a reader ("phase 2 of 3, from
episode 40"), from the profile alone.
"""

from __future__ import annotations

import bisect
from dataclasses import asdict, dataclass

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
    return _at([p.from_episode for p in phases], episode)


def _at(starts: list[int], episode: int) -> int:
    """:func:`phase_at` of the phases that start at ``starts``."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    return bisect.bisect_right(starts, episode) - 1


def applying_phases(phases: tuple[Phase, ...], n_episodes: int | None = None) -> tuple[int, ...]:
    """Indices of the phases in force in at least one episode (of the first ``n_episodes``, if given).

    A phase shadowed by a later one from the same episode (a drift entry at episode 0
    shadows the base) never applies, nor does one starting at or after ``n_episodes``.
    """
    return _applying([p.from_episode for p in phases], n_episodes)


def phases_met(profile: Profile, n_episodes: int | None = None) -> int:
    """How many of ``profile``'s phases apply (:func:`applying_phases`), from the profile alone: no table is built."""
    return len(_applying([0] + [entry.from_episode for entry in profile.drift], n_episodes))


def _applying(starts: list[int], n_episodes: int | None = None) -> tuple[int, ...]:
    """:func:`applying_phases` of the phases that start at ``starts``."""
    return tuple(j for j, start in enumerate(starts) if (n_episodes is None or start < n_episodes)
                 and (j + 1 == len(starts) or starts[j + 1] > start))


@dataclass(frozen=True)
class PhaseInForce:
    """Which of a drifting user's phases is in force in one of their episodes, as a session names it."""

    number: int
    """The phase's number, from 1, among the phases that apply (:func:`applying_phases`)."""
    of: int
    """How many phases apply."""
    from_episode: int
    """The phase's first episode (0-based, over every episode the user has had)."""

    def to_dict(self) -> dict[str, int]:
        return asdict(self)

    def __str__(self) -> str:
        return f"phase {self.number} of {self.of}, from episode {self.from_episode}"


def phase_in_force(profile: Profile, episode: int) -> PhaseInForce | None:
    """The phase of ``profile`` in force in the user's ``episode`` (0-based); ``None`` if it has no drift."""
    if not profile.drift:
        return None
    every = [start for start, _ in profile.phases()]
    starts = [every[j] for j in _applying(every)]
    j = _at(starts, episode)
    return PhaseInForce(j + 1, len(starts), starts[j])
