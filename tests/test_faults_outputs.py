"""``personalize`` and ``compare-learners`` killed part-way, run twice at once, asked for too much.

Like ``study`` (``test_faults_study.py``), each writes its outputs into a private
``.<kind>-*.tmp`` folder inside ``--out`` and moves them in whole. A real command
runs in a subprocess over a folder holding a complete earlier run and is SIGKILLed
at several points: the folder then holds the earlier outputs byte for byte, or (a
kill after every output was written) the next run moves the new ones in whole. A
second run on the folder is refused with one line; a run too big for memory, or
counts too big for the disk, are refused before anything is written. The outputs
name no absolute path, and every file is the owner's only.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_support import assert_ok, assert_user_error, run, snapshot

from assistlearn._outputs import COMPLETE, MANIFEST, recover

SMALL = ("--compliance", "1", "--episodes", "20", "--runs", "1")
COMMANDS = {
    # Long enough to be killed while it learns; the earlier run is a small one.
    "personalize": ("personalize", "--users", "user1,user4"),
    "compare": ("compare-learners", "--population", "user1,user4", "--learners", "paper"),
}
LONG = ("--episodes", "400", "--runs", "4")
ENDLESS = ("--episodes", "20000", "--runs", "50")  # killed long before it could end (5 runs end in a minute)


def command(kind: str, out: Path, *more: str) -> subprocess.Popen:
    argv = [sys.executable, "-m", "assistlearn", *COMMANDS[kind], "--out", str(out), *more]
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


@contextlib.contextmanager
def umask(mask: int):
    """The most permissive umask (say) for the block: what the outputs' own modes must not depend on."""
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def finish(proc: subprocess.Popen, timeout: float = 120) -> str:
    _, stderr = proc.communicate(timeout=timeout)
    return stderr


def outputs(out: Path) -> dict[str, str]:
    return {k: v for k, v in snapshot(out).items() if not k.startswith(".")}


def work_folders(out: Path, kind: str) -> list[Path]:
    return list(out.glob(f".{kind}-*.tmp"))


def wait_until(ready, proc: subprocess.Popen, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.01)


@pytest.fixture(scope="module")
def earlier(tmp_path_factory) -> dict[str, Path]:
    """A complete small run of each command, written under the most permissive umask."""
    outs = {kind: tmp_path_factory.mktemp(kind) / "out" for kind in COMMANDS}
    with umask(0o000):
        for kind, out in outs.items():  # in-process: the runs killed and refused below are the processes
            assert_ok(run(*COMMANDS[kind], "--out", out, *SMALL, "--seed", "7"))
    return outs


@pytest.fixture
def folder(earlier, request, tmp_path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(earlier[request.param], out)
    return out


@pytest.mark.parametrize(("folder", "at"), [("personalize", "start"), ("personalize", "writing"),
                                            ("compare", "learning"), ("compare", "writing")], indirect=["folder"])
def test_a_killed_run_leaves_the_earlier_outputs_or_the_new_ones_whole(folder, request, at) -> None:
    kind = request.node.callspec.params["folder"]
    before = outputs(folder)
    stale = folder / f".{kind}-stale.tmp"
    stale.mkdir()
    (stale / "results.json").write_text("{}")  # a killed run's leftovers: the next run removes them
    # Killed while learning: a run that cannot end first (a long one could, on a fast machine, and be
    # killed after moving its outputs in, its work folder gone: neither the old outputs nor complete).
    proc = command(kind, folder, *(ENDLESS if at == "learning" else LONG))
    wait_until(lambda: [p.name for p in work_folders(folder, kind)] not in ([], [stale.name]), proc)
    if at == "learning":
        time.sleep(1.5)
    elif at == "writing":  # the first output inside the run's own folder: figures are being written
        wait_until(lambda: any(any(w.iterdir()) for w in work_folders(folder, kind)), proc, timeout=120)
    try:
        os.kill(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=10)
    ended = proc.returncode == 0  # it finished before the kill: its outputs are all in
    assert not stale.exists()
    complete = ended or any((w / COMPLETE).exists() for w in work_folders(folder, kind))
    if not complete:
        assert outputs(folder) == before
    recover(folder)  # what the next run does first
    assert not work_folders(folder, kind)
    after = outputs(folder)
    assert after == before or (complete and sorted(after) == sorted(before) and after != before)


@pytest.mark.parametrize("folder", list(COMMANDS), indirect=True)
def test_a_second_run_on_the_folder_is_refused(folder, request) -> None:
    kind = request.node.callspec.params["folder"]
    before = outputs(folder)
    first = command(kind, folder, *ENDLESS)
    try:
        wait_until(lambda: bool(work_folders(folder, kind)), first)
        # It holds the folder (a flock): stopped, it keeps holding it without taking the CPU the
        # refused runs need.
        os.kill(first.pid, signal.SIGSTOP)
        for other in COMMANDS:  # the same command, or the other one on the same folder
            stderr = finish(command(other, folder, *SMALL))
            (line,) = stderr.strip().splitlines()
            assert line.startswith("error: in use by another process") and str(folder) in line, line
    finally:
        first.kill()
        first.wait(timeout=10)
    assert outputs(folder) == before


@pytest.mark.parametrize("folder", ["personalize"], indirect=True)
def test_a_run_keeps_the_files_the_user_put_among_its_figures(folder) -> None:
    """``figures/`` takes the run's figures one by one: a note of the user's there stays, and a figure
    the earlier run wrote and this one does not is removed (the folder used to be replaced whole)."""
    figures = folder / "figures"
    (figures / "notes.txt").write_text("mine\n")
    earlier = json.loads((figures / MANIFEST).read_text())
    (figures / "figure7_tree.png").write_text("an earlier run's")
    (figures / MANIFEST).write_text(json.dumps([*earlier, "figure7_tree.png"]))
    before = outputs(folder)
    result = run(*COMMANDS["personalize"], "--out", folder, *SMALL, "--seed", "8")
    assert_ok(result)
    assert "error" not in result.stderr, result.stderr
    after = outputs(folder)
    assert (figures / "notes.txt").read_text() == "mine\n" and not (figures / "figure7_tree.png").exists()
    assert sorted(json.loads((figures / MANIFEST).read_text())) == sorted(earlier)
    assert all(after[f"figures/{name}"] != before[f"figures/{name}"] for name in earlier)  # the new run's
    assert not work_folders(folder, "personalize") and not list(figures.glob(".*.tmp"))


def test_runs_too_big_are_refused_before_anything_is_written(tmp_path) -> None:
    cases = [
        ((*COMMANDS["personalize"], "--episodes", "1000000000"), "--episodes"),
        ((*COMMANDS["compare"], "--runs", str(10**12)), "--runs"),
        (("demos", "simulate", str(tmp_path / "d" / "d.jsonl"), "--demonstrators", str(10**9)), "--demonstrators"),
        (("users", "generate", "--kind", "global", "--n", str(10**15)), "--n"),
    ]
    for argv, option in cases:
        out = ("--out", str(tmp_path / "out")) if argv[0] != "demos" else ()
        assert_user_error(run(*argv, *out, within=60), "GB", option)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", list(COMMANDS))
def test_outputs_name_paths_within_the_folder_and_are_private(earlier, kind) -> None:
    out = earlier[kind]
    for path in out.rglob("*"):
        assert stat.S_IMODE(path.stat().st_mode) == (0o700 if path.is_dir() else 0o600), path
        if path.suffix in (".json", ".html"):
            assert str(out.parent) not in path.read_text(encoding="utf-8"), path  # no absolute path
    results = json.loads((out / ("results.json" if kind == "personalize" else "compare.json")).read_text())
    assert results["config"]["users"] == ["user1", "user4"]


def test_study_outputs_and_sim_replays_are_private(study, tmp_path) -> None:
    """The study's models, figures and report, and the sim robot's GIF of a session: 0600, folders 0700."""
    out = study[0]
    assert (out / "models" / "cart.skops").exists()
    for path in [out, *out.rglob("*")]:
        assert stat.S_IMODE(path.stat().st_mode) == (0o700 if path.is_dir() else 0o600), path
    work = tmp_path / "assist"
    with umask(0o000):
        assert_ok(run("assist", "--user", "user4", "--robot", "sim", "--max-turns", "2", "--out", work))
    gifs = list(work.rglob("*.gif"))
    assert gifs and all(stat.S_IMODE(g.stat().st_mode) == 0o600 for g in gifs), gifs
    assert all(stat.S_IMODE(d.stat().st_mode) == 0o700 for d in [work, *work.rglob("*")] if d.is_dir())


def test_a_failed_run_leaves_no_folder_it_made(tmp_path) -> None:
    """A study refused for its input removes the ``--out`` folders it created; one that was there
    before stays, as it was."""
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{bad\n")
    assert_user_error(run("study", "--out", tmp_path / "new" / "out", "--demos", bad), bad, "line 1")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.jsonl"]
    (tmp_path / "old").mkdir()
    assert_user_error(run("study", "--out", tmp_path / "old", "--demos", bad), bad)
    assert list((tmp_path / "old").iterdir()) == []


def test_an_output_that_cannot_be_written_is_named_as_given(tmp_path) -> None:
    """An ``--out`` below a file: the line names the file asked for (not a hidden temporary one)
    and says what is wrong in words, not as Python's ``[Errno 20]``."""
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    line = assert_user_error(run("users", "generate", "--kind", "global", "--n", "1", "--out", blocker), blocker)
    assert line == f"error: {blocker}: not a folder (a file is there)"  # the folder, not the file to go in it


def test_an_out_folder_that_is_a_file_is_named_as_given(tmp_path) -> None:
    """``personalize --out FILE``: the line names the file, not the hidden folder the run would make in it."""
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    line = assert_user_error(run("personalize", "--users", "user1", "--compliance", "1.0", "--episodes", 20,
                                 "--runs", 1, "--out", blocker), blocker)
    assert line == f"error: {blocker}: not a folder (a file is there)"


@pytest.mark.parametrize("code, status", [(errno.EROFS, 2), (errno.ENOSPC, 2), (errno.EIO, 1)])
def test_the_places_errors_are_one_line_and_others_a_bug(capsys, code, status) -> None:
    """A read-only file system or a full disk is where the user asked to write (one line, exit 2);
    another operating-system error keeps its traceback as a bug of ours (exit 1)."""
    import typer

    from assistlearn.cli._common import user_errors

    @user_errors
    def write():
        raise OSError(code, os.strerror(code), "/media/robot/out")

    with pytest.raises(typer.Exit) as exit:
        write()
    assert exit.value.exit_code == status
    err = capsys.readouterr().err
    if status == 2:
        assert err.strip().splitlines() == [f"error: /media/robot/out: {os.strerror(code)[0].lower()}{os.strerror(code)[1:]}"]
    else:
        assert "Traceback" in err and "bug in assistlearn" in err


def test_an_output_never_replaces_a_database(tmp_path, demos_file) -> None:
    db = tmp_path / "behaviors.db"
    assert run("repo", "import", demos_file, "--db", db).exit_code == 0
    before = db.read_bytes()
    for args in (("demos", "simulate", db),
                 ("ingest", "skeleton", Path(__file__).parents[1] / "examples" / "track.csv", "--out", db)):
        line = assert_user_error(run(*args), db)  # each replaced the repository with its output
        assert line == (f"error: {db}: is a database (a repository?), which no output of assistlearn replaces: "
                        "give another file name")
    # repo export onto the repository it reads is refused as an output over its own input, first
    assert "would overwrite the input" in assert_user_error(run("repo", "export", db, "--db", db), db)
    assert db.read_bytes() == before and run("repo", "list", "--db", db).exit_code == 0
    fifo = tmp_path / "out.jsonl"  # as root, `repo export /dev/full` put the export in place of the device
    os.mkfifo(fifo)
    assert "not a regular file (a device, a FIFO or a link to one)" in assert_user_error(
        run("repo", "export", fifo, "--db", db), fifo)
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    # a folder given as the file: named as given, not as the hidden temporary file beside it
    assert assert_user_error(run("repo", "export", tmp_path, "--db", db)) == f"error: {tmp_path}: is a directory"
