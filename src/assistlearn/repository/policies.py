"""Users' learned policies in the repository: one row per user and activity, the agent's file as bytes.

The robot's personalized policy (:class:`~assistlearn.agents.qlearning.TabularAgent`)
is kept with the demonstrations it chooses among, so that one database is the
robot's whole memory and a copy of it moves a resident's robot to another machine.
A row holds the agent's ``.npz`` file byte for byte (NumPy arrays and JSON, read
with ``allow_pickle=False``), how many turns and sessions it has learned from,
and when it was last written. :func:`save_policy` replaces the row in one
transaction: a failure or an interruption leaves the previous policy whole.

The bytes go through :meth:`TabularAgent.save` and :meth:`TabularAgent.load`
(a file in a private temporary folder), so there is one serialization of the
agent, not two.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import select

from ..agents.base import TabularAgent
from ..agents.learners import load_agent
from ..errors import ModelFileError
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


def policy_bytes(agent: TabularAgent) -> bytes:
    """The agent's ``.npz`` file (:meth:`TabularAgent.save`) as bytes."""
    buffer = io.BytesIO()
    agent.save(buffer)
    return buffer.getvalue()


def policy_from_bytes(data: bytes, *, file: str | None = None, record: str | None = None) -> TabularAgent:
    """The agent saved in ``data`` by :func:`policy_bytes`.

    Raises
    ------
    ModelFileError
        If ``data`` is not an assistlearn policy; it names ``file``,
        ``record`` and the field :data:`FIELD`.
    """
    try:
        return load_agent(io.BytesIO(data), source=file)
    except ModelFileError as exc:
        raise ModelFileError(f"stored policy is corrupt: {exc.message}", file=file, record=record,
                             field=FIELD) from None


def save_policy(repo: Repository, user: str, activity: str, agent: TabularAgent, *, turns: int,
                sessions: int) -> PolicyInfo:
    """Store the user's policy for an activity, replacing the old one, in one transaction.

    Parameters
    ----------
    repo
        The repository.
    user, activity
        Whose policy, for which activity (names of 1 to 255 characters).
    agent
        The learned agent.
    turns, sessions
        Completed turns and sessions it has learned from in all (non-negative).

    Raises
    ------
    ValueError
        For an empty or too long name, or a negative count.
    RepositoryError
        If the database refuses the write; the old policy is kept then.
    """
    for what, name in (("user", user), ("activity", activity)):
        if not isinstance(name, str) or not 1 <= len(name) <= MAX_NAME:
            raise ValueError(f"{what} must be a name of 1 to {MAX_NAME} characters, got {name!r}")
    for what, count in (("turns", turns), ("sessions", sessions)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise ValueError(f"{what} must be a non-negative integer, got {count!r}")
    row = PolicyRow(user=user, activity=activity, npz=policy_bytes(agent), turns=turns, sessions=sessions,
                    updated=_now())
    info = _info(row)
    # The repository's own transaction: database errors become a RepositoryError naming it.
    with repo._transaction("saving the policy") as s:
        s.merge(row)
    return info


def load_policy(repo: Repository, user: str, activity: str) -> tuple[TabularAgent, PolicyInfo] | None:
    """The user's stored policy for an activity and what is known of it; ``None`` if there is none.

    Raises
    ------
    ModelFileError
        If the stored bytes are not an assistlearn policy, naming the
        repository, the record (``user/activity``) and the field.
    """
    with repo._transaction("query") as s:
        row = s.scalars(select(PolicyRow).where(PolicyRow.user == user, PolicyRow.activity == activity)).first()
        if row is None:
            return None
        info, data = _info(row), row.npz
    return policy_from_bytes(data, file=repo.location, record=f"{user}/{activity}"), info


def _info(row: PolicyRow) -> PolicyInfo:
    return PolicyInfo(row.user, row.activity, row.turns, row.sessions, _utc(row.updated), len(row.npz))
