"""Users' learned policies in the repository: one row per user and activity, the agent's file as bytes.

The robot's personalized policy is kept with the demonstrations it chooses among,
so that one database is the robot's whole memory and a copy of it moves a
resident's robot to another machine. A row holds the agent's ``.npz`` file byte
for byte, how many turns and sessions it has learned from, and when it was last
written. :func:`save_policy` replaces the row in one transaction: a failure or an
interruption leaves the previous policy whole.

The repository stores the bytes and never reads them: the agents layer, above
it, turns an agent into them and back (:mod:`assistlearn.agents.stored`), so
there is one serialization of the agent and imports flow down.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import select

from .models import PolicyRow
from .queries import MAX_NAME
from .store import Repository, _now, _utc

FIELD = f"{PolicyRow.__tablename__}.npz"
"""Where a stored policy's bytes are, as errors name it."""


@dataclass(frozen=True)
class PolicyInfo:
    """What is known of a stored policy besides the agent itself."""

    user: str
    activity: str
    turns: int
    """Completed turns it has learned from, over all sessions."""
    sessions: int
    """Sessions with at least one completed turn."""
    updated: datetime
    """When it was last written (UTC)."""
    size: int
    """Bytes of the stored ``.npz``."""
    robot: str | None = None
    """The robot whose turn wrote it last (``assist --robot-id``), if one was named."""


@dataclass(frozen=True)
class StoredPolicy:
    """A stored policy as the repository holds it: the agent's file and what is known of it."""

    npz: bytes
    """The agent's ``.npz`` file, byte for byte."""
    info: PolicyInfo
    record: str
    """How errors name the row: ``user/activity``."""


def save_policy(repo: Repository, user: str, activity: str, npz: bytes, *, turns: int,
                sessions: int) -> PolicyInfo:
    """Store the user's policy for an activity, replacing the old one, in one transaction.

    Parameters
    ----------
    repo
        The repository.
    user, activity
        Whose policy, for which activity (names of 1 to 255 characters).
    npz
        The agent's file (:func:`assistlearn.agents.stored.agent_bytes`).
    turns, sessions
        Completed turns and sessions it has learned from in all (non-negative).

    Raises
    ------
    ValueError
        For an empty or too long name, a negative count, or ``npz`` that is not bytes.
    RepositoryError
        If the database refuses the write; the old policy is kept then.
    """
    check_names(user, activity)
    for what, count in (("turns", turns), ("sessions", sessions)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise ValueError(f"{what} must be a non-negative integer, got {count!r}")
    if not isinstance(npz, bytes):
        raise ValueError(f"npz must be bytes, got {type(npz).__name__}")
    row = PolicyRow(user=user, activity=activity, npz=npz, turns=turns, sessions=sessions,
                    updated=_now())
    info = _info(row)
    # The repository's own transaction: database errors become a RepositoryError naming it.
    with repo._transaction("saving the policy") as s:
        s.merge(row)
    return info


def load_policy(repo: Repository, user: str, activity: str) -> StoredPolicy | None:
    """The user's stored policy for an activity, as bytes, and what is known of it; ``None`` if there is none."""
    with repo._transaction("query") as s:
        row = s.scalars(select(PolicyRow).where(PolicyRow.user == user, PolicyRow.activity == activity)).first()
        if row is None:
            return None
        return StoredPolicy(row.npz, _info(row), f"{user}/{activity}")


def check_names(user: str, activity: str) -> None:
    """ValueError unless the user's and the activity's names are 1 to 255 characters."""
    for what, name in (("user", user), ("activity", activity)):
        if not isinstance(name, str) or not 1 <= len(name) <= MAX_NAME:
            raise ValueError(f"{what} must be a name of 1 to {MAX_NAME} characters, got {name!r}")


def _info(row: PolicyRow) -> PolicyInfo:
    return PolicyInfo(row.user, row.activity, row.turns, row.sessions, _utc(row.updated), len(row.npz), row.robot)


def stored_policies(repo: Repository) -> list[PolicyInfo]:
    """What is known of every stored policy, by user and activity."""
    with repo._transaction("query") as s:
        return [_info(row) for row in s.scalars(select(PolicyRow).order_by(PolicyRow.user, PolicyRow.activity))]
