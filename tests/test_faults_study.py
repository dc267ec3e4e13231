"""``study`` killed part-way, run twice at once, or asked for more than memory holds.

A real ``assistlearn study`` runs in a subprocess over a folder that holds a complete
earlier study (the session's, copied), and is SIGKILLed at several points: the folder
then holds the earlier outputs, byte for byte. A second study on the same folder is
refused with one line; a study that cannot fit in memory is refused before the folder
is touched (that one in-process: no process is the point of it).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_support import assert_user_error, run, snapshot

from assistlearn._outputs import COMPLETE, MANIFEST, recover, staged_outputs


def study_process(out: Path, *more: str) -> subprocess.Popen:
    argv = [sys.executable, "-m", "assistlearn", "study", "--out", str(out), "--episodes", "40", "--runs", "1", *more]
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


def outputs(out: Path) -> dict[str, str]:
    """The study's outputs: what a user sees (not the hidden work folders of runs)."""
    return {k: v for k, v in snapshot(out).items() if not k.startswith(".")}


def work_folders(out: Path) -> list[Path]:
    return list(out.glob(".study-*.tmp"))


@pytest.fixture
def earlier(study, tmp_path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(study[0], out)
    return out


def wait_for_work(out: Path, proc: subprocess.Popen, timeout: float = 30) -> None:
    """Until the run holds the folder: its own work folder is there (and any stale one gone)."""
    deadline = time.monotonic() + timeout
    while [p.name for p in work_folders(out)] in ([], [".study-stale.tmp"]):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.05)


@pytest.mark.parametrize("after", [0.0, 2.0, 5.0])
def test_a_killed_study_leaves_the_earlier_outputs_whole(earlier, after) -> None:
    before = outputs(earlier)
    (earlier / ".study-stale.tmp").mkdir()  # a killed run's leftovers: the next run removes them
    (earlier / ".study-stale.tmp" / "results.json").write_text("{}")
    proc = study_process(earlier)
    wait_for_work(earlier, proc)
    time.sleep(after)  # building the repository, cross-validating, learning
    assert proc.poll() is None, "the study ended before it was killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert outputs(earlier) == before
    assert not (earlier / ".study-stale.tmp").exists()


def test_a_second_study_on_the_folder_is_refused(earlier) -> None:
    before = outputs(earlier)
    first = study_process(earlier)
    try:
        wait_for_work(earlier, first)
        os.kill(first.pid, signal.SIGSTOP)  # holding the folder, without taking the CPU the second needs
        second = study_process(earlier)
        _, stderr = second.communicate(timeout=30)
        assert second.returncode == 2, stderr
        (line,) = stderr.strip().splitlines()
        assert line.startswith("error: ") and "in use by another process" in line and str(earlier) in line
    finally:
        first.kill()
        first.wait(timeout=10)
    assert outputs(earlier) == before


def test_a_study_too_big_for_memory_is_refused_before_it_starts(earlier, tmp_path) -> None:
    before = outputs(earlier)
    for out in (earlier, tmp_path / "new"):
        line = assert_user_error(run("study", "--out", out, "--episodes", "1000000000", "--runs", "1", within=60),
                                 "GB", "--episodes")
    assert outputs(earlier) == before and not work_folders(earlier)
    assert not (tmp_path / "new").exists()


def test_a_run_killed_while_moving_its_outputs_in_is_completed(tmp_path) -> None:
    """Past ``.complete`` a run's outputs are all written: the next run moves the rest in (each
    subfolder's manifest, written before ``.complete``, still names every file of the run)."""
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "old.png").write_text("old")
    (out / "figures" / MANIFEST).write_text(json.dumps(["old.png"]))  # an earlier run's
    (out / "figures" / "mine.txt").write_text("mine")  # the user's: no run wrote it
    (out / "results.json").write_text('{"config": {}}')  # an earlier run's
    work = out / ".study-killed.tmp"
    (work / "figures").mkdir(parents=True)
    (work / "figures" / "new.png").write_text("new")
    (work / "figures" / MANIFEST).write_text(json.dumps(["new.png", "moved.png"]))
    (out / "figures" / "moved.png").write_text("new")  # moved in before the kill
    (work / "results.json").write_text("new")
    (work / COMPLETE).touch()
    (out / "curves.json").write_text("new")  # moved in before the kill
    recover(out)
    assert sorted(outputs(out)) == ["curves.json", f"figures/{MANIFEST}", "figures/mine.txt", "figures/moved.png",
                                    "figures/new.png", "results.json"]
    assert (out / "results.json").read_text() == "new" and not work_folders(out)
    assert sorted(json.loads((out / "figures" / MANIFEST).read_text())) == ["moved.png", "new.png"]
    incomplete = out / ".study-other.tmp"
    incomplete.mkdir()
    (incomplete / "results.json").write_text("half")
    recover(out)
    assert (out / "results.json").read_text() == "new" and not work_folders(out)


def test_a_run_keeps_the_files_the_user_put_in_its_subfolders(tmp_path) -> None:
    """``models/`` of a study already there (an older version's: no manifest) takes the new
    ``cart.skops``; a file of the user's beside it stays, byte for byte (the folder used to be
    replaced whole)."""
    out = tmp_path / "out"
    (out / "models").mkdir(parents=True)
    (out / "models" / "cart.skops").write_text("old")
    (out / "models" / "my-notes.txt").write_text("mine")
    (out / "results.json").write_text('{"config": {}}')  # what says a run wrote the folder
    with staged_outputs(out, "study") as work:
        (work / "models").mkdir()
        (work / "models" / "cart.skops").write_text("new")
        (work / "results.json").write_text("new")
    assert (out / "models" / "my-notes.txt").read_text() == "mine"
    assert (out / "models" / "cart.skops").read_text() == "new" and not work_folders(out)
    assert sorted(outputs(out)) == [f"models/{MANIFEST}", "models/cart.skops", "models/my-notes.txt", "results.json"]
