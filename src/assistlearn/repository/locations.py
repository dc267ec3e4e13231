"""Where a repository is: a path or URL resolved to what to connect to, named for messages.

A repository is an SQLite file (a path, or an ``sqlite://`` URL) or a server's database (a
SQLAlchemy URL; ``postgresql://`` is read as psycopg 3's). Messages name the file, or the URL
without its password and query; the command that upgrades a repository is printed so that it
can be copied and run (:func:`upgrade_command`).
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path

from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError

from .._environment import DB_VARIABLE
from ..errors import RepositoryError, UsageError
from . import migrating


def exists(url_or_path: str | Path) -> bool:
    """Whether opening would find a repository file there; a server's database is taken to exist (only
    connecting would tell). No file is made or opened."""
    _, path = resolve(url_or_path)
    return path is None or path.exists()


def database_file(url_or_path: str | Path) -> Path | None:
    """The SQLite file ``url_or_path`` names, or ``None`` for a server's database (or one in memory)."""
    return resolve(url_or_path)[1]


def named(url: URL, path: Path | None) -> str:
    # The file, or the URL without its password and its query.
    return str(path) if path is not None else url.set(query={}).render_as_string(hide_password=True)


def resolve(url_or_path: str | Path) -> tuple[URL, Path | None]:
    """The URL to connect to, and the file path when it is an SQLite file."""
    if not isinstance(url_or_path, (str, Path)):
        raise UsageError(f"expected a path or database URL, got {url_or_path!r}")
    text = str(url_or_path)
    if text == ":memory:":
        return make_url("sqlite://"), None
    if isinstance(url_or_path, Path) or "://" not in text:
        path = Path(text).expanduser()
        return URL.create("sqlite", database=str(path)), path
    shown = text.split("://", 1)[0] + "://..."  # a URL that cannot be read: what follows may be a password
    try:
        url = make_url(text)
    except (ArgumentError, ValueError):  # ValueError: a port that is not a number
        raise RepositoryError("not a database URL", file=shown) from None
    if "@" in (url.host or ""):  # the password's own @ ended it, and the rest of it would be named as the host
        raise RepositoryError("not a database URL (write an @ in a user name or password as %40)", file=shown)
    database = url.database
    if (url.get_backend_name() == "sqlite" and database not in (None, "", ":memory:")
            and not database.startswith("file:") and not url.query.get("uri")):
        return url, Path(database).expanduser()
    if url.drivername == "postgresql":  # SQLAlchemy's default would be psycopg2; the driver installed is psycopg 3
        url = url.set(drivername="postgresql+psycopg")
    return url, None


def upgrade_command(url: URL, path: Path | None) -> str:
    """The command that upgrades (or creates) the repository, as a message gives it, to be copied and
    run: with ``--db`` and the file, or the URL, quoted for a shell. A URL whose password (or query,
    which may hold one) messages hide is not written out: when ``ASSISTLEARN_DB`` names this very
    URL, the command needs no ``--db``; otherwise the URL is to be given as it was given here."""
    if path is not None or (url.password is None and not url.query):
        return f"`{migrating.UPGRADE_COMMAND} --db {shlex.quote(named(url, path))}`"
    given = os.environ.get(DB_VARIABLE)
    try:
        named_there = given is not None and resolve(given)[0] == url
    except (RepositoryError, UsageError):
        named_there = False
    if named_there:
        return f"`{migrating.UPGRADE_COMMAND}` ({DB_VARIABLE} names the repository)"
    return f"`{migrating.UPGRADE_COMMAND} --db URL`, the URL as given here (its password is not shown)"
