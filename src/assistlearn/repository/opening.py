"""Opening a repository: resolve the path or URL, inspect what is there, create the tables.

Opening never modifies a database that is not already an assistlearn
repository: it is inspected first (read-only for SQLite files) and refused with
a :class:`~assistlearn.errors.RepositoryError` naming the file. A new
repository is created at the newest schema revision (:mod:`.migrating`); one at
an older revision is refused with the command that upgrades it
(``assistlearn repo upgrade``, :func:`open_engine` with ``upgrade=True``), and
one at a revision newer than this assistlearn knows is refused.

A write interrupted by a crash leaves a hot journal (``X.db-journal``) or a
write-ahead log beside the file; SQLite restores the last committed state from it,
but only on a read-write connection. So when one is present the inspection opens
the file read-write and lets SQLite roll back, as any SQLite client would. A
database another process is writing is waited for (``ASSISTLEARN_DB_TIMEOUT``
seconds, :data:`~.problems.BUSY_TIMEOUT` by default) and then reported as in use, never as
corrupt: only SQLite's own corruption codes are called corrupt. A transaction takes its lock
as it begins, waiting in slices of :data:`WAIT_SLICE`, so that Ctrl-C acts while it waits.
"""

from __future__ import annotations

import os
import stat
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event, inspect, select
from sqlalchemy.engine import URL
from sqlalchemy.exc import OperationalError, SQLAlchemyError
from sqlalchemy.pool import StaticPool

from .._files import SQLITE_MAGIC
from ..errors import RepositoryError
from . import migrating
from .locations import named, resolve, upgrade_command
from .models import ADDED_TABLES, APPLICATION, SCHEMA_VERSION, Base, Meta
from .problems import busy, busy_timeout, problem, refused_for_good, server_name

_RECOVERY_FILES = ("-journal", "-wal")
"""What an interrupted write leaves beside an SQLite file, for SQLite to recover from."""
WAIT_SLICE = 0.25
"""Seconds SQLite waits at a time for another process's lock as a transaction begins. A wait inside
SQLite cannot be interrupted; between two slices Python acts on Ctrl-C (SIGINT)."""


def open_engine(url_or_path: str | Path, *, create: bool, upgrade: bool = False) -> tuple[Engine, str, str | None]:
    """An engine on a checked repository, where it is (file, or URL without password), and
    the revision it was at before this call (``None`` if it was new).

    Parameters
    ----------
    url_or_path
        What to open (see :class:`~assistlearn.repository.Repository`).
    create
        Create the repository when the database is missing or empty.
    upgrade
        Bring a repository of an older schema revision to the newest; without it
        such a repository is refused with the command that does it.

    Raises
    ------
    ValueError
        If ``url_or_path`` is neither a string nor a path.
    RepositoryError
        If the database cannot be opened, is corrupt, is not an assistlearn
        repository, has a schema newer than this assistlearn knows or an older one
        (and ``upgrade`` is false), or is missing or empty and ``create`` is false.
    """
    url, path = resolve(url_or_path)
    location = named(url, path)
    command = upgrade_command(url, path)

    def fail(message: str) -> RepositoryError:
        return RepositoryError(message, file=location)

    found = _inspect_file(path, create, fail, command) if path is not None else None
    engine = _connect(url, fail)
    try:
        if path is None:
            found = _inspect(engine, fail)
        if found is None:
            if not create:
                raise fail(f"empty database, not an assistlearn repository ({command} creates one)")
        elif found.revision != migrating.head() and not upgrade:
            raise fail(f"the repository's schema is at revision {found.revision}, this assistlearn needs revision "
                       f"{migrating.head()}: upgrade it with {command}")
        before = _change_schema(engine, fail) if found is None or found.changes else found.revision
    except BaseException:
        engine.dispose()
        raise
    return engine, location, before


@dataclass(frozen=True)
class UpgradeInfo:
    """What :func:`upgrade_repository` did."""

    location: str
    """The repository's file, or its URL without the password and the query."""
    before: str | None
    """The schema revision it was at; ``None`` when it was created."""
    after: str
    """The revision it is at now: the newest this assistlearn knows."""

    def to_dict(self) -> dict:
        return {"location": self.location, "before": self.before, "after": self.after}


def upgrade_repository(url_or_path: str | Path) -> UpgradeInfo:
    """Bring a repository to the newest schema revision in one transaction, creating it if it is new.

    Raises
    ------
    RepositoryError
        As :func:`open_engine` does, but never for an older revision.
    """
    engine, location, before = open_engine(url_or_path, create=True, upgrade=True)
    engine.dispose()
    return UpgradeInfo(location, before, migrating.head())


def _inspect_file(path: Path, create: bool, fail, command: str) -> _Found | None:
    """Check an SQLite file without writing to it; what :func:`_inspect` says of it (``command``
    makes a missing one)."""
    if not path.exists():
        if not create:
            raise fail(f"no such repository ({command} creates one)")
        if not path.parent.is_dir():
            raise fail(f"folder {path.parent} does not exist")
        _create_private(path, fail)
        return None
    if path.is_dir():
        raise fail("is a folder, not a database file")
    try:
        if not stat.S_ISREG(path.stat().st_mode):  # a FIFO would block the read below for ever
            raise fail("not a regular file (a device or FIFO is never opened)")
        with path.open("rb") as fh:
            head = fh.read(len(SQLITE_MAGIC))
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror}") from None
    if not head:
        return None  # SQLite takes an empty file for an empty database
    if head != SQLITE_MAGIC:
        raise fail("corrupt database or not a database at all (no SQLite header): not an assistlearn repository")
    # mode=ro: a foreign or damaged file must come out of this byte for byte; unless an
    # interrupted write left a journal, which only a read-write connection rolls back.
    recover = any(Path(f"{path}{suffix}").exists() for suffix in _RECOVERY_FILES)
    uri = path.resolve().as_uri() + ("?mode=rw" if recover else "?mode=ro")
    timeout = busy_timeout()
    reader = create_engine("sqlite://", creator=lambda: sqlite3.connect(uri, uri=True, timeout=timeout),
                           poolclass=StaticPool)
    _sqlite_transactions(reader)  # one read transaction, its lock waited for as every transaction's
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


@dataclass(frozen=True)
class _Found:
    """What an existing repository holds."""

    revision: str
    stamped: bool
    """Whether it records its revision (a repository from before revisions does not)."""
    lacking: bool
    """Whether it lacks one of ``ADDED_TABLES``."""

    @property
    def changes(self) -> bool:
        """Whether opening it writes: to upgrade it, stamp it or add a table."""
        return self.revision != migrating.head() or not self.stamped or self.lacking


def _inspect(engine: Engine, fail) -> _Found | None:
    """What the repository holds (``None``: an empty database).

    Refuses any other content, and a revision newer than this assistlearn knows.
    """
    conn = _first_connection(engine, fail)
    try:
        with conn:
            return _examine(conn, fail)
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot read the database")) from None


def _first_connection(engine: Engine, fail) -> Connection:
    """A connection; a database server that does not answer is tried again for ``ASSISTLEARN_DB_TIMEOUT``
    seconds (a server restarting), as a busy SQLite file is waited for, but not one that refused
    the password, account or database (:func:`refused_for_good`). One that cannot be reached is
    named by its host, port and database only (:func:`server_name`)."""
    server = engine.dialect.name != "sqlite"
    deadline = time.monotonic() + (busy_timeout() if server else 0)
    while True:
        try:
            return engine.connect()
        except SQLAlchemyError as exc:
            if isinstance(exc, OperationalError) and time.monotonic() < deadline and not refused_for_good(exc):
                time.sleep(0.2)
            elif isinstance(exc, OperationalError) and server:
                raise RepositoryError(problem(exc, "cannot connect"), file=server_name(engine.url)) from None
            else:
                raise fail(problem(exc, "cannot open the database")) from None


def _examine(conn: Connection, fail) -> _Found | None:
    names = set(inspect(conn).get_table_names())
    if not names:
        return None
    if Meta.__tablename__ not in names:
        shown = ", ".join(sorted(names)[:5])
        raise fail(f"not an assistlearn repository (the database has other tables: {shown})")
    meta = dict(conn.execute(select(Meta.key, Meta.value)).all())
    if meta.get("application") != APPLICATION:
        raise fail("not an assistlearn repository")
    version = meta.get("schema_version")
    if version != str(SCHEMA_VERSION):
        raise fail(f"repository has schema version {version}, this assistlearn reads version {SCHEMA_VERSION}")
    revision = migrating.revision_of(conn, names)
    if not migrating.known(revision):
        raise fail(f"the repository's schema is at revision {revision}, newer than this assistlearn knows "
                   f"(its newest is {migrating.head()}): use a newer assistlearn")
    # Tables added to layout 1 without a revision (ADDED_TABLES) may be missing: opening adds them.
    missing = sorted(set(Base.metadata.tables) - set(ADDED_TABLES) - names) if revision == migrating.head() else []
    if missing:
        raise fail(f"corrupt database: missing tables {', '.join(missing)}")
    return _Found(revision, migrating.VERSION_TABLE in names, bool(set(ADDED_TABLES) - names))


def _connect(url: URL, fail) -> Engine:
    options: dict[str, Any] = {}
    if url.get_backend_name() == "sqlite" and url.database in (None, "", ":memory:"):
        # One shared connection, or every new connection would see a new, empty database.
        options = {"poolclass": StaticPool, "connect_args": {"check_same_thread": False}}
    elif url.get_backend_name() == "sqlite":
        options = {"connect_args": {"timeout": busy_timeout()}}
    elif url.get_backend_name() == "postgresql":
        # A pooled connection is tried before use, so a server that restarted between two
        # turns costs a reconnection, not the turn; a server that is down is told within seconds.
        options = {"pool_pre_ping": True, "connect_args": {"connect_timeout": max(1, round(busy_timeout()))}}
    try:
        engine = create_engine(url, **options)
    except ImportError as exc:
        raise fail(f"the database driver is not installed: {exc}") from None
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot open the database")) from None
    if engine.dialect.name == "sqlite":
        _sqlite_transactions(engine)
    return engine


def _sqlite_transactions(engine: Engine) -> None:
    """The SQLite ``engine``'s transactions handed to SQLAlchemy, each begun by :func:`_sqlite_begin`."""
    event.listen(engine, "connect", _sqlite_connection)
    event.listen(engine, "begin", _sqlite_begin)


IMMEDIATE = "assistlearn_immediate"
"""Execution option: on SQLite, take the write lock when the transaction begins.

A read-modify-write that began as a reader fails at once (SQLITE_BUSY, no waiting)
when another process wrote in between; one that begins as the writer waits its turn."""


def _sqlite_connection(dbapi_connection: Any, _record: Any) -> None:
    # Python's sqlite3 begins a transaction only before INSERT/UPDATE/DELETE, so CREATE TABLE
    # would commit on its own: hand the transactions to SQLAlchemy (its documented recipe),
    # so that creating or upgrading a repository is one transaction as on PostgreSQL.
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA foreign_keys=ON")  # SQLite ignores foreign keys unless asked, per connection
    cursor.close()


def _sqlite_begin(conn: Connection) -> None:
    """Begin on the driver's connection, as the driver would (not a statement of ours), with the
    transaction's lock: the write lock (:data:`IMMEDIATE`), or else the read lock, which its first read
    would take. Either is waited for here, in slices (:func:`_locked`), so that Ctrl-C acts."""
    driver = conn.connection.dbapi_connection
    immediate = conn.get_execution_options().get(IMMEDIATE)
    statement = "BEGIN IMMEDIATE" if immediate else "BEGIN"
    try:
        if not immediate:
            driver.execute(statement)  # takes no lock: its first read would
            statement = "PRAGMA schema_version"  # a read of the file's header, for the read lock
        _locked(driver, statement)
    except BaseException as exc:
        if driver.in_transaction:  # begun, but without its lock
            driver.execute("ROLLBACK")
        if isinstance(exc, sqlite3.Error):  # busy past the timeout: as SQLAlchemy reports any other statement's
            raise OperationalError(statement, None, exc) from None
        raise


def _locked(driver: sqlite3.Connection, statement: str) -> None:
    """Run ``statement``, waiting for another process's lock for ``ASSISTLEARN_DB_TIMEOUT`` seconds in
    slices of :data:`WAIT_SLICE` (only as a transaction begins, holding no lock: a statement later in
    one may need a lock the other process waits for this one to give up, which SQLite says at once)."""
    deadline = time.monotonic() + busy_timeout()
    try:
        while True:
            left = deadline - time.monotonic()
            driver.execute(f"PRAGMA busy_timeout = {max(0, round(min(WAIT_SLICE, left) * 1000))}")
            try:
                driver.execute(statement)
                return
            except sqlite3.OperationalError as exc:
                if not busy(exc) or left <= WAIT_SLICE:
                    raise
    finally:  # the statements that follow wait as the connection was made to
        driver.execute(f"PRAGMA busy_timeout = {round(busy_timeout() * 1000)}")


def _change_schema(engine: Engine, fail) -> str | None:
    """Create the repository, or bring it to the newest revision, in one transaction; the
    revision it was at (``None``: it was new).

    Looked at again under the lock of schema changes: another process may have done it meanwhile.
    """
    try:
        # The write lock from the start: a first look as a reader would fail at once (no waiting)
        # when another process creates the tables meanwhile.
        with engine.execution_options(**{IMMEDIATE: True}).begin() as conn:
            migrating.lock(conn)
            found = _examine(conn, fail)
            if found is None:
                migrating.create(conn)
                return None
            return migrating.upgrade_connection(conn, set(inspect(conn).get_table_names()))
    except SQLAlchemyError as exc:
        raise fail(problem(exc, "cannot create or upgrade the repository's tables")) from None
