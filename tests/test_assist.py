"""The closed assistance loop: sessions, resuming, typed states, interruption."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from assistlearn.activities import load_activity
from assistlearn.agents.qlearning import QLearningUCB
from assistlearn.cli import app
from assistlearn.robot.assist import SimulatedUser, TypedUser, Workspace, run_session
from assistlearn.robot.backends import make_robot
from assistlearn.users import load_profile


@pytest.fixture(scope="module")
def tea():
    return load_activity("tea-making")


@pytest.fixture(scope="module")
def prepared(tea, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("assist")
    repo, _ = Workspace(folder, tea).prepare(seed=0)
    repo.close()
    return folder


def fresh(prepared: Path, target: Path) -> Path:
    target.mkdir()
    for name in ("behaviors.db", "cart.skops"):
        shutil.copy(prepared / name, target / name)
    return target


def session(folder: Path, tea, user: str, seed: int, **kw) -> dict:
    robot = make_robot("console", stream=io.StringIO())
    with robot:
        return run_session(Workspace(folder, tea), user, SimulatedUser(tea, load_profile(user), seed), robot, seed=seed, **kw)


def test_a_session_completes_the_activity_and_logs_every_turn(prepared, tea, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    log = tmp_path / "log.json"
    record = session(folder, tea, "user4", 0, log=log)
    assert record["completed"] and record["n_turns"] == len(record["turns"]) >= 12
    turn = record["turns"][0]
    assert turn["state"] == {"step": "invite", "functioning": "focused", "activity": "idle"}
    assert set(turn["behavior"]) == {"behavior", "speech", "movement"} and turn["utterance"]
    assert log.exists() and (folder / "policies" / "user4.npz").exists()


def test_the_second_session_resumes_and_needs_fewer_turns(prepared, tea, tmp_path) -> None:
    first, second = [], []
    for seed in range(4):
        folder = fresh(prepared, tmp_path / f"w{seed}")
        a = session(folder, tea, "user2", seed)
        stored = QLearningUCB.load(folder / "policies" / "user2.npz")
        b = session(folder, tea, "user2", seed + 100)
        assert b["episodes_before"] == 1 and stored.episodes == 1
        first.append(a["n_turns"])
        second.append(b["n_turns"])
    assert np.mean(second) < np.mean(first), (first, second)


def test_an_interrupted_session_keeps_the_policy_of_the_last_completed_turn(prepared, tea, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    seen = []

    def stop_at_five(turn: dict) -> None:
        seen.append(turn)
        if turn["turn"] == 5:
            snapshot.append((folder / "policies" / "user1.npz").read_bytes())
            raise KeyboardInterrupt

    snapshot: list[bytes] = []
    with pytest.raises(KeyboardInterrupt):
        session(folder, tea, "user1", 0, on_turn=stop_at_five)
    stored = QLearningUCB.load(folder / "policies" / "user1.npz")
    assert int(stored.counts.sum()) == 5
    assert (folder / "policies" / "user1.npz").read_bytes() == snapshot[0]


def test_typed_states_reject_unknown_names_and_ask_again(tea) -> None:
    answers = iter(["focussed completed", "focused", "focused completed"])
    told: list[str] = []
    user = TypedUser(tea, ask=lambda prompt: next(answers), tell=told.append)
    state = user.reset()
    nxt, reward, done = user.respond(state, 0)
    assert tea.state_names(nxt) == {"step": "faucet_on", "functioning": "focused", "activity": "completed"}
    assert reward == 0.0 and not done
    assert len(told) == 2 and "focussed" in told[0]


def test_cli_assist_prints_each_turn(prepared, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    result = CliRunner().invoke(app, ["assist", "--user", "user4", "--seed", "0", "--out", str(folder)])
    assert result.exit_code == 0, result.output
    assert "turn   1  invite/focused/idle -> invite" in result.output
    assert "completed the activity" in result.output
    bad = CliRunner().invoke(app, ["assist", "--user", "nobody", "--out", str(folder)])
    assert bad.exit_code == 2 and "nobody" in bad.output
