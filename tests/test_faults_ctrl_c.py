"""Ctrl-C in ``assist``: a real ``assistlearn assist`` process gets a real SIGINT after some turns.

The caregiver who stops a session is told what was kept (the session's completed turns, where
the policy and the log are, that the next session continues from there), the exit status is
130 (128 + SIGINT, as a shell reports it), the policy and the log hold every turn the console
showed, and the next ``assist`` resumes from that policy.
"""

from __future__ import annotations

import math
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from assistlearn.robot.session_log import read_log
from assist_support import assist_process, work  # noqa: F401 (a fixture)

TURNS = 3
"""Turns shown before the signal."""


def assist(out: Path, *more: str) -> subprocess.Popen:
    return assist_process(out, "user4", *more)


def interrupted_after(out: Path, turns: int, *more: str, at: str = "turn ") -> tuple[int, str, str, int]:
    """Run ``assist``, send SIGINT once ``turns`` lines starting ``at`` (turn lines) are printed;
    (status, stdout, stderr, turns seen)."""
    child = assist(out, "--max-turns", "400", *more)
    lines, seen = [], 0
    for line in child.stdout:
        lines.append(line)
        if line.startswith(at):
            seen += 1
            if seen == turns:
                child.send_signal(signal.SIGINT)
                break
    rest, stderr = child.communicate(timeout=120)
    stdout = "".join(lines) + rest
    return child.returncode, stdout, stderr, sum(x.startswith("turn ") for x in stdout.splitlines())


def stored(out: Path) -> tuple[int, int, int]:
    """(turns, sessions, Q-counts) of user4's stored policy."""
    from assistlearn.agents.stored import load_stored_agent
    from assistlearn.repository import Repository

    with Repository(out / "behaviors.db", create=False) as repo:
        agent, info = load_stored_agent(repo, "user4", "tea-making")
    return info.turns, info.sessions, int(agent.counts.sum())


def test_ctrl_c_says_what_was_kept_and_the_next_session_continues(work) -> None:
    code, stdout, stderr, shown = interrupted_after(work, TURNS)
    assert code == 130, stderr
    assert "Traceback" not in stderr
    (log,) = sorted((work / "sessions").glob("*.jsonl"))
    record = read_log(log)
    # Nothing completed is lost: every turn shown is in the log and in the policy, none more.
    assert record["interrupted"] and not record["completed"]
    assert record["n_turns"] == len(record["turns"]) == shown >= TURNS
    assert stored(work) == (shown, 1, shown)
    # The summary names what was kept and where, within 80 columns, paths whole.
    summary = stdout[stdout.index("user4: interrupted"):]
    assert all(len(line) <= 80 or len(line.split()) == 1 for line in summary.splitlines()), summary  # a long path whole
    words = " ".join(summary.split())
    assert f"user4: interrupted (Ctrl-C) in {shown} turns" in words
    assert f"kept: the {shown} completed turns of this session" in words
    assert f"policy in {work / 'behaviors.db'} ({shown} turns over 1 session)" in words
    assert f"log {log}" in words
    assert "the next assist of user4 continues from there" in words
    # And it does: the next session starts from the stored policy, its log numbers it.
    child = assist(work, "--max-turns", "2", "--seed", "1")
    out, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    new = [p for p in (work / "sessions").glob("*.jsonl") if p != log]
    (again,) = [read_log(p) for p in new]
    assert again["user_episode"] == 1 and again["policy"]["turns"] == shown + 2
    assert stored(work) == (shown + 2, 2, shown + 2)


def test_ctrl_c_in_a_later_session_counts_the_sessions_kept(work) -> None:
    # Sessions of 2 turns: the signal at the 5th turn line falls in the third session.
    code, stdout, stderr, shown = interrupted_after(work, 5, "--sessions", "4", "--max-turns", "2")
    assert code == 130, stderr
    records = [read_log(p) for p in sorted((work / "sessions").glob("*.jsonl"))]
    assert sorted(r["interrupted"] for r in records) == [False, False, True]
    assert sum(r["n_turns"] for r in records) == shown == stored(work)[0]
    words = " ".join(stdout.split())
    assert "and the 2 sessions of this run before it" in words


def test_ctrl_c_before_the_first_turn_keeps_nothing_and_says_so(work) -> None:
    # At the first question to the person at the keyboard, who never answers: the session has
    # started (its log's first line), no turn is done.
    code, stdout, stderr, shown = interrupted_after(work, 1, "--interactive", at="[face] happy")
    assert code == 130 and shown == 0, stderr
    (log,) = sorted((work / "sessions").glob("*.jsonl"))
    record = read_log(log)
    assert record["interrupted"] and record["turns"] == [] and record["policy"]["turns"] == 0
    words = " ".join(stdout.split())
    assert "user4: interrupted (Ctrl-C) in 0 turns" in words
    assert "kept: nothing of this session (no turn was completed); the next assist of user4 continues from the policy" in words


LOCK_WAIT = "60"
"""ASSISTLEARN_DB_TIMEOUT of the tests below: how long a Ctrl-C took to act while a turn waited for
the database's lock (then the session stopped on "in use by another process", exit 2, no summary)."""


def test_ctrl_c_while_a_turn_waits_for_the_database_acts_at_once(work, monkeypatch) -> None:
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", LOCK_WAIT)
    child = assist(work, "--max-turns", "400")
    holder = sqlite3.connect(work / "behaviors.db", isolation_level=None)  # another process's write lock
    lines, locked, acted = [], False, math.inf
    try:
        for line in child.stdout:
            lines.append(line)
            if line.startswith("turn   2"):
                holder.execute("BEGIN IMMEDIATE")  # turn 3 will wait for it
                locked = True
            elif locked and line.startswith("[face]"):  # turn 3 shown: it waits to be stored
                time.sleep(2)
                sent = time.monotonic()
                child.send_signal(signal.SIGINT)
                break
        for line in child.stdout:  # the summary, as for any Ctrl-C
            lines.append(line)
            if line.startswith("kept: "):
                acted = time.monotonic() - sent
        rest, stderr = child.communicate(timeout=120)
    finally:
        holder.close()
        child.kill()
    stdout = "".join(lines) + rest
    assert child.returncode == 130, stderr
    assert acted < 5, acted  # the turn's wait is in slices of WAIT_SLICE: it was all of LOCK_WAIT
    words = " ".join(stdout.split())
    assert "user4: interrupted (Ctrl-C) in 2 turns" in words and "kept: the 2 completed turns of this session" in words
    (log,) = sorted((work / "sessions").glob("*.jsonl"))
    record = read_log(log)
    assert record["n_turns"] == 2 and record["unsaved_turn"]["turn"] == 3  # shown, answered, never stored
    assert stored(work)[:2] == (2, 1)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc to see the process open the repository")
def test_ctrl_c_while_the_repository_waits_to_be_read_acts_at_once(work, monkeypatch) -> None:
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", LOCK_WAIT)
    repository = work / "behaviors.db"
    holder = sqlite3.connect(repository, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")  # no reader either: assist waits as it opens the repository
    try:
        child = assist(work)
        fds = Path(f"/proc/{child.pid}/fd")
        deadline = time.monotonic() + 120
        while child.poll() is None and time.monotonic() < deadline and \
                not any(fd.resolve() == repository.resolve() for fd in fds.iterdir()):
            time.sleep(0.1)
        time.sleep(1)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=120)
        acted = time.monotonic() - sent
    finally:
        holder.close()
    assert child.returncode == 130 and stderr.strip() == "interrupted", stderr
    assert acted < 15, acted  # to the process's end, its interpreter's shutdown (seconds) included
    assert not list((work / "sessions").glob("*.jsonl"))


def test_sqlalchemys_own_error_log_stays_off_the_console() -> None:
    # A Ctrl-C during a query makes SQLAlchemy log "Error closing cursor" with a traceback through
    # its pool's logger (seen once in a full run of the suite). The command line gives its loggers
    # a handler, so Python's last resort no longer prints such a record to stderr.
    script = (
        "import logging, assistlearn.cli\n"
        "try:\n"
        "    raise RuntimeError('cursor already closed')\n"
        "except RuntimeError:\n"
        "    logging.getLogger('sqlalchemy.pool.impl.QueuePool').error('Error closing cursor', exc_info=True)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    assert done.stderr == ""
