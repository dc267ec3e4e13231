"""Robots at once on one site repository: real ``assistlearn assist`` processes, two robots per resident.

Each process is one robot running many short sessions of one resident
(``--robot-id``, ``--sessions``), all at the same time against one repository:
8 processes on the tests' own PostgreSQL, 4 on an SQLite file (its locking: the
busy timeout and a write lock taken when a turn's transaction begins). Every turn a
process completed (its session logs say how many) must be stored, once, and counted
by its resident's policy, whichever of the resident's two robots ran it.

The robots start one after another (a process takes seconds to start on 2 cores),
so left alone each would run its sessions nearly alone. The test holds a write lock
on the turns until every robot has begun its first session (:func:`turns_held`);
then all of them race, from their first turn to their last.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import sqlalchemy

import pytest

from assistlearn.activities import load_activity
from assistlearn.repository import Repository, load_policy
from assistlearn.repository.opening import upgrade_repository
from assistlearn.repository.turns import stored_turns, turn_robots
from assistlearn.robot.session_log import read_log
from assistlearn.robot.workspace import Workspace

SESSIONS = 6
MAX_TURNS = 1
"""Turns per session: short sessions, so that the test takes seconds; it is the turns' transactions that race."""


def prepared(folder: Path, db: str) -> None:
    """Create the repository (``repo upgrade``), fill it and train the CART once, before the robots start
    (as a site would: ``assist --db`` refuses a repository file that does not exist)."""
    upgrade_repository(db)
    repo, _ = Workspace(folder, load_activity("tea-making"), db=db).prepare()
    repo.close()


def robots(residents: int) -> list[tuple[str, str]]:
    """``(resident, robot id)``: two robots (two rooms) per resident."""
    return [(f"user{u}", f"user{u}-room{r}") for u in range(1, residents + 1) for r in (1, 2)]


@contextlib.contextmanager
def turns_held(db: str):
    """A write lock on the repository's turns while the block runs: SQLite's write lock (``BEGIN
    IMMEDIATE``), PostgreSQL's lock of the ``turns`` table against writes (reads go on)."""
    if "://" in db:
        engine = sqlalchemy.create_engine(db)
        with engine.begin() as connection:
            connection.execute(sqlalchemy.text("LOCK TABLE turns IN EXCLUSIVE MODE"))
            yield
        engine.dispose()
    else:
        connection = sqlite3.connect(db, isolation_level=None)
        connection.execute("BEGIN IMMEDIATE")
        try:
            yield
        finally:
            connection.execute("COMMIT")
            connection.close()


def every_robot_started(folder: Path, procs: list[subprocess.Popen], timeout: float = 240.0) -> None:
    """Wait until each robot has its first session's log (created before the session's first write;
    no robot ends a session while the turns are held), or one of them has ended (its error is told)."""
    deadline = time.monotonic() + timeout
    while len(list((folder / "sessions").glob("*.jsonl"))) < len(procs):
        if any(proc.poll() is not None for proc in procs):
            return
        assert time.monotonic() < deadline, "the robots did not all start"
        time.sleep(0.2)


def run_robots(folder: Path, db: str, residents: int) -> dict[str, Counter]:
    """Start every robot, hold their turns until all have started, wait for all; the turns each
    completed, by resident and robot."""
    env = {**os.environ, "ASSISTLEARN_DB": db, "ASSISTLEARN_DB_TIMEOUT": "300"}  # SQLite's robots wait for the lock
    with turns_held(db):
        procs = [subprocess.Popen([sys.executable, "-m", "assistlearn", "assist", "--user", user, "--robot-id", robot,
                               "--out", str(folder), "--sessions", str(SESSIONS), "--max-turns", str(MAX_TURNS),
                               "--seed", str(i)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
                 for i, (user, robot) in enumerate(robots(residents))]
        every_robot_started(folder, procs)
    for proc in procs:
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        assert "Traceback" not in stderr
    completed: dict[str, Counter] = {}
    logs = [read_log(p) for p in (folder / "sessions").glob("*.jsonl")]
    assert len(logs) == SESSIONS * len(procs)
    for log in logs:
        assert not log["interrupted"] and log["robot"] is not None
        completed.setdefault(log["user"], Counter())[log["robot"]] += log["n_turns"]
    return completed


def check_every_turn_is_stored(db: str, completed: dict[str, Counter]) -> None:
    with Repository(db, create=False) as repo:
        assert stored_turns(repo) == sum(sum(c.values()) for c in completed.values())
        for user, by_robot in completed.items():
            assert turn_robots(repo, user, "tea-making") == dict(by_robot)  # each turn once, naming its robot
            info = load_policy(repo, user, "tea-making").info
            assert info.turns == sum(by_robot.values()) == stored_turns(repo, user)
            assert info.sessions == SESSIONS * len(by_robot)
            assert info.robot in by_robot


def test_eight_robots_of_four_residents_on_postgresql_lose_no_turn(postgres, tmp_path):
    db = postgres.new_database()
    prepared(tmp_path, db)
    completed = run_robots(tmp_path, db, residents=4)
    assert sorted(completed) == ["user1", "user2", "user3", "user4"]
    check_every_turn_is_stored(db, completed)


def test_four_robots_of_two_residents_on_sqlite_lose_no_turn(tmp_path):
    db = str(tmp_path / "site.db")
    prepared(tmp_path, db)
    completed = run_robots(tmp_path, db, residents=2)
    check_every_turn_is_stored(db, completed)


@pytest.mark.parametrize("robot_id", ["", "x" * 256])
def test_a_robot_id_is_a_name(tmp_path, robot_id):
    from assistlearn.errors import UsageError

    with pytest.raises(UsageError, match="robot id"):
        Workspace(tmp_path, load_activity("tea-making"), robot_id=robot_id)
