"""Opening a repository: resolve the path or URL, inspect what is there, create the tables.

Opening never modifies a database that is not already an assistlearn
repository: it is inspected first (read-only for SQLite files) and refused with
a :class:`~assistlearn.errors.RepositoryError` naming the file. A repository
of this schema version that lacks a table added since (``ADDED_TABLES``) gets it.

A write interrupted by a crash leaves a hot journal (``X.db-journal``) or a
write-ahead log beside the file; SQLite restores the last committed state from it,
but only on a read-write connection. So when one is present the inspection opens
the file read-write and lets SQLite roll back, as any SQLite client would. A
database another process is writing is waited for (``ASSISTLEARN_DB_TIMEOUT``
seconds, :data:`BUSY_TIMEOUT` by default) and then reported as in use, never as
corrupt: only SQLite's own corruption codes are called corrupt.
"""

from __future__ import annotations

import math
import os
import stat
import sqlite3
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event, insert, inspect, select
from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError, DBAPIError, SQLAlchemyError
from sqlalchemy.pool import StaticPool

from ..errors import RepositoryError, UsageError
from .models import ADDED_TABLES, APPLICATION, SCHEMA_VERSION, Base, Meta

_SQLITE_MAGIC = b"SQLite format 3\x00"
"""The first 16 bytes of every SQLite 3 database file."""
BUSY_TIMEOUT = 10.0
"""Seconds to wait for another process's write before calling the database in use."""
_TIMEOUT_VARIABLE = "ASSISTLEARN_DB_TIMEOUT"
_RECOVERY_FILES = ("-journal", "-wal")
"""What an interrupted write leaves beside an SQLite file, for SQLite to recover from."""
# SQLite's primary result codes (an extended code's low byte).
_SQLITE_BUSY, _SQLITE_LOCKED, _SQLITE_READONLY, _SQLITE_CORRUPT, _SQLITE_NOTADB = 5, 6, 8, 11, 26


def open_engine(url_or_path: str | Path, *, create: bool) -> tuple[Engine, str]:
    """An engine on a checked repository, and where it is (file, or URL without password).

    Raises
    ------
    ValueError
        If ``url_or_path`` is neither a string nor a path.
    RepositoryError
        If the database cannot be opened, is corrupt, is not an assistlearn
        repository or has another schema version, or is missing or empty and
        ``create`` is false.
    """
    url, path = _resolve(url_or_path)
    location = str(path) if path is not None else url.render_as_string(hide_password=True)

    def fail(message: str) -> RepositoryError:
        return RepositoryError(message, file=location)

    initialized = _inspect_file(path, create, fail) if path is not None else None
    engine = _connect(url, fail)
    try:
        if initialized is None:
            initialized = _inspect(engine, fail)
        if not initialized:
            if not create:
                raise fail("empty database, not an assistlearn repository (open it with create=True)")
            _create_schema(engine, fail)
        else:
            _add_tables(engine, fail)
    except BaseException:
        engine.dispose()
        raise
    return engine, location


def reason(exc: SQLAlchemyError) -> str:
    """The database's own message, without SQLAlchemy's statement dump and links."""
    if isinstance(exc, DBAPIError) and exc.orig is not None:
        return str(exc.orig).strip() or type(exc.orig).__name__
    return str(exc).split("\n")[0]


def problem(exc: SQLAlchemyError | sqlite3.Error, action: str) -> str:
    """What went wrong while doing ``action``, in words that do not mislead.

    Busy or locked is another process at work, read-only is a permission, and only
    SQLite's corruption codes say the file is damaged.
    """
    orig = exc.orig if isinstance(exc, DBAPIError) else exc
    code = getattr(orig, "sqlite_errorcode", None)
    primary = None if code is None else code & 0xFF
    text = reason(exc) if isinstance(exc, SQLAlchemyError) else str(exc)
    if primary in (_SQLITE_BUSY, _SQLITE_LOCKED):
        return (f"in use by another process (still busy after {busy_timeout():g} s; "
                f"try again when it has finished, or set {_TIMEOUT_VARIABLE} to wait longer)")
    if primary in (_SQLITE_CORRUPT, _SQLITE_NOTADB):
        return f"corrupt database: {text}"
    if primary == _SQLITE_READONLY:
        return f"{action}: the file or its folder is not writable ({text})"
    return f"{action}: {text}"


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


def _resolve(url_or_path: str | Path) -> tuple[URL, Path | None]:
    """The URL to connect to, and the file path when it is an SQLite file."""
    if not isinstance(url_or_path, (str, Path)):
        raise UsageError(f"expected a path or database URL, got {url_or_path!r}")
    text = str(url_or_path)
    if text == ":memory:":
        return make_url("sqlite://"), None
    if isinstance(url_or_path, Path) or "://" not in text:
        path = Path(text).expanduser()
        return URL.create("sqlite", database=str(path)), path
    try:
        url = make_url(text)
    except ArgumentError:
        raise RepositoryError("not a database URL", file=text) from None
    database = url.database
    if (url.get_backend_name() == "sqlite" and database not in (None, "", ":memory:")
            and not database.startswith("file:") and not url.query.get("uri")):
        return url, Path(database).expanduser()
    return url, None


def _inspect_file(path: Path, create: bool, fail) -> bool:
    """Check an SQLite file without writing to it; say whether it holds the schema."""
    if not path.exists():
        if not create:
            raise fail("no such repository")
        if not path.parent.is_dir():
            raise fail(f"folder {path.parent} does not exist")
        _create_private(path, fail)
        return False
    if path.is_dir():
        raise fail("is a folder, not a database file")
    try:
        if not stat.S_ISREG(path.stat().st_mode):  # a FIFO would block the read below for ever
            raise fail("not a regular file (a device or FIFO is never opened)")
        with path.open("rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror}") from None
    if not head:
        return False  # SQLite takes an empty file for an empty database
    if head != _SQLITE_MAGIC:
        raise fail("corrupt database or not a database at all (no SQLite header): not an assistlearn repository")
    # mode=ro: a foreign or damaged file must come out of this byte for byte; unless an
    # interrupted write left a journal, which only a read-write connection rolls back.
    recover = any(Path(f"{path}{suffix}").exists() for suffix in _RECOVERY_FILES)
    uri = path.resolve().as_uri() + ("?mode=rw" if recover else "?mode=ro")
    timeout = busy_timeout()
    reader = create_engine("sqlite://", creator=lambda: sqlite3.connect(uri, uri=True, timeout=timeout),
                           poolclass=StaticPool)
    try:
        return _inspect(reader, fail)
    finally:
        reader.dispose()


def _create_private(path: Path, fail) -> None:
    """Create the empty file SQLite will fill, readable by the owner only: it holds health data.

    SQLite creates its journals with the database file's permissions.
    """
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except FileExistsError:
        pass  # another process was first; SQLite takes it from here
    except OSError as exc:
        raise fail(f"cannot create the repository: {exc.strerror}") from None


def _inspect(engine: Engine, fail) -> bool:
    """Say whether the database holds this schema version; refuse any other content."""
    try:
        conn = engine.connect()
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot open the database")) from None
    try:
        with conn:
            names = set(inspect(conn).get_table_names())
            if not names:
                return False
            if Meta.__tablename__ not in names:
                shown = ", ".join(sorted(names)[:5])
                raise fail(f"not an assistlearn repository (the database has other tables: {shown})")
            meta = dict(conn.execute(select(Meta.key, Meta.value)).all())
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot read the database")) from None
    if meta.get("application") != APPLICATION:
        raise fail("not an assistlearn repository")
    version = meta.get("schema_version")
    if version != str(SCHEMA_VERSION):
        raise fail(f"repository has schema version {version}, this assistlearn reads version {SCHEMA_VERSION}")
    missing = sorted(set(Base.metadata.tables) - set(ADDED_TABLES) - names)
    if missing:
        raise fail(f"corrupt database: missing tables {', '.join(missing)}")
    return True


def _connect(url: URL, fail) -> Engine:
    options: dict[str, Any] = {}
    if url.get_backend_name() == "sqlite" and url.database in (None, "", ":memory:"):
        # One shared connection, or every new connection would see a new, empty database.
        options = {"poolclass": StaticPool, "connect_args": {"check_same_thread": False}}
    elif url.get_backend_name() == "sqlite":
        options = {"connect_args": {"timeout": busy_timeout()}}
    try:
        engine = create_engine(url, **options)
    except ImportError as exc:
        raise fail(f"the database driver is not installed: {exc}") from None
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot open the database")) from None
    if engine.dialect.name == "sqlite":
        event.listen(engine, "connect", _sqlite_foreign_keys)
    return engine


def _sqlite_foreign_keys(dbapi_connection: Any, _record: Any) -> None:
    # SQLite ignores foreign keys unless asked, per connection.
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def _create_schema(engine: Engine, fail) -> None:
    try:
        with engine.begin() as conn:
            Base.metadata.create_all(conn)
            conn.execute(insert(Meta), [
                {"key": "application", "value": APPLICATION},
                {"key": "schema_version", "value": str(SCHEMA_VERSION)},
            ])
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot create the repository")) from None


def _add_tables(engine: Engine, fail) -> None:
    """Create the tables added since the repository was made, if it lacks them."""
    try:
        with engine.begin() as conn:
            Base.metadata.create_all(conn, tables=[Base.metadata.tables[n] for n in ADDED_TABLES], checkfirst=True)
    except SQLAlchemyError as exc:
        raise fail(problem(exc, f"cannot add the tables {', '.join(ADDED_TABLES)}")) from None
