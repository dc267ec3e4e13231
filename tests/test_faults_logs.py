"""A killed ``assist`` leaves in its session log exactly the turns it left in the repository.

A real ``assistlearn assist`` SIGKILLs itself at a chosen point (as ``test_faults_server``'s
children do): inside a turn's transaction, or half-way through writing a turn's line of the log.
The log is read back as the resident page reads it (:func:`~assistlearn.robot.session_log.read_log`).
"""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from assistlearn.robot.session_log import SessionLog, TornLogWarning, read_log
from assistlearn.web.residents import session_logs
from assist_support import work  # noqa: F401 (a fixture)
from cli_support import assert_ok, run

KILLER = """
import os, signal, sys
from sqlalchemy import event
from sqlalchemy.engine import Engine
from assistlearn.robot.session_log import SessionLog
point, count = sys.argv[1], int(sys.argv[2])
seen = []

@event.listens_for(Engine, "after_cursor_execute")
def after(conn, cursor, statement, *_args):
    if point != "log" and statement.startswith(point):
        seen.append(statement)
        if len(seen) == count:
            os.kill(os.getpid(), signal.SIGKILL)

write = SessionLog.write
def torn(self, kind, data):
    if point == "log" and kind == "turn":
        seen.append(kind)
        if len(seen) == count:  # half of the line, then killed
            line = (__import__("json").dumps({kind: data}) + "\\n").encode()
            os.write(self._fd, line[: len(line) // 2])
            os.kill(os.getpid(), signal.SIGKILL)
    write(self, kind, data)
SessionLog.write = torn

from assistlearn.cli import app
app(sys.argv[3:], prog_name="assistlearn")
"""




def killed_assist(work: Path, point: str, count: int, *more: str) -> None:
    argv = [sys.executable, "-c", KILLER, point, str(count), "assist", "--user", "user4", "--out", str(work), *more]
    child = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert child.returncode == -9, child.stderr


def stored(work: Path) -> set[tuple[str, int]]:
    """(session, turn number) of every turn in the repository."""
    conn = sqlite3.connect(work / "behaviors.db")
    try:
        return set(conn.execute("SELECT session, number FROM turns").fetchall())
    finally:
        conn.close()


def logged(work: Path) -> tuple[list[dict], set[tuple[str, int]]]:
    records = [read_log(p) for p in sorted((work / "sessions").glob("*.jsonl"))]
    assert all(r is not None for r in records)
    return records, {(r["session"], t["turn"]) for r in records for t in r["turns"]}


def test_a_session_killed_inside_a_turn_logs_exactly_the_stored_turns(work) -> None:
    # The 8th turn's row: the first session's 5 turns and the second's first 2 are committed.
    killed_assist(work, "INSERT INTO turns", 8, "--sessions", "2", "--max-turns", "5")
    records, turns = logged(work)
    assert turns == stored(work) and len(turns) == 7
    first, second = records if records[0]["n_turns"] == 5 and records[0]["policy"] else records[::-1]
    assert not first["interrupted"] and first["n_turns"] == len(first["turns"]) == 5
    assert second["interrupted"] and not second["completed"] and second["n_turns"] == len(second["turns"]) == 2
    assert second["user"] == "user4" and "policy" not in second  # no end line: what its turns say
    assert_ok(run("assist", "--user", "user4", "--out", work, "--max-turns", "3"))  # the next session goes on
    assert logged(work)[1] == stored(work) and len(stored(work)) == 10


def test_a_line_cut_off_by_a_kill_is_left_out_with_a_warning(work) -> None:
    killed_assist(work, "log", 3, "--max-turns", "10")
    (path,) = (work / "sessions").glob("*.jsonl")
    assert not path.read_text(encoding="utf-8").endswith("\n")
    with pytest.warns(TornLogWarning, match="cut off"):
        record = read_log(path)
    # The third turn was stored, then killed writing its line: the log has the two before it.
    assert [t["turn"] for t in record["turns"]] == [1, 2] and record["interrupted"]
    assert {(record["session"], n) for n in (1, 2, 3)} == stored(work)
    with pytest.warns(TornLogWarning):  # the resident page's reading: no error
        assert [r["session"] for _, r in session_logs(work, "tea-making")["user4"]] == [record["session"]]


def test_a_log_of_an_earlier_version_is_read_as_it_was(tmp_path) -> None:
    old = {"user": "rose", "activity": "tea-making", "turns": [{"turn": 1, "reward": 1.0}], "interrupted": False,
           "completed": True, "n_turns": 1}
    (tmp_path / "sessions").mkdir()
    (tmp_path / "sessions" / "rose-20240101T000000Z-abcdef.json").write_text(json.dumps(old, indent=2))
    with SessionLog(tmp_path / "sessions" / "rose-20250101T000000Z-abcdef.jsonl") as log:
        log.write("start", {"user": "rose", "activity": "tea-making"})
    found = [r for _, r in session_logs(tmp_path, "tea-making")["rose"]]
    assert found[0] == old and found[1]["turns"] == [] and found[1]["interrupted"]


def test_a_fifo_or_folder_named_like_a_log_is_passed_over_not_waited_on(tmp_path) -> None:
    import os
    import threading

    (tmp_path / "sessions").mkdir()
    with SessionLog(tmp_path / "sessions" / "rose-20250101T000000Z-abcdef.jsonl") as log:
        log.write("start", {"user": "rose", "activity": "tea-making"})
    os.mkfifo(tmp_path / "sessions" / "rose-20250102T000000Z-abcdef.jsonl")
    (tmp_path / "sessions" / "rose-20250103T000000Z-abcdef.jsonl").mkdir()
    found = []
    reader = threading.Thread(target=lambda: found.append(session_logs(tmp_path, "tea-making")), daemon=True)
    reader.start()
    reader.join(10)  # the residents page's reading: it waited for a writer to the FIFO for ever
    assert not reader.is_alive()
    assert [p.name for p, _ in found[0]["rose"]] == ["rose-20250101T000000Z-abcdef.jsonl"]


def test_a_log_is_named_jsonl(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"\.jsonl"):
        SessionLog(tmp_path / "log.json")
