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

from sqlalchemy import Engine
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from ..errors import RepositoryError
from .problems import problem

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
