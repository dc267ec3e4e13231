"""The closed assistance loop: sessions, resuming, typed states, interruption."""

from __future__ import annotations

import io
import re
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli_support import said_lines

from assistlearn.agents.learners import learner_name
from assistlearn.cli import app
from assistlearn.agents.stored import load_stored_agent
from assistlearn.repository import Repository
from assistlearn.robot.display import SOURCES
from assistlearn.robot.assist import run_session
from assistlearn.robot.responders import SimulatedUser, TypedUser
from assistlearn.robot.workspace import Workspace
from assistlearn.robot.backends import make_robot
from assistlearn.robot.session_log import read_log
from assistlearn.users import load_profile


def fresh(prepared: Path, target: Path) -> Path:
    target.mkdir()
    for name in ("behaviors.db", "cart-tea-making.skops"):
        shutil.copy(prepared / name, target / name)
    return target


def session(folder: Path, tea, user: str, seed: int, **kw) -> dict:
    robot = make_robot("console", stream=io.StringIO())
    with robot:
        return run_session(Workspace(folder, tea), user, SimulatedUser(tea, load_profile(user), seed), robot, seed=seed, **kw)


def stored_policy(folder: Path, user: str):
    """The user's policy and its info, read from the workspace's repository."""
    with Repository(folder / "behaviors.db", create=False) as repo:
        return load_stored_agent(repo, user, "tea-making")


def stored_blob(folder: Path, user: str) -> bytes:
    with sqlite3.connect(folder / "behaviors.db") as conn:
        (blob,), = conn.execute("SELECT npz FROM policies WHERE user = ?", (user,)).fetchall()
    conn.close()
    return blob


def test_a_session_completes_the_activity_and_logs_every_turn(prepared, tea, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    log = tmp_path / "log.jsonl"
    record = session(folder, tea, "user4", 0, log=log)
    assert read_log(log) == record  # the log, line by line, is the session's record
    assert record["completed"] and record["n_turns"] == len(record["turns"]) >= 12
    turn = record["turns"][0]
    assert turn["state"] == {"step": "invite", "functioning": "focused", "activity": "idle"}
    assert set(turn["behavior"]) == {"behavior", "speech", "movement"} and turn["utterance"]
    # The policy is in the repository, not in a file.
    assert not (folder / "policies").exists() and sorted(p.name for p in folder.iterdir()) == [".locks", "behaviors.db", "cart-tea-making.skops"]
    agent, info = stored_policy(folder, "user4")
    assert (info.turns, info.sessions) == (record["n_turns"], 1) and agent.episodes == 1
    assert int(agent.counts.sum()) == record["n_turns"]
    assert record["policy"] == {"repository": str(folder / "behaviors.db"), "turns": record["n_turns"], "sessions": 1}


def test_the_log_says_where_the_words_and_the_gesture_came_from(prepared, tea, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    log = tmp_path / "log.jsonl"
    session(folder, tea, "user1", 2, log=log)
    turns = read_log(log)["turns"]
    with Repository(folder / "behaviors.db", create=False) as repo:
        for turn in turns:
            assert turn["source"] in SOURCES
            words, gesture = repo.get(turn["words"]), repo.get(turn["gesture"])
            b, step = turn["behavior"], turn["state"]["step"]
            assert words.behavior == gesture.behavior == b["behavior"]
            # Borrowed words are restated for the step (or a neutral sentence); its own are said as they were.
            assert (turn["wording"] == "as_demonstrated") == (words.step == step)
            assert (words.text == turn["utterance"]) or turn["wording"] != "as_demonstrated"
            assert (words.speech_label.value, gesture.movement_label.value) == (b["speech"], b["movement"])
            assert (words.step == step) == (turn["source"] != "other_step")
            assert (words.id == gesture.id) == (turn["source"] != "composed")


def test_the_second_session_resumes_and_needs_fewer_turns(prepared, tea, tmp_path) -> None:
    first, second = [], []
    for seed in range(4):
        folder = fresh(prepared, tmp_path / f"w{seed}")
        a = session(folder, tea, "user2", seed)
        stored, info = stored_policy(folder, "user2")
        b = session(folder, tea, "user2", seed + 100)
        assert b["episodes_before"] == 1 and stored.episodes == 1
        assert (info.turns, info.sessions) == (a["n_turns"], 1)
        assert stored_policy(folder, "user2")[1].sessions == 2
        assert b["policy"]["turns"] == a["n_turns"] + b["n_turns"]
        first.append(a["n_turns"])
        second.append(b["n_turns"])
    assert np.mean(second) < np.mean(first), (first, second)


def test_an_interrupted_session_keeps_the_policy_of_the_last_completed_turn(prepared, tea, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    seen = []

    def stop_at_five(turn: dict) -> None:
        seen.append(turn)
        if turn["turn"] == 5:
            snapshot.append(stored_blob(folder, "user1"))
            raise KeyboardInterrupt

    snapshot: list[bytes] = []
    with pytest.raises(KeyboardInterrupt):
        session(folder, tea, "user1", 0, on_turn=stop_at_five, log=tmp_path / "log.jsonl")
    stored, info = stored_policy(folder, "user1")
    assert int(stored.counts.sum()) == 5 and (info.turns, info.sessions) == (5, 1)
    assert stored_blob(folder, "user1") == snapshot[0]
    # The log keeps the completed turns and says the session was interrupted.
    log = read_log(tmp_path / "log.jsonl")
    assert log["interrupted"] and not log["completed"] and log["turns"] == seen and log["n_turns"] == 5


def test_typed_states_reject_unknown_names_and_ask_again(tea) -> None:
    answers = iter(["focussed completed", "focused", "focused completed"])
    told: list[str] = []
    user = TypedUser(tea, ask=lambda prompt: next(answers), tell=told.append)
    state = user.reset()
    assert told == ["after each behavior of the robot, type the user's state: " + TypedUser.valid_states()]
    nxt, reward, done = user.respond(state, 0)
    assert tea.state_names(nxt) == {"step": "faucet_on", "functioning": "focused", "activity": "completed"}
    assert reward == 0.0 and not done
    assert len(told) == 3 and "focussed" in told[1] and "two names" in told[2]
    # As the console shows a state (invite/focused/idle): the two names with a slash between.
    typed = TypedUser(tea, ask=lambda prompt: "Distracted/Idle", tell=told.append)
    nxt, reward, _ = typed.respond(typed.reset(), 0)
    assert tea.state_names(nxt) == {"step": "invite", "functioning": "distracted", "activity": "idle"}


def test_cli_assist_prints_each_turn(prepared, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    result = CliRunner().invoke(app, ["assist", "--user", "user4", "--seed", "0", "--out", str(folder)])
    assert result.exit_code == 0, result.output
    assert "turn   1  invite/focused/idle -> invite" in result.output
    summary = result.output[result.output.index("user4: completed the activity"):]
    assert f"policy in {folder / 'behaviors.db'} (" in " ".join(summary.split())  # wrapped, the path whole
    turns = re.split(r"\n(?=turn )", result.output[result.output.index("turn   1"):result.output.index(summary)])
    for entry in turns:  # a turn wraps under its number within 80 columns, its ids whole
        own = [x for x in entry.splitlines() if not x.startswith(("[", "started a new policy"))]  # not the robot's, nor the note
        assert all(len(x) <= 80 for x in own), entry
        line = " ".join(x.strip() for x in own)
        assert re.search(r'" \[(this_step|composed|other_step): (\S+|words \S+, gesture \S+)\] -> ', line), entry
    bad = CliRunner().invoke(app, ["assist", "--user", "nobody", "--out", str(folder)])
    assert bad.exit_code == 2 and "nobody" in bad.output


def counted(monkeypatch, owner, name: str) -> list[tuple]:
    """The arguments of every call of ``owner.name`` from now on, which still runs as it is."""
    real, calls = getattr(owner, name), []

    def spy(*args, **kw):
        calls.append(args)
        return real(*args, **kw)

    monkeypatch.setattr(owner, name, staticmethod(spy) if isinstance(owner, type) else spy)
    return calls


@pytest.mark.parametrize("tree", ["cart-tea-making.skops", "cart.skops"])  # the file's name now, and before
def test_cli_assist_opens_the_repository_and_reads_the_tree_once_for_all_its_sessions(prepared, tmp_path, monkeypatch,
                                                                                       tree) -> None:
    # The command prepared the folder, and each session prepared it again; and `ready` read a
    # folder's old cart.skops, which preparing read again: 3 openings and 3 (or 4) readings here.
    from assistlearn.lfd import CARTPolicy
    from assistlearn.repository import store

    folder = fresh(prepared, tmp_path / "w")
    if tree != "cart-tea-making.skops":
        (folder / "cart-tea-making.skops").rename(folder / tree)
    loads, opens = counted(monkeypatch, CARTPolicy, "load"), counted(monkeypatch, store, "open_engine")
    result = CliRunner().invoke(app, ["assist", "--user", "user4", "--out", str(folder), "--max-turns", "2",
                                      "--sessions", "2"])
    assert result.exit_code == 0, result.output
    assert result.output.count("user4: stopped at --max-turns in 2 turns") == 2
    assert [Path(path) for path, in loads] == [folder / tree]
    assert [Path(path) for path, in opens] == [folder / "behaviors.db"]


def _warnings(stderr: str) -> list[str]:
    # The warning lines, each with its hanging continuation joined back (cli_support.said_lines).
    return [line for line in said_lines(stderr) if line.startswith("warning: ")]


def test_a_session_too_short_for_the_best_help_says_so_before_its_first_turn(prepared, tmp_path) -> None:
    # user2 with the best help: 17.4 turns on average, std 2.8. A session of 3 (or 20) turns ran to
    # --max-turns without a word of it; 30 leave room.
    folder = fresh(prepared, tmp_path / "w")
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None, "COLUMNS": "400"})

    def warned(max_turns: int, *more: str) -> tuple[list[str], dict]:
        done = runner.invoke(app, ["assist", "--user", "user2", "--out", str(folder), "--max-turns", str(max_turns),
                                   *more], input="")
        assert done.exit_code == 0, done.output
        (log,) = [p for p in (folder / "sessions").glob("*.jsonl") if p not in seen]
        seen.append(log)
        return _warnings(done.stderr), read_log(log)

    seen: list[Path] = []
    (line,), record = warned(3)
    assert line == ("warning: even with the best help user2 takes 17 turns on average (std 3) to finish 'tea-making', "
                    "more than --max-turns 3: the session will likely stop before its end")
    beyond = record["beyond_max_turns"]
    assert beyond["message"] == line.removeprefix("warning: ") and beyond["max_turns"] == 3
    assert 17 < beyond["mean"] < 18 and 2 < beyond["std"] < 3
    (line,), record = warned(20)  # the mean fits, two deviations above it do not
    assert line.endswith("(std 3) to finish 'tea-making': --max-turns 20 may stop the session before its end")
    lines, record = warned(30)
    assert lines == [] and "beyond_max_turns" not in record
    # Three sessions in one run: said once (it was said before each of them), each log keeps it.
    done = runner.invoke(app, ["assist", "--user", "user2", "--out", str(folder), "--max-turns", "3",
                               "--sessions", "3"], input="")
    assert done.exit_code == 0 and len(_warnings(done.stderr)) == 1, done.output
    logs = [read_log(p) for p in (folder / "sessions").glob("*.jsonl") if p not in seen]
    seen.extend(p for p in (folder / "sessions").glob("*.jsonl") if p not in seen)
    assert len(logs) == 3 and all(log["beyond_max_turns"]["max_turns"] == 3 for log in logs)
    # A person at the keyboard is never checked (the end of input ends the session at its first question).
    lines, record = warned(3, "--interactive")
    assert lines == [] and "beyond_max_turns" not in record and record["ended"] == "end of input"


def test_cli_a_corrupt_stored_policy_is_one_clear_line(prepared, tmp_path) -> None:
    folder = fresh(prepared, tmp_path / "w")
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None})
    assert runner.invoke(app, ["assist", "--user", "user4", "--out", str(folder), "--max-turns", "2"]).exit_code == 0
    with sqlite3.connect(folder / "behaviors.db") as conn:
        conn.execute("UPDATE policies SET npz = ? WHERE user = 'user4'", (b"PK\x03\x04 not a zip",))
    conn.close()
    result = runner.invoke(app, ["assist", "--user", "user4", "--out", str(folder)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    message = " ".join(result.output.split())
    assert "behaviors.db: record user4/tea-making: field 'policies.npz': stored policy is corrupt" in message


def test_a_new_policy_uses_the_chosen_learner_and_a_stored_one_keeps_its_own(prepared, tmp_path) -> None:
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None})
    pooled, paper = fresh(prepared, tmp_path / "s"), fresh(prepared, tmp_path / "p")
    assert runner.invoke(app, ["assist", "--user", "user2", "--out", str(pooled), "--max-turns", "3"]).exit_code == 0
    assert runner.invoke(app, ["assist", "--user", "user2", "--out", str(paper), "--max-turns", "3", "--learner", "paper"]).exit_code == 0
    assert learner_name(stored_policy(pooled, "user2")[0].config) == "pooled"
    assert learner_name(stored_policy(paper, "user2")[0].config) == "paper"
    again = runner.invoke(app, ["assist", "--user", "user2", "--out", str(paper), "--max-turns", "3"])
    assert again.exit_code == 0 and "keeps its own learner (paper)" in " ".join(again.output.split())
    assert learner_name(stored_policy(paper, "user2")[0].config) == "paper"
    bad = runner.invoke(app, ["assist", "--user", "user2", "--out", str(paper), "--learner", "greedy"])
    assert bad.exit_code == 2 and "unknown learner 'greedy'" in bad.output


def test_a_drifting_user_is_met_in_the_phase_of_their_session(prepared, tea, tmp_path) -> None:
    # The user changes preferred labels from their 2nd episode (0-based 1): the second session
    # meets phase 1's tables, counted over sessions of the user, not per process.
    profile = tmp_path / "drifter.yaml"
    profile.write_text("name: drifter\npreferred: {speech: assertive, movement: high}\n"
                       "drift:\n- {from_episode: 1, preferred: {speech: other, movement: low}}\n")
    folder = fresh(prepared, tmp_path / "w")
    user = SimulatedUser(tea, load_profile(profile), seed=0)
    first = run_session(Workspace(folder, tea), "drifter", user, make_robot("console", stream=io.StringIO()), seed=0)
    assert first["user_episode"] == 0 and user.env.model.profile.preferred_speech.value == "assertive"
    second = run_session(Workspace(folder, tea), "drifter", user, make_robot("console", stream=io.StringIO()), seed=0)
    assert second["user_episode"] == 1 and user.env.model.profile.preferred_speech.value == "other"


def test_cli_a_profile_that_does_not_fit_the_activity_leaves_no_folder_and_no_log(prepared, tmp_path) -> None:
    # It was found only when the session's simulated user was built: after the repository and
    # the CART were built in the new folder, and an empty session log created.
    bad = tmp_path / "u.yaml"
    bad.write_text("name: u\npreferred: {speech: other, movement: low}\n"
                   "overrides: [{when: {step: dance}, preferred: {movement: high}}]\n", encoding="utf-8")
    used = fresh(prepared, tmp_path / "used")
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None})
    for folder in (tmp_path / "new", used):
        result = runner.invoke(app, ["assist", "--user", str(bad), "--out", str(folder), "--max-turns", "2"])
        assert result.exit_code == 2 and "Traceback" not in result.output
        assert f"{bad}: field 'overrides.0.when.step': unknown step 'dance'" in " ".join(result.output.split())
    assert not (tmp_path / "new").exists() and not list(used.glob("sessions/u-*"))


@pytest.mark.parametrize("taken", ["sessions", ""])
def test_cli_a_file_where_the_logs_folder_goes_is_named_before_any_work(tmp_path, taken) -> None:
    # The log's own name was told (NotADirectoryError, after the repository and the CART were built).
    folder = tmp_path / "w"
    if taken:
        folder.mkdir()
    (folder / taken).write_text("my notes\n", encoding="utf-8")
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None})
    result = runner.invoke(app, ["assist", "--user", "user4", "--out", str(folder), "--max-turns", "2"])
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {folder / taken}: not a folder"), lines
    assert sorted(p.name for p in tmp_path.rglob("*")) == (["sessions", "w"] if taken else ["w"])
    assert (folder / taken).read_text(encoding="utf-8") == "my notes\n"


NEVER_COMPLIES = [  # (profile's extra lines, the field that set compliance 0)
    ("compliance: 0\n", "compliance"),
    ("drift:\n- {from_episode: 1, compliance: 0}\n", "drift.0.compliance"),  # ran to --max-turns in its phase
    ("drift:\n- {from_episode: 2, preferred: {speech: other}}\n- {from_episode: 3, compliance: 0.0}\n",
     "drift.1.compliance"),
]


@pytest.mark.parametrize(("extra", "field"), NEVER_COMPLIES)
def test_cli_a_phase_of_compliance_0_is_refused_by_assist_before_any_work(tmp_path, extra, field) -> None:
    profile = tmp_path / "u.yaml"
    profile.write_text("name: u\npreferred: {speech: suggestive, movement: high}\n" + extra, encoding="utf-8")
    runner = CliRunner(env={"ASSISTLEARN_DEBUG": None})
    result = runner.invoke(app, ["assist", "--user", str(profile), "--out", str(tmp_path / "w"), "--max-turns", "2"])
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    assert result.stderr.strip() == (f"error: {profile}: field '{field}': with compliance 0, u never follows any "
                                     "behavior and can never finish the activity")
    assert not (tmp_path / "w").exists()
    commands = [["optimum", "--user", str(profile)]]  # the same rule, the same field
    if field != "compliance":  # personalize's --compliance replaces the base's, not a drift entry's
        commands.append(["personalize", "--users", str(profile), "--episodes", "20", "--runs", "1", "--out",
                         str(tmp_path / "p")])
    for command in commands:
        told = runner.invoke(app, command)
        assert told.exit_code == 2 and f"field '{field}': with compliance 0" in told.stderr, told.output


def test_a_phase_of_compliance_0_that_never_applies_is_no_reason_to_refuse(tmp_path) -> None:
    from assistlearn.activities import load_activity
    from assistlearn.users import build_phases
    from assistlearn.users.optimum import check_phases_comply

    profile = tmp_path / "u.yaml"  # the base phase is shadowed from episode 0 on
    profile.write_text("name: u\npreferred: {speech: suggestive, movement: high}\ncompliance: 0\n"
                       "drift:\n- {from_episode: 0, compliance: 1.0}\n", encoding="utf-8")
    check_phases_comply(build_phases(load_activity(), load_profile(profile)))
