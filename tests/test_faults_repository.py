"""A repository after a crash or beside a busy writer: recovered, never called corrupt.

A real ``assistlearn repo import`` runs in a subprocess and SIGKILLs itself at a
chosen point of its transaction, with a tiny page cache so that SQLite has already
written into the database file and left a hot journal. Then every read command
must work and show the data of the completed import only. A process that holds the
write lock makes the commands wait, then say the database is in use.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_support import assert_ok, assert_user_error, run

# The child: the real command, killed by SIGKILL after the first statement that starts with
# POINT, or ("commit") just before the import's commit, when every row is written.
KILLER = """
import os, signal, sys
from sqlalchemy import event
from sqlalchemy.engine import Engine
point = sys.argv[1]
written = []

@event.listens_for(Engine, "connect")
def small_cache(dbapi_connection, _record):
    dbapi_connection.execute("PRAGMA cache_size=1")  # spill to the file before commit

def die(*_args):
    os.kill(os.getpid(), signal.SIGKILL)

@event.listens_for(Engine, "after_cursor_execute")
def after(conn, cursor, statement, *_args):
    written.append(statement)
    if statement.startswith(point):
        die()

@event.listens_for(Engine, "commit")
def before_commit(_conn):
    if point == "commit" and any(s.startswith("INSERT INTO joint_frames") for s in written):
        die()

from assistlearn.cli import app
app(sys.argv[2:], prog_name="assistlearn")
"""


def exported(db: Path, path: Path) -> list[dict]:
    assert_ok(run("repo", "export", path, "--db", db))
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


@pytest.fixture
def repository(demos_file, tmp_path) -> tuple[Path, list[dict], Path]:
    """A repository with one completed import, its records, and a second file of new ids."""
    db = tmp_path / "behaviors.db"
    assert_ok(run("repo", "import", demos_file, "--db", db))
    more = tmp_path / "more.jsonl"
    more.write_text(demos_file.read_text(encoding="utf-8").replace('"id": "', '"id": "more-')
                    .replace('"id":"', '"id":"more-'), encoding="utf-8")
    return db, exported(db, tmp_path / "before.jsonl"), more


@pytest.mark.parametrize("point", ["INSERT INTO demonstrations", "INSERT INTO joint_frames", "commit"])
def test_a_kill_during_an_import_leaves_the_last_committed_repository(point, repository, tmp_path) -> None:
    db, before, more = repository
    child = subprocess.run([sys.executable, "-c", KILLER, point, "repo", "import", str(more), "--db", str(db)],
                           capture_output=True, text=True, timeout=60)
    assert child.returncode == -9, child.stderr
    assert Path(f"{db}-journal").exists()  # a hot journal: what used to read as "corrupt"

    listing = run("repo", "list", "--db", db)
    assert_ok(listing)
    assert "corrupt" not in listing.output
    assert exported(db, tmp_path / "after.jsonl") == before
    assert not Path(f"{db}-journal").exists()
    check = subprocess.run(["sqlite3", str(db), "PRAGMA integrity_check"], capture_output=True, text=True)
    assert check.stdout.strip() in ("ok", "")  # "" where the sqlite3 shell is not installed
    # And the repository takes writes again: the interrupted import, now whole.
    assert_ok(run("repo", "import", more, "--db", db))
    assert len(exported(db, tmp_path / "again.jsonl")) == 2 * len(before)


HOLDER = """
import sqlite3, sys, time
conn = sqlite3.connect(sys.argv[1], isolation_level=None)
conn.execute("BEGIN EXCLUSIVE")
conn.execute("DELETE FROM settings")
print("locked", flush=True)
time.sleep(float(sys.argv[2]))
conn.execute("ROLLBACK")
"""


def hold_lock(db: Path, seconds: float) -> subprocess.Popen:
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(db), str(seconds)],
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "locked"
    return holder


@pytest.mark.parametrize("command", [
    lambda db, out, more: ("repo", "list", "--db", db),
    lambda db, out, more: ("repo", "export", out, "--db", db),
    lambda db, out, more: ("repo", "import", more, "--db", db),
])
def test_a_database_busy_for_too_long_is_in_use_not_corrupt(command, repository, tmp_path, monkeypatch) -> None:
    db, before, more = repository
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "0.3")
    holder = hold_lock(db, 3)
    try:
        started = time.monotonic()
        line = assert_user_error(run(*command(db, tmp_path / "x.jsonl", more)), db, "in use by another process")
        assert time.monotonic() - started >= 0.3
        assert "corrupt" not in line
    finally:
        holder.kill()
        holder.wait()
    assert exported(db, tmp_path / "after.jsonl") == before


def test_a_database_busy_for_a_moment_is_waited_for(repository, tmp_path, monkeypatch) -> None:
    db, before, more = repository
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "20")
    holder = hold_lock(db, 0.5)
    try:
        assert_ok(run("repo", "import", more, "--db", db))
    finally:
        holder.wait()
    assert len(exported(db, tmp_path / "after.jsonl")) == 2 * len(before)


def test_a_bad_timeout_is_one_line(repository, monkeypatch) -> None:
    db, _, _ = repository
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "nan")
    assert_user_error(run("repo", "list", "--db", db), "ASSISTLEARN_DB_TIMEOUT")
