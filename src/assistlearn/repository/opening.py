"""Opening a repository: resolve the path or URL, inspect what is there, create the tables.

Opening never modifies a database that is not already an assistlearn
repository: it is inspected first (read-only for SQLite files) and refused with
a :class:`~assistlearn.errors.RepositoryError` naming the file. A repository
of this schema version that lacks a table added since (``ADDED_TABLES``) gets it.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event, insert, inspect, select
from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError, DBAPIError, SQLAlchemyError
from sqlalchemy.pool import StaticPool

from ..errors import RepositoryError
from .models import ADDED_TABLES, APPLICATION, SCHEMA_VERSION, Base, Meta

_SQLITE_MAGIC = b"SQLite format 3\x00"
"""The first 16 bytes of every SQLite 3 database file."""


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


def _resolve(url_or_path: str | Path) -> tuple[URL, Path | None]:
    """The URL to connect to, and the file path when it is an SQLite file."""
    if not isinstance(url_or_path, (str, Path)):
        raise ValueError(f"expected a path or database URL, got {url_or_path!r}")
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
        return False
    if path.is_dir():
        raise fail("is a folder, not a database file")
    try:
        with path.open("rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror}") from None
    if not head:
        return False  # SQLite takes an empty file for an empty database
    if head != _SQLITE_MAGIC:
        raise fail("corrupt database or not a database at all (no SQLite header): not an assistlearn repository")
    # mode=ro: a foreign or damaged file must come out of this byte for byte.
    uri = path.resolve().as_uri() + "?mode=ro"
    reader = create_engine("sqlite://", creator=lambda: sqlite3.connect(uri, uri=True), poolclass=StaticPool)
    try:
        return _inspect(reader, fail)
    finally:
        reader.dispose()


def _inspect(engine: Engine, fail) -> bool:
    """Say whether the database holds this schema version; refuse any other content."""
    try:
        conn = engine.connect()
    except SQLAlchemyError as exc:
        raise fail(f"cannot open the database: {reason(exc)}") from None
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
        raise fail(f"corrupt database: {reason(exc)}") from None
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
    try:
        engine = create_engine(url, **options)
    except ImportError as exc:
        raise fail(f"the database driver is not installed: {exc}") from None
    except SQLAlchemyError as exc:
        raise fail(f"cannot open the database: {reason(exc)}") from None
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
        raise fail(f"cannot create the repository: {reason(exc)}") from None


def _add_tables(engine: Engine, fail) -> None:
    """Create the tables added since the repository was made, if it lacks them."""
    try:
        with engine.begin() as conn:
            Base.metadata.create_all(conn, tables=[Base.metadata.tables[n] for n in ADDED_TABLES], checkfirst=True)
    except SQLAlchemyError as exc:
        raise fail(f"cannot add the tables {', '.join(ADDED_TABLES)}: {reason(exc)}") from None
