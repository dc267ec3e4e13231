"""The schema's revisions on both back ends: one line of them, building the models' tables, refusing and upgrading."""

from __future__ import annotations

import shlex
import sqlite3
import threading

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import create_engine, text

from assistlearn.cli import app
from assistlearn.errors import RepositoryError
from assistlearn.repository import Repository
from assistlearn.repository.migrating import BASELINE, VERSION_TABLE, _config, head, scripts
from assistlearn.repository.models import Base
from assistlearn.repository.opening import upgrade_repository
from cli_support import RUNNER
from pg_support import PASSWORD
from repository_support import at_baseline, make_demo, same_records


def _revision(url: str) -> str | None:
    engine = create_engine(url)
    try:
        with engine.connect() as conn:
            return MigrationContext.configure(conn).get_current_revision()
    finally:
        engine.dispose()


def _execute(url: str, *statements: str) -> None:
    engine = create_engine(url)
    try:
        with engine.begin() as conn:
            for statement in statements:
                conn.execute(text(statement))
    finally:
        engine.dispose()


def test_the_revisions_are_one_line_down_to_the_baseline():
    assert len(scripts().get_heads()) == 1  # two revisions after the same one: merge them
    line = list(scripts().walk_revisions())
    assert line[0].revision == head() and line[-1].revision == BASELINE and line[-1].down_revision is None
    assert all(a.down_revision == b.revision for a, b in zip(line, line[1:]))


def test_the_revisions_build_the_tables_of_the_models(new_db):
    """A table or column added to models.py without a revision under migrations/versions fails here."""
    url = new_db()
    engine = create_engine(url)
    try:
        with engine.begin() as conn:
            command.upgrade(_config(conn), "head")
        with engine.connect() as conn:
            differences = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    finally:
        engine.dispose()
    assert differences == []
    with Repository(url, create=False) as repo:  # and it is a repository
        assert repo.count() == 0


def test_a_new_repository_is_stamped_at_the_newest_revision(new_db):
    url = new_db()
    assert upgrade_repository(url).before is None
    assert _revision(url) == head()
    assert upgrade_repository(url).before == head()  # nothing to do the second time
    with Repository(url, create=False) as repo:
        assert repo.count() == 0


def test_a_revision_newer_than_known_is_refused_untouched(new_db):
    url = new_db()
    with Repository(url) as repo:
        repo.import_demonstrations([make_demo("kept")])
    _execute(url, f"UPDATE {VERSION_TABLE} SET version_num = 'ffff'")
    for attempt in (lambda: Repository(url), lambda: upgrade_repository(url)):
        with pytest.raises(RepositoryError, match="revision ffff, newer than this assistlearn knows") as info:
            attempt()
        assert "\n" not in str(info.value) and "password" not in str(info.value)
    assert _revision(url) == "ffff"


def _upgrade_told(args: list[str], env: dict[str, str]) -> list[str]:
    """The arguments of the command that `assistlearn ARGS` refuses an older repository with, as a shell splits it."""
    refused = RUNNER.invoke(app, args, env=env)
    assert refused.exit_code == 2, refused.output
    [command] = [part for i, part in enumerate(refused.stderr.split("`")) if i % 2]
    assert PASSWORD not in refused.stderr and "\n" not in refused.stderr.strip()
    words = shlex.split(command)
    assert words[:3] == ["assistlearn", "repo", "upgrade"], command
    return words[1:]


def test_the_upgrade_an_older_repository_is_refused_with_runs_as_printed(new_db, tmp_path):
    """Was: on PostgreSQL, the URL with its password as ``***`` (the command printed failed to sign in);
    an SQLite path with a space unquoted (``--db`` took half of it). Now the file is quoted for a shell,
    and a URL whose password is hidden is named by ``ASSISTLEARN_DB`` when that gave it."""
    url = new_db()
    if url.startswith("sqlite"):
        (tmp_path / "care home").mkdir()
        url = f"sqlite:///{tmp_path / 'care home' / 'behaviors.db'}"
        given = {"args": ["--db", url.removeprefix("sqlite:///")], "env": {}}
    else:
        given = {"args": [], "env": {"ASSISTLEARN_DB": url}}
        by_option = RUNNER.invoke(app, ["repo", "list", "--db", url])
        assert by_option.exit_code == 2 and PASSWORD not in by_option.stderr
        assert "`assistlearn repo upgrade --db URL`, the URL as given here (its password is not shown)" in \
            " ".join(by_option.stderr.split())
    at_baseline(url)
    upgrade = _upgrade_told(["repo", "list", *given["args"]], given["env"])
    assert upgrade == ["repo", "upgrade", *given["args"]]
    done = RUNNER.invoke(app, upgrade, env=given["env"])
    assert done.exit_code == 0 and f"from schema revision {BASELINE} to {head()}" in " ".join(done.stdout.split())
    assert _revision(url) == head()


def test_a_repository_from_before_revisions_is_upgraded_with_its_data(new_db):
    url = new_db()
    at_baseline(url)
    _execute(url, f"DROP TABLE {VERSION_TABLE}", "DROP TABLE policies")  # as a repository made before both
    with pytest.raises(RepositoryError, match=f"revision {BASELINE}, this assistlearn needs revision {head()}"):
        Repository(url)
    info = upgrade_repository(url)
    assert (info.before, info.after) == (BASELINE, head())
    assert _revision(url) == head()
    with Repository(url, create=False) as repo:
        assert repo.count() == 0


def test_an_older_repository_is_refused_naming_the_command_then_upgraded_keeping_its_data(new_db):
    url = new_db()
    at_baseline(url)
    demos = [make_demo("a"), make_demo("b")]
    _execute(url, "INSERT INTO imports (source, created, count) VALUES ('old.jsonl', '2026-01-01', 0)")
    with pytest.raises(RepositoryError) as info:
        Repository(url)
    message = str(info.value)
    location = url.removeprefix("sqlite:///").replace(PASSWORD, "***")  # the file, or the URL without the password
    upgrade = (f"`assistlearn repo upgrade --db {location}`" if url.startswith("sqlite") else
               "`assistlearn repo upgrade --db URL`, the URL as given here (its password is not shown)")
    assert message.startswith(f"{location}: ") and message.endswith(upgrade)
    assert "\n" not in message and PASSWORD not in message
    assert _revision(url) == BASELINE  # refused: nothing written
    assert upgrade_repository(url).before == BASELINE
    with Repository(url, create=False) as repo:
        repo.import_demonstrations(demos)
        assert [b.source for b in repo.imports()] == ["old.jsonl", None]
        assert same_records(repo.export(), demos)


def test_a_refused_sqlite_file_is_left_byte_for_byte(tmp_path):
    path = tmp_path / "newer.db"
    Repository(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute(f"UPDATE {VERSION_TABLE} SET version_num = 'ffff'")
    conn.close()
    content = path.read_bytes()
    with pytest.raises(RepositoryError, match=str(path)):
        Repository(path)
    assert path.read_bytes() == content


def test_processes_opening_a_new_site_database_at_once_create_it_once(postgres):
    url = postgres.new_database()
    errors, barrier = [], threading.Barrier(4)

    def open_it() -> None:
        barrier.wait()
        try:
            Repository(url).close()
        except Exception as exc:  # noqa: BLE001 (reported below)
            errors.append(exc)

    threads = [threading.Thread(target=open_it) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    engine = create_engine(url)
    with engine.connect() as conn:
        assert conn.execute(text("SELECT count(*) FROM assistlearn_meta")).scalar() == 2
    engine.dispose()
