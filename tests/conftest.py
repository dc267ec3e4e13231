"""Shared fixtures: a tiny two-step activity, a user whose optimum is computable by hand, tea-making.

And what the tests of the ``assistlearn`` command (``test_cli.py``, ``test_cli_study.py``)
share: the study run in the background, simulated demonstrations, a corrupt database.

``make test`` runs the suite on every core (pytest-xdist, ``--dist loadgroup``): the tests of
one module run in one worker, so a module's fixtures are built once, and so do every test of
the study and ``test_cli.py``, which starts it (one study per run).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from assistlearn.activities import Activity, load_activity
from assistlearn.states import MovementLabel, SpeechLabel
from assistlearn.users import Profile, UserModel


def pytest_sessionstart(session) -> None:
    """Run in parallel, compile the trainer before the workers start if Numba's cache is cold (a
    fresh clone): otherwise each worker, and each command they start meanwhile, compiles it (about 50 s)."""
    if hasattr(session.config, "workerinput") or not session.config.getoption("numprocesses", None):
        return
    from assistlearn import _numba_cache

    _numba_cache.drop_stale()
    if not any((_numba_cache._ROOT / "agents" / "__pycache__").glob("_kernel.*.nbi")):
        from assistlearn.experiments.warmup import compile_learners

        compile_learners(load_activity("tea-making"))


STUDY_GROUP = "study"
"""The xdist group of the tests that read the background study, and of ``test_cli.py`` (which starts it)."""


LONGEST_FIRST = (STUDY_GROUP, "test_site_robots.py", "test_faults_outputs.py", "test_web_browser.py",
                 "test_faults_ctrl_c.py", "test_web_restart.py", "test_faults_server.py", "test_first_hour.py",
                 "test_assist.py", "test_faults_study.py", "test_faults_names.py", "test_repository.py")
"""The groups that take longest (measured in session 21, after its in-process runs), handed to the
workers first, the rest after them in file order: xdist's own order (most tests first) left a few
long, short-listed modules to one worker at the end while the other waited. A group missing here
only starts later."""


def _group(item) -> str:
    study = "study_process" in item.fixturenames or item.path.name == "test_cli.py"
    return STUDY_GROUP if study else item.path.name


def pytest_configure(config) -> None:
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False  # the groups go out in the order of the items (below)


def pytest_collection_modifyitems(items) -> None:
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))
    rank = {group: i for i, group in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(_group(item), len(LONGEST_FIRST)))  # stable: file order within


TINY_ACTIVITY = """\
name: tiny
behaviors:
  - {id: do_a, name: Instruct step a}
  - {id: do_b, name: Instruct step b}
  - {id: fix, name: Help a user who is not focused}
steps:
  - {id: a, behavior: do_a, action: do a}
  - {id: b, behavior: do_b, action: do b}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {functioning: any}
    behavior: fix
start: {step: a, functioning: focused, activity: idle}
"""


@pytest.fixture(scope="session")
def tiny_activity(tmp_path_factory) -> Activity:
    """Two steps ``a`` -> ``b`` (terminal); 50 states, 27 labeled behaviors.

    The appropriate behavior is the step's own when focused and ``fix`` otherwise.
    """
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(TINY_ACTIVITY, encoding="utf-8")
    return load_activity(path)


@pytest.fixture(scope="session")
def tiny_model(tiny_activity):
    """``tiny_model(c)``: a noiseless user who complies with probability ``c``.

    Shown the appropriate behavior with assertive speech and high movement, the
    user is focused and completes the step with probability ``c``; with anything
    else, or otherwise, the user gets distracted and idles (reward -0.4). Every
    functioning state of a step is then worth the same, so the optimum has a
    closed form (see ``test_mdp``).
    """

    def build(compliance: float) -> UserModel:
        profile = Profile(
            name="tiny-user",
            preferred_speech=SpeechLabel.ASSERTIVE,
            preferred_movement=MovementLabel.HIGH,
            compliance=compliance,
            partial_success={"speech_only": 0.0, "movement_only": 0.0},
            lapse={"distracted": 1.0, "memory_lapse": 0.0, "misjudgment": 0.0, "apathetic": 0.0},
            persistence=0.0,
            noise=0.0,
        )
        return UserModel.build(tiny_activity, profile)

    return build


@pytest.fixture(scope="module")
def tea() -> Activity:
    """The bundled tea-making activity, loaded once per module."""
    return load_activity("tea-making")


# -- the assistlearn command: what test_cli.py and test_cli_study.py share ---------------
# cli_support (typer, the whole command) is imported in the fixtures, not here, so that
# a run without the command's tests does not load it.


@pytest.fixture(scope="session")
def study_process(tmp_path_factory):
    """Start ``assistlearn study --out DIR --episodes 30 --runs 1``; yield (DIR, process, log folder).

    The study runs through the real entry point (``python -m assistlearn``) in a
    subprocess, once per session, started the first time a test asks for it:
    ``test_cli.py`` asks before its first test when the run will need the study, so
    that its quick tests run while the study works; ``study`` waits for it.
    """
    from cli_support import EPISODES, RUNNER

    out, logs = tmp_path_factory.mktemp("study"), tmp_path_factory.mktemp("study-logs")
    argv = [sys.executable, "-m", "assistlearn", "study", "--out", str(out), "--episodes", str(EPISODES), "--runs", "1"]
    # Files, not pipes: nobody reads the output until the study is needed.
    with open(logs / "stdout", "wb") as stdout, open(logs / "stderr", "wb") as stderr:
        env = {k: v for k, v in os.environ.items() if k not in RUNNER.env}
        proc = subprocess.Popen(argv, stdout=stdout, stderr=stderr, env=env)
    yield out, proc, logs
    if proc.poll() is None:  # the run ended before a test waited for it (-x, Ctrl-C)
        proc.kill()
        proc.wait()


@pytest.fixture(scope="session")
def study(study_process):
    """The finished study: (DIR, its stdout, results.json)."""
    out, proc, logs = study_process
    proc.wait(timeout=600)
    stderr = (logs / "stderr").read_text(encoding="utf-8")
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    stdout = (logs / "stdout").read_text(encoding="utf-8")
    return out, stdout, json.loads((out / "results.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="session")
def prepared(tmp_path_factory) -> Path:
    """A prepared tea-making working folder (``assist_support.prepare``), built once per worker; tests
    work on copies of it (``assist_support.work``)."""
    from assist_support import prepare

    return prepare(tmp_path_factory.mktemp("prepared"))


@pytest.fixture(scope="session")
def demos_file(tmp_path_factory) -> Path:
    """A small simulated study (2 demonstrators) written by ``demos simulate``."""
    from cli_support import assert_ok, run

    path = tmp_path_factory.mktemp("demos") / "demos.jsonl"
    assert_ok(run("demos", "simulate", path, "--demonstrators", 2, "--seed", 3))
    return path


@pytest.fixture
def corrupt_db(tmp_path) -> Path:
    """8 KiB of random bytes where a repository is expected."""
    path = tmp_path / "corrupt.db"
    path.write_bytes(np.random.default_rng(0).bytes(8192))
    return path


# -- the repository's back ends: SQLite, and a PostgreSQL server of the tests' own ---------


@pytest.fixture(scope="session")
def postgres():
    """A PostgreSQL server started once for the whole run (``pg_support``); stopped at the end."""
    from pg_support import PostgresServer

    server = PostgresServer()
    yield server
    server.close()


@pytest.fixture(params=["sqlite", "postgresql"])
def new_db(request, tmp_path):
    """``new_db()``: the URL of a new, empty database on the back end of the parameter.

    SQLite: a file in the test's folder; PostgreSQL: a new database on the session's server.
    """
    if request.param == "postgresql":
        return request.getfixturevalue("postgres").new_database
    files = iter(range(1_000_000))
    return lambda: f"sqlite:///{tmp_path / f'repository-{next(files)}.db'}"
