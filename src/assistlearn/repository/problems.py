"""What went wrong with a repository's database, in one line that does not mislead.

A connection that failed, a database another process is writing, a file that is
read-only or damaged: each is named for what it is (busy is never called corrupt),
with the database's own reason on one line and a server named by host, port and
database only, never by a URL's user name, password or query.
"""

from __future__ import annotations

import math
import os
import re
import sqlite3

from sqlalchemy.engine import URL
from sqlalchemy.exc import DBAPIError, OperationalError, SQLAlchemyError

from ..errors import UsageError

BUSY_TIMEOUT = 10.0
"""Seconds to wait for another process's write before calling the database in use."""
_TIMEOUT_VARIABLE = "ASSISTLEARN_DB_TIMEOUT"
# SQLite's primary result codes (an extended code's low byte).
_SQLITE_BUSY, _SQLITE_LOCKED, _SQLITE_READONLY, _SQLITE_CORRUPT, _SQLITE_NOTADB = 5, 6, 8, 11, 26


_SAID_ALREADY = re.compile(r'(connection (failed|is bad): )?(connection to server at "[^"]*"( \([^)]*\))?, '
                           r'port \d+ failed: )?(FATAL: +)?')
"""What psycopg and libpq say before why a connection failed: that it did, to which host and port, how badly."""


def reason(exc: SQLAlchemyError) -> str:
    """The database's own message on one line, without SQLAlchemy's statement dump and links.

    PostgreSQL's messages have lines of their own (DETAIL, HINT): they are joined; but of an
    OperationalError (a connection failed) only the first, without :data:`_SAID_ALREADY`: libpq's
    next are hints ("Is the server running on that host ...?") and, with several hosts, each try again.
    """
    if isinstance(exc, DBAPIError) and exc.orig is not None:
        text = str(exc.orig).strip()
        if isinstance(exc, OperationalError):
            first = text.split("\n")[0]
            text = first[_SAID_ALREADY.match(first).end():] or first
        return " ".join(text.split()) or type(exc.orig).__name__
    return str(exc).split("\n")[0]


_REFUSED_FOR_GOOD = re.compile(r'FATAL: +(.*authentication failed|no pg_hba\.conf entry|(database|role) "[^"]*" does not exist'
                               r"|permission denied)")
"""What a PostgreSQL server that answered says when trying again cannot help: the password, the
account, the database or the access rule is wrong. (It carries no SQLSTATE to psycopg: libpq
reports a refused connection as text.) Anything else, as a server starting up, shutting down or
full, or one that does not answer, may pass."""


def refused_for_good(exc: SQLAlchemyError) -> bool:
    """Whether a connection failed in a way that no retry mends (:data:`_REFUSED_FOR_GOOD`).

    In any other words (a server whose messages are in another language) the connection is
    tried again until the timeout, as for a server restarting.
    """
    return (isinstance(exc, OperationalError) and exc.orig is not None
            and _REFUSED_FOR_GOOD.search(str(exc.orig).split("\n")[0]) is not None)


def server_name(url: URL) -> str:
    """How a message names the database of a server: ``host:port/database``, never the user name,
    password or query of ``url`` (hosts given in the query, as for several, are joined by commas)."""
    hosts = url.query.get("host", ())
    host = url.host or ",".join([hosts] if isinstance(hosts, str) else hosts) or "localhost"
    return f"{host}{'' if url.port is None else f':{url.port}'}/{url.database or ''}"


def problem(exc: SQLAlchemyError | sqlite3.Error, action: str) -> str:
    """What went wrong while doing ``action``, in words that do not mislead.

    Busy or locked is another process at work, read-only is a permission, and only
    SQLite's corruption codes say the file is damaged.
    """
    primary = _primary_code(exc)
    text = reason(exc) if isinstance(exc, SQLAlchemyError) else str(exc)
    if busy(exc):
        return (f"in use by another process (still busy after {busy_timeout():g} s; "
                f"try again when it has finished, or set {_TIMEOUT_VARIABLE} to wait longer)")
    if primary in (_SQLITE_CORRUPT, _SQLITE_NOTADB):
        return f"corrupt database: {text}"
    if primary == _SQLITE_READONLY:
        return f"{action}: the file or its folder is not writable ({text})"
    return f"{action}: {text}"


def busy(exc: SQLAlchemyError | sqlite3.Error) -> bool:
    """Whether SQLite gave up waiting for another process's lock (busy or locked)."""
    return _primary_code(exc) in (_SQLITE_BUSY, _SQLITE_LOCKED)


def _primary_code(exc: SQLAlchemyError | sqlite3.Error) -> int | None:
    # SQLite's primary result code: an extended code's low byte.
    code = getattr(exc.orig if isinstance(exc, DBAPIError) else exc, "sqlite_errorcode", None)
    return None if code is None else code & 0xFF


def busy_timeout() -> float:
    """Seconds to wait for a busy database: ``ASSISTLEARN_DB_TIMEOUT``, else :data:`BUSY_TIMEOUT`."""
    text = os.environ.get(_TIMEOUT_VARIABLE)
    if text is None or text == "":
        return BUSY_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or not 0 <= value <= 86400:
        raise UsageError(f"{_TIMEOUT_VARIABLE} must be a number of seconds in [0, 86400], got {text!r}")
    return value
