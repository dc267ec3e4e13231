"""Two ``assist`` sessions for one user at once: every completed turn counts, no log is lost.

Real ``assistlearn assist`` processes run side by side in one working folder (the
study's repository and CART copied in, so that neither builds them). Either both
sessions' turns are in the stored policy, or the second was refused with one line;
session logs never share a name, even after an earlier one is deleted (that one session
in-process, ``cli_support.run``: no second process is the point of it).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cli_support import assert_ok, run

from assistlearn.robot.session_log import read_log


def assist(out: Path, *more: str) -> subprocess.Popen:
    argv = [sys.executable, "-m", "assistlearn", "assist", "--user", "user4", "--out", str(out), "--max-turns", "40", *more]
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    stdout, stderr = proc.communicate(timeout=60)
    return proc.returncode, stdout, stderr


@pytest.fixture
def workspace(study, tmp_path) -> Path:
    out = tmp_path / "work"
    out.mkdir(mode=0o700)
    shutil.copy(study[0] / "behaviors.db", out / "behaviors.db")
    shutil.copy(study[0] / "models" / "cart.skops", out / "cart.skops")
    return out


def stored_turns(out: Path) -> int:
    from assistlearn.agents.stored import load_stored_agent
    from assistlearn.repository import Repository

    with Repository(out / "behaviors.db", create=False) as repo:
        return load_stored_agent(repo, "user4", "tea-making")[1].turns


def logs(out: Path) -> list[Path]:
    return sorted((out / "sessions").glob("*.json*"))


def test_two_sessions_at_once_both_count_or_one_is_refused(workspace) -> None:
    results = [finish(p) for p in [assist(workspace, "--seed", "1"), assist(workspace, "--seed", "2")]]
    for code, _, stderr in results:
        if code != 0:
            assert code == 2, stderr
            (line,) = stderr.strip().splitlines()  # one clear line, no traceback
            assert line.startswith("error: ") and "in use by another process" in line and "user4" in line
    assert any(code == 0 for code, _, _ in results)
    finished = [read_log(p) for p in logs(workspace)]
    assert len(finished) == sum(code == 0 for code, _, _ in results)  # one log per session, none shared
    assert all(log["turns"] for log in finished)
    assert stored_turns(workspace) == sum(log["n_turns"] for log in finished)


def test_session_logs_never_overwrite_after_a_deletion(workspace) -> None:
    """Logs numbered "existing + 1" made a deletion hand an earlier log's name to the next session."""
    (workspace / "behaviors.db.building").write_bytes(b"left by a killed first run")
    sessions = workspace / "sessions"
    sessions.mkdir(mode=0o700)
    for n in (1, 2, 3):
        (sessions / f"user4-00{n}.json").write_text(json.dumps({"n_turns": 0, "turns": [n]}))
    (sessions / "user4-002.json").unlink()
    before = {p: p.read_bytes() for p in logs(workspace)}
    assert_ok(run("assist", "--user", "user4", "--out", workspace, "--max-turns", "40"))
    after = logs(workspace)
    assert all(p.read_bytes() == data for p, data in before.items())  # none overwritten
    (new,) = set(after) - set(before)
    assert read_log(new)["n_turns"] == stored_turns(workspace)
    assert not list(workspace.glob("*.building*"))  # the stale temporary is gone
