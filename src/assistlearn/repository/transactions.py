"""One transaction for several writes of a repository: a transaction begun inside another of the
same repository, in the same thread (or task), is part of it.

:meth:`Repository._transaction <assistlearn.repository.store.Repository._transaction>`
opens its session here. So a caller can make a library function's writes and its own one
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
from sqlalchemy.orm import Session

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
