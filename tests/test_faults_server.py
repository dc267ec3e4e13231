"""Faults on the site's PostgreSQL: processes killed mid-write, a server down, restarting, or refusing the password.

The commands are real ``assistlearn`` processes against the tests' own server
(``pg_support``). A child SIGKILLs itself right after the N-th statement that
starts with a given text (inside its transaction, before the commit); afterwards
the repository must hold exactly what was committed and take the next command.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import psycopg
import pytest
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError

from assistlearn.activities import load_activity
from assistlearn.repository import Repository, load_policy
from assistlearn.repository.problems import refused_for_good, server_name
from assistlearn.repository.turns import stored_turns
from assistlearn.robot.workspace import Workspace
from assistlearn.robot.session_log import read_log
from cli_support import assert_ok, assert_user_error, run
from pg_support import PASSWORD, _free_port

KILLER = """
import os, signal, sys
from sqlalchemy import event
from sqlalchemy.engine import Engine
point, count = sys.argv[1], int(sys.argv[2])
seen = []

@event.listens_for(Engine, "after_cursor_execute")
def after(conn, cursor, statement, *_args):
    if statement.startswith(point):
        seen.append(statement)
        if len(seen) == count:
            os.kill(os.getpid(), signal.SIGKILL)

from assistlearn.cli import app
app(sys.argv[3:], prog_name="assistlearn")
"""


def killed(point: str, count: int, *args: str | Path, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``assistlearn ARGS`` until it has executed ``count`` statements starting with ``point``: killed there."""
    child = subprocess.run([sys.executable, "-c", KILLER, point, str(count), *map(str, args)],
                           capture_output=True, text=True, timeout=300, env={**os.environ, **(env or {})})
    assert child.returncode == -9, child.stderr
    return child


def hidden(url: str) -> str:
    return url.replace(PASSWORD, "***")


def test_a_kill_during_an_import_leaves_the_last_committed_repository(postgres, demos_file, tmp_path):
    db = postgres.new_database()
    assert_ok(run("repo", "import", demos_file, "--db", db))
    before = run("repo", "export", tmp_path / "before.jsonl", "--db", db)
    assert_ok(before)
    more = tmp_path / "more.jsonl"
    more.write_text(demos_file.read_text(encoding="utf-8").replace('"id": "', '"id": "more-')
                    .replace('"id":"', '"id":"more-'), encoding="utf-8")
    killed("INSERT INTO joint_frames", 1, "repo", "import", more, "--db", db)
    assert_ok(run("repo", "export", tmp_path / "after.jsonl", "--db", db))
    assert (tmp_path / "after.jsonl").read_bytes() == (tmp_path / "before.jsonl").read_bytes()
    assert_ok(run("repo", "import", more, "--db", db))  # and the interrupted import, now whole
    with Repository(db, create=False) as repo:
        assert [b.source for b in repo.imports()] == [str(demos_file), str(more)]


def test_a_kill_during_a_study_leaves_no_partial_import(postgres, demos_file, tmp_path):
    db = postgres.new_database()
    killed("INSERT INTO joint_frames", 1, "study", "--out", tmp_path / "study", "--db", db, "--demos", demos_file,
           "--episodes", 20, "--runs", 1)
    assert_ok(run("repo", "list", "--db", db))  # the next command works, and finds nothing of the study
    with Repository(db, create=False) as repo:
        assert repo.count() == 0 and repo.imports() == []
    assert not (tmp_path / "study" / "results.json").exists()  # no results of a study that did not finish


def _prepared(postgres, tmp_path: Path) -> str:
    db = postgres.new_database()
    repo, _ = Workspace(tmp_path, load_activity("tea-making"), db=db).prepare()
    repo.close()
    return db


def _logs(folder: Path) -> list[dict]:
    """The session logs in ``folder`` (an empty one is of a session that stopped before its start)."""
    return [log for p in (folder / "sessions").glob("*.jsonl") if (log := read_log(p)) is not None]


def _logged_turns(folder: Path) -> int:
    return sum(len(log["turns"]) for log in _logs(folder))


def test_a_kill_during_a_session_keeps_every_completed_turn(postgres, tmp_path):
    db = _prepared(postgres, tmp_path)
    # Killed inside the 7th turn's transaction: six turns were committed.
    killed("INSERT INTO turns", 7, "assist", "--user", "user3", "--db", db, "--robot-id", "r1", "--out", tmp_path,
           "--sessions", 3, "--max-turns", 3)
    with Repository(db, create=False) as repo:
        assert stored_turns(repo, "user3") == load_policy(repo, "user3", "tea-making").info.turns == 6
    assert _logged_turns(tmp_path) == 6  # the killed session's log has its turns so far
    assert_ok(run("assist", "--user", "user3", "--db", db, "--robot-id", "r1", "--out", tmp_path, "--max-turns", 2))
    with Repository(db, create=False) as repo:
        assert stored_turns(repo, "user3") == load_policy(repo, "user3", "tea-making").info.turns == 8


def test_a_server_restarting_mid_session_keeps_every_completed_turn(postgres, tmp_path):
    db = _prepared(postgres, tmp_path)
    argv = [sys.executable, "-m", "assistlearn", "assist", "--user", "user2", "--db", db, "--robot-id", "r1",
            "--out", str(tmp_path), "--sessions", "6", "--max-turns", "3"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        with Repository(db, create=False) as repo:
            while stored_turns(repo) < 3:  # it is mid-way through its sessions
                assert proc.poll() is None, proc.stderr.read()
                time.sleep(0.1)
        postgres.restart()  # as a crash: every connection cut
        _, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    # The turns' transactions are tried again and a new connection waits for the server, so it
    # usually goes on to the end; cut in a query of its own it stops with one line.
    assert "Traceback" not in stderr and PASSWORD not in stderr
    if proc.returncode != 0:
        assert proc.returncode == 2 and stderr.strip().splitlines()[-1].startswith(f"error: {hidden(db)}: ")
    logged = _logged_turns(tmp_path)
    with Repository(db, create=False) as repo:
        assert stored_turns(repo) == load_policy(repo, "user2", "tea-making").info.turns == logged
    assert logged == 18 or proc.returncode == 2
    assert_ok(run("assist", "--user", "user2", "--db", db, "--robot-id", "r1", "--out", tmp_path, "--max-turns", 1))


def test_a_server_that_stays_down_mid_session_is_one_line_and_the_log_says_what_was_not_saved(postgres, tmp_path):
    db = _prepared(postgres, tmp_path)
    env = {**os.environ, "ASSISTLEARN_DB_TIMEOUT": "1"}
    argv = [sys.executable, "-m", "assistlearn", "assist", "--user", "user4", "--db", db, "--robot-id", "r1",
            "--out", str(tmp_path), "--sessions", "50", "--max-turns", "3"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    try:
        with Repository(db, create=False) as repo:
            while stored_turns(repo) < 2:
                assert proc.poll() is None, proc.stderr.read()
                time.sleep(0.05)
        postgres.stop("immediate")
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
        postgres.start()
    assert proc.returncode == 2, stderr
    line = stderr.strip().splitlines()[-1]
    # Cut inside a session's transaction, the line names the repository; cut as the next session opens
    # it, the server that cannot be reached (host, port and database), whichever the stop met first.
    assert line.startswith((f"error: {hidden(db)}: ", f"error: {server_name(make_url(db))}: cannot connect")), line
    assert "Traceback" not in stderr and PASSWORD not in stderr
    logs = _logs(tmp_path)
    last = max(logs, key=lambda log: len(log.get("unsaved_turn", ())))
    if "storing turn" in line:  # cut in a turn's transaction: that turn, completed, is in the log, unsaved
        assert "(its turns before are stored)" in line
        assert last["interrupted"] and last["unsaved_turn"]["turn"] == len(last["turns"]) + 1
    with Repository(db, create=False) as repo:  # every turn in the logs is stored, an unsaved one is not
        assert stored_turns(repo) == load_policy(repo, "user4", "tea-making").info.turns == _logged_turns(tmp_path)


@pytest.mark.parametrize("command", [("repo", "list"), ("repo", "upgrade"), ("assist", "--user", "user1")])
@pytest.mark.parametrize("where", ["in the URL", "in the query"])
def test_a_server_that_is_down_is_one_short_line_naming_host_port_and_database_only(tmp_path, monkeypatch, command,
                                                                                    where):
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "0.5")  # how long a server that does not answer is tried
    port = _free_port()  # nothing listens there: a real connection attempt, refused
    db = (f"postgresql+psycopg://assistlearn:{PASSWORD}@127.0.0.1:{port}/site" if where == "in the URL" else
          f"postgresql://assistlearn@127.0.0.1:{port}/site?password={PASSWORD}&sslmode=prefer")
    line = assert_user_error(run(*command, "--db", db, *(("--out", tmp_path) if command[0] == "assist" else ())))
    # psycopg's first line without what the line says already (its host and port); not libpq's hint
    assert line == f"error: 127.0.0.1:{port}/site: cannot connect: Connection refused"
    assert len(line) <= 80 and PASSWORD not in line


def _refusals(postgres) -> int:
    return (postgres.folder / "log").read_text().count("password authentication failed")


def test_a_wrong_password_is_one_line_naming_the_database_without_it_at_once(postgres, monkeypatch):
    # A server that is down is tried again this long (it may be restarting); one that refused the
    # password is not: the server's log holds one refusal, not a minute of them.
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "60")
    db = postgres.url("postgres", password="not-the-password")
    before = _refusals(postgres)
    line = assert_user_error(run("repo", "list", "--db", db))
    assert line == (f'error: 127.0.0.1:{postgres.port}/postgres: cannot connect: '
                    'password authentication failed for user "assistlearn"')
    assert "not-the-password" not in line
    assert _refusals(postgres) - before == 1


@pytest.mark.parametrize("first_line, final", [
    ('connection failed: connection to server at "h", port 5432 failed: FATAL:  password authentication failed '
     'for user "a"', True),
    ('connection failed: connection to server at "h", port 5432 failed: FATAL:  database "site" does not exist', True),
    ('connection failed: connection to server at "h", port 5432 failed: FATAL:  no pg_hba.conf entry for host "h"', True),
    ('connection failed: connection to server at "h", port 5432 failed: FATAL:  the database system is starting up',
     False),
    ('connection failed: connection to server at "h", port 5432 failed: FATAL:  sorry, too many clients already', False),
    ('connection failed: connection to server at "h", port 5432 failed: Connection refused\n\tIs the server running',
     False),
])
def test_only_a_refusal_no_retry_mends_ends_the_retries(first_line, final):
    exc = OperationalError("connect", {}, psycopg.OperationalError(first_line))
    assert refused_for_good(exc) is final


@pytest.mark.parametrize("db", ["postgresql://assistlearn:{}@127.0.0.1:notaport/site",  # port not a number
                                "postgre sql://assistlearn:{}@127.0.0.1/site",  # no such scheme
                                "postgresql://assistlearn:robots@{}@127.0.0.1/site"])  # an @ in the password
def test_a_url_that_cannot_be_read_is_one_line_without_its_password(db):
    line = assert_user_error(run("repo", "list", "--db", db.format(PASSWORD)), "://...: not a database URL")
    assert PASSWORD not in line


def test_a_password_in_the_query_is_no_part_of_the_repositorys_name(postgres):
    db = postgres.new_database().replace(f":{PASSWORD}@", "@")
    with Repository(f"{db}?password={PASSWORD}&application_name=robot") as repo:  # it connects: the server takes it
        assert repo.location == db  # what every later message, and the session logs, name it by


def test_the_commands_name_the_repository_without_its_password(postgres, demos_file, monkeypatch):
    import assistlearn.web

    db = postgres.new_database()
    monkeypatch.setenv("ASSISTLEARN_PASSWORD", "cara-password-1")
    monkeypatch.setattr(assistlearn.web, "serve", lambda config: None)  # what `serve` says before it serves
    results = [run("repo", "import", demos_file, "--db", db), run("accounts", "add", "cara", "--role", "caregiver",
                                                                   "--db", db), run("serve", "--db", db)]
    for result in results:
        assert_ok(result)
        assert hidden(db) in result.stdout and PASSWORD not in result.stdout
    line = assert_user_error(run("repo", "list", "--db", db, "--behavior", "dance"), hidden(db), "unknown behavior")
    assert PASSWORD not in line
