"""assistlearn replay: one demonstration shown on the robot backends."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from assistlearn.activities import load_activity
from assistlearn.cli import app
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import label_demonstrations
from assistlearn.repository import Repository

RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})


@pytest.fixture(scope="module")
def repo_file(tmp_path_factory) -> tuple[Path, str]:
    tea = load_activity("tea-making")
    demos, _ = label_demonstrations(simulate_study(tea, StudyConfig(seed=3, n_demonstrators=2)), activity=tea)
    path = tmp_path_factory.mktemp("repo") / "behaviors.db"
    with Repository(path) as repo:
        repo.import_demonstrations(demos)
    demo = next(d for d in demos if d.usable and d.utterances)
    return path, demo.id


def test_replay_on_the_console_says_and_moves(repo_file) -> None:
    db, demo_id = repo_file
    result = RUNNER.invoke(app, ["replay", demo_id, "--db", str(db)])
    assert result.exit_code == 0, result.output
    assert "[say]" in result.output and "[arms]" in result.output


def test_replay_as_a_gif(repo_file, tmp_path) -> None:
    db, demo_id = repo_file
    out = tmp_path / "demo.gif"
    result = RUNNER.invoke(app, ["replay", demo_id, "--db", str(db), "--robot", "sim", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_replay_of_an_unknown_demonstration(repo_file) -> None:
    db, _ = repo_file
    result = RUNNER.invoke(app, ["replay", "nosuch", "--db", str(db)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert "nosuch" in result.output and str(db) in result.output.replace("\n", "")


@pytest.mark.parametrize("robot", ["console", "sim", "rosbag"])
def test_replay_of_a_rate_stored_before_rates_were_checked_is_one_line(repo_file, tmp_path, robot) -> None:
    import shutil
    import sqlite3

    db, demo_id = repo_file
    old = tmp_path / "old.db"
    shutil.copy(db, old)
    with sqlite3.connect(old) as conn:  # as `repo import` stored it before: 1e-300 Hz, then a traceback
        conn.execute("UPDATE demonstrations SET rate_hz = 1e-300 WHERE id = ?", (demo_id,))
    out = tmp_path / "replay"
    result = RUNNER.invoke(app, ["replay", demo_id, "--db", str(old), "--robot", robot, "--out", str(out)])
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    line = result.output.replace("\n", "")
    assert f"{old}: record {demo_id}: field 'rate_hz'" in line and "1e-300" in line
    assert not out.exists() and "[arms]" not in result.output  # refused before the robot starts
