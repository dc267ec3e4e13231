"""Completed turns of assistance sessions, each stored with the policy update it caused, in one transaction.

Several robots may assist one resident at once (a home with two rooms), each in
its own process, on one shared repository. A turn is a read-modify-write of the
resident's policy: :func:`record_turn` reads the policy as it is now (another
robot's turn may have changed it since this robot's last one), lets the caller
learn from the turn on it, and writes it back with the turn's row, all in one
transaction that holds the policy's row: ``SELECT ... FOR UPDATE`` on
PostgreSQL, the write lock from the start (``BEGIN IMMEDIATE``) on SQLite. So no
completed turn is lost and the policy counts every one, whichever robot ran it.

The caller's ``learn`` works on bytes (the agent's ``.npz`` file): the repository
stores policies and never reads them (:mod:`.policies`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError, OperationalError
from sqlalchemy.orm import Session

from .models import PolicyRow, TurnRow
from .opening import IMMEDIATE
from .problems import busy_timeout, problem, refused_for_good
from .policies import PolicyInfo, _info, check_names
from .store import Repository, _now

RETRY_PAUSE = 0.2
"""Seconds between two tries of a turn whose transaction the database gave up (a lost
connection, a server restarting, two robots creating one new policy at once)."""


@dataclass(frozen=True)
class Turn:
    """One completed turn: the transition the policy learns from, and who ran it."""

    session: str
    """The session's id (its log names it)."""
    number: int
    """1 for the session's first turn."""
    state: int
    action: int
    reward: float
    next_state: int
    done: bool
    robot: str | None = None
    """The robot that ran the session (``assist --robot-id``)."""

    def to_dict(self) -> dict:
        return {"session": self.session, "number": self.number, "state": self.state, "action": self.action,
                "reward": self.reward, "next_state": self.next_state, "done": self.done, "robot": self.robot}


def record_turn(repo: Repository, user: str, activity: str, turn: Turn,
                learn: Callable[[bytes | None], bytes]) -> PolicyInfo:
    """Store a completed turn and the policy learned from it, in one transaction holding the policy.

    Parameters
    ----------
    repo
        The repository.
    user, activity
        Whose policy, for which activity.
    turn
        The completed turn.
    learn
        ``learn(npz)``: the policy's new bytes, given its stored bytes as they are now
        (``None`` if the user has none yet). Called again if the transaction is tried again.

    Returns
    -------
    PolicyInfo
        The policy as stored: its ``turns`` count this one, ``sessions`` count the
        session when this is its first turn.

    Raises
    ------
    RepositoryError
        If the database stays unreachable or refuses the write for
        ``ASSISTLEARN_DB_TIMEOUT`` seconds; nothing of this turn is stored then.
    """
    check_names(user, activity)
    deadline = time.monotonic() + busy_timeout()
    while True:
        try:
            return _record(repo, user, activity, turn, learn)
        except (OperationalError, IntegrityError) as exc:
            # IntegrityError: another robot created this user's first policy meanwhile; the
            # next try finds it. OperationalError: the server went away (pre-ping reconnects).
            if time.monotonic() > deadline or refused_for_good(exc):
                raise repo._fail(problem(exc, f"storing turn {turn.number} of session {turn.session} failed "
                                              "(its turns before are stored)")) from None
            time.sleep(RETRY_PAUSE)


def _record(repo: Repository, user: str, activity: str, turn: Turn, learn: Callable[[bytes | None], bytes]) -> PolicyInfo:
    engine = repo._engine
    if engine is None:
        raise repo._fail("the repository is closed")
    with Session(engine.execution_options(**{IMMEDIATE: True})) as s, s.begin():
        row = s.scalars(select(PolicyRow).where(PolicyRow.user == user, PolicyRow.activity == activity)
                        .with_for_update()).first()
        npz = learn(None if row is None else row.npz)
        if not isinstance(npz, bytes):
            raise TypeError(f"learn must return bytes, got {type(npz).__name__}")
        first = 1 if turn.number == 1 else 0
        if row is None:
            row = PolicyRow(user=user, activity=activity, npz=npz, turns=0, sessions=0)
            s.add(row)
        row.npz, row.turns, row.sessions = npz, row.turns + 1, row.sessions + first
        row.updated, row.robot = _now(), turn.robot
        s.add(TurnRow(user=user, activity=activity, created=row.updated, **turn.to_dict()))
        s.flush()
        return _info(row)


def stored_turns(repo: Repository, user: str | None = None, activity: str | None = None) -> int:
    """How many turns are stored (of ``user``, for ``activity``, when given)."""
    query = select(func.count()).select_from(TurnRow)
    if user is not None:
        query = query.where(TurnRow.user == user)
    if activity is not None:
        query = query.where(TurnRow.activity == activity)
    with repo._transaction("query") as s:
        return s.scalar(query)


def turn_robots(repo: Repository, user: str, activity: str) -> dict[str | None, int]:
    """How many of the user's stored turns each robot ran."""
    with repo._transaction("query") as s:
        return dict(s.execute(select(TurnRow.robot, func.count()).where(TurnRow.user == user, TurnRow.activity == activity)
                              .group_by(TurnRow.robot)).all())
