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
