"""A repository's transactions: each is one session, its database errors become a RepositoryError,
and a transaction begun inside another of the same repository, in the same thread (or task), is
part of it.

:meth:`Repository._transaction <assistlearn.repository.store.Repository._transaction>`
is :func:`repository_transaction`. So a caller can make a library function's writes and its own one
transaction (``site.audited`` around ``labeling.import_labeled``: the demonstration and
its audit entry are committed together or not at all): the inner writes are committed
with the outer transaction when its block ends, and anything raised inside rolls all of
it back.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TYPE_CHECKING

from sqlalchemy import Engine
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from ..errors import RepositoryError
from . import migrating
from .opening import IMMEDIATE
from .problems import problem

if TYPE_CHECKING:
    from .store import Repository

_WRITE_LOCK_KEY = 0x6173_7369_7375
"""PostgreSQL's advisory lock of :func:`exclusive` (the schema changes' key plus one)."""

_OPEN: ContextVar[tuple[object, Session] | None] = ContextVar("assistlearn_open_transaction", default=None)
"""The repository whose transaction this thread or task is inside, and its session."""


@contextmanager
def session_in_transaction(owner: object, engine: Engine) -> Iterator[Session]:
    """The session of ``owner``'s transaction (``owner`` a repository, ``engine`` its engine): the one
    already open in this context, which its own block commits, or a new one committed when this block
    ends; anything raised rolls back."""
    found = _OPEN.get()
    if found is not None and found[0] is owner:
        yield found[1]
        return
    with Session(engine) as session, session.begin():
        token = _OPEN.set((owner, session))
        try:
            yield session
        finally:
            _OPEN.reset(token)


@contextmanager
def repository_transaction(owner: object, engine: Engine | None, location: str, action: str) -> Iterator[Session]:
    """One transaction of ``owner``, the repository at ``location`` over ``engine`` (``None`` once it is
    closed): its database errors become a RepositoryError naming ``location`` and saying ``action``
    failed, anything raised rolls back. Begun inside another of ``owner``, it is part of that one
    (:func:`session_in_transaction`)."""
    if engine is None:
        raise RepositoryError("the repository is closed", file=location)
    try:
        with session_in_transaction(owner, engine) as session:
            yield session
    except SQLAlchemyError as exc:
        raise RepositoryError(problem(exc, f"{action} failed"), file=location) from None


@contextmanager
def exclusive(repo: Repository, action: str) -> Iterator[Session]:
    """One transaction of ``repo`` that holds its write lock from the start, for a read-modify-write of
    several calls that two processes must not interleave: an import reads the movement cut points,
    labels by them, adds the demonstrations and stores the cut points.

    On SQLite it begins with ``BEGIN IMMEDIATE`` (waited for as a busy file is, for
    ``ASSISTLEARN_DB_TIMEOUT`` seconds); on PostgreSQL it takes a transaction-scoped advisory lock.
    The repository's calls inside are part of it, and anything raised rolls all of it back; the
    block gets the transaction's session. Inside another transaction of ``repo`` it is part of that
    one (and takes PostgreSQL's lock there).
    """
    engine = None if repo._engine is None else repo._engine.execution_options(**{IMMEDIATE: True})
    with repository_transaction(repo, engine, repo.location, action) as s:  # a closed one: refused there
        migrating.advisory_lock(s.connection(), _WRITE_LOCK_KEY)
        yield s
