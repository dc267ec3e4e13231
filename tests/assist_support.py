"""What the tests of ``assistlearn assist`` share: a prepared working folder (its repository and CART,
built once per worker: ``conftest.py``'s ``prepared``), a copy of it per test, and the process itself."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from assistlearn.activities import load_activity
from assistlearn.robot.workspace import Workspace

PREPARED = ("behaviors.db", "cart-tea-making.skops")
"""What a prepared tea-making working folder holds."""


def prepare(folder: Path) -> Path:
    """``folder`` made a working folder for tea-making (the simulated study's repository, the CART)."""
    repo, _ = Workspace(folder, load_activity("tea-making")).prepare(seed=0)
    repo.close()
    return folder


def working_copy(prepared: Path, target: Path) -> Path:
    """A copy of the ``prepared`` working folder at ``target``, private as ``assist`` makes one."""
    target.mkdir(mode=0o700)
    for name in PREPARED:
        shutil.copy(prepared / name, target / name)
    return target


@pytest.fixture
def work(prepared, tmp_path) -> Path:
    """This test's copy of the prepared working folder."""
    return working_copy(prepared, tmp_path / "work")


def assist_argv(out: Path, user: str | Path, *more: str) -> tuple[list[str], dict[str, str]]:
    """The command line and environment of ``assist --user USER --out OUT ...``, at 80 columns."""
    argv = [sys.executable, "-m", "assistlearn", "assist", "--user", str(user), "--out", str(out), *more]
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return argv, env | {"COLUMNS": "80"}


def assist_process(out: Path, user: str | Path, *more: str) -> subprocess.Popen:
    """``assist`` started, its standard streams pipes (its input one that nobody writes to), Ctrl-C
    (SIGINT) acted on as in a terminal: a test run a shell started in the background (without job
    control: CI, ``make test &``) ignores SIGINT, and a child inherits that, so without resetting it
    the signal the tests send would be ignored."""
    argv, env = assist_argv(out, user, *more)
    return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
