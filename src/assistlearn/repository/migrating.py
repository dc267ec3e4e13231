"""The repository's schema revisions: which one a database is at, creating at the newest, upgrading.

The revisions are Alembic scripts shipped in the package
(``assistlearn/repository/migrations/versions``, one per schema change, in a
single line of descent); the newest is :func:`head`. A database records its
revision in Alembic's ``alembic_version`` table. A repository made before
revisions existed has none: it is at :data:`BASELINE`, the schema of that day.

A new repository gets every table at once (``create_all``) and is stamped at
the head; an older one is brought up by running the revisions after its own
(:func:`upgrade_connection`), all in the caller's transaction. On PostgreSQL both
hold an advisory lock, so two processes opening a new site database at once
create it once. docs/repository.md says how to add a table.
"""

from __future__ import annotations

import functools
from importlib import resources

from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, insert, text

from .models import ADDED_TABLES, APPLICATION, SCHEMA_VERSION, Base, Meta

BASELINE = "0001"
"""The revision of the schema as it was when revisions began; the one of a repository without ``alembic_version``."""
VERSION_TABLE = "alembic_version"
"""Where Alembic keeps a database's revision."""
_SCRIPTS = "assistlearn.repository:migrations"
_LOCK_KEY = 0x6173_7369_7374  # "assist": PostgreSQL's advisory lock of schema changes
UPGRADE_COMMAND = "assistlearn repo upgrade"
"""The command that upgrades a repository (its ``--db``: :func:`~.opening.upgrade_command`)."""


def _config(connection: Connection | None = None) -> Config:
    config = Config()
    config.set_main_option("script_location", str(resources.files("assistlearn.repository") / "migrations"))
    config.attributes["connection"] = connection
    return config


@functools.cache
def scripts() -> ScriptDirectory:
    """The revision scripts shipped with this assistlearn (read once per process)."""
    return ScriptDirectory.from_config(_config())


def head() -> str:
    """The newest revision this assistlearn knows."""
    return scripts().get_current_head()


def known(revision: str) -> bool:
    """Whether ``revision`` is one of this assistlearn's revisions."""
    return any(script.revision == revision for script in scripts().walk_revisions())


def revision_of(conn: Connection, tables: set[str]) -> str:
    """The revision the repository on ``conn`` is at (``tables``: the names it holds)."""
    if VERSION_TABLE not in tables:
        return BASELINE
    current = MigrationContext.configure(conn).get_current_revision()
    return BASELINE if current is None else current


def advisory_lock(conn: Connection, key: int) -> None:
    """Hold PostgreSQL's advisory lock ``key`` until the transaction on ``conn`` ends (other
    databases: nothing; SQLite has one writer at a time anyway)."""
    if conn.dialect.name == "postgresql":
        conn.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": key})


def lock(conn: Connection) -> None:
    """Hold PostgreSQL's lock of schema changes until the transaction ends (:func:`advisory_lock`)."""
    advisory_lock(conn, _LOCK_KEY)


def create(conn: Connection) -> None:
    """Create every table of a new repository on ``conn`` and stamp it at the head revision."""
    Base.metadata.create_all(conn)
    conn.execute(insert(Meta), [
        {"key": "application", "value": APPLICATION},
        {"key": "schema_version", "value": str(SCHEMA_VERSION)},
    ])
    MigrationContext.configure(conn).stamp(scripts(), "head")


def upgrade_connection(conn: Connection, tables: set[str]) -> str:
    """Bring the repository on ``conn`` to the head revision; return the revision it was at.

    A repository from before revisions has no ``alembic_version``, so Alembic runs
    every revision on it; the baseline's creates only the tables it lacks.
    """
    before = revision_of(conn, tables)
    if before != head() or VERSION_TABLE not in tables:
        from alembic import command

        command.upgrade(_config(conn), "head")
    # The way before revisions, for tables that have none yet: created from the models.
    Base.metadata.create_all(conn, tables=[Base.metadata.tables[n] for n in ADDED_TABLES], checkfirst=True)
    return before


def new_revision(message: str) -> str:
    """Write a revision script for what the models have and the revisions do not; return its path.

    A developer's tool (docs/repository.md): the script goes in this package's
    ``migrations/versions`` folder, numbered after the head, to be read and corrected.
    """
    from alembic import command
    from sqlalchemy import create_engine

    number = f"{int(head()) + 1:04d}"
    engine = create_engine("sqlite://")
    with engine.begin() as conn:
        command.upgrade(_config(conn), "head")
        script = command.revision(_config(conn), message=message, autogenerate=True, rev_id=number)
    engine.dispose()
    return script.path


if __name__ == "__main__":
    import sys

    print(new_revision(" ".join(sys.argv[1:]) or "unnamed change"))
