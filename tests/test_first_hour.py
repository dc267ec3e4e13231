"""A new user's first hour: ``teach --robot sim`` writes each replay before asking about it (the real
command in a subprocess, its questions read from its pipe as they come), ``assist --interactive``
helps, quits and ends on Ctrl-D, ``teach`` comes back to a folder (in-process, ``cli_support.run``,
their input given whole), and the README's commands run on the files in ``examples/`` (in a
subprocess, in the folder the README's relative names are relative to)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cli_support import run

from assistlearn.robot.session_log import read_log

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ENV = {**{k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")},
       "PYTHONUNBUFFERED": "1", "COLUMNS": "80"}
AT_80 = {"COLUMNS": "80"}  # what an in-process run is given of ENV (the rest is the runner's)


def assistlearn(*args, input: str | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "assistlearn", *map(str, args)], input=input, capture_output=True,
                          text=True, env=ENV, cwd=cwd, timeout=300)


def _read_until(proc: subprocess.Popen, marker: str) -> str:
    seen = ""
    while marker not in seen:
        ch = proc.stdout.read(1)
        if not ch:
            raise AssertionError(f"the command ended before {marker!r}:\n{seen}\n{proc.stderr.read()}")
        seen += ch
    return seen


def test_teach_on_the_sim_robot_writes_each_gif_before_its_question(tmp_path) -> None:
    out = tmp_path / "teach"
    proc = subprocess.Popen(
        [sys.executable, "-m", "assistlearn", "teach", "--from", str(EXAMPLES / "sessions"), "--db", str(tmp_path / "b.db"),
         "--robot", "sim", "--out", str(out)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    judged = []
    try:
        for answer in ("a", "r", "a"):  # invite: accept; fill the kettle: redo anna's, accept ben's
            said = _read_until(proc, "accept, redo or skip?")
            where = [line.split("the replay is in ", 1)[1].strip() for line in said.splitlines() if "the replay is in" in line]
            assert len(where) == 1, said
            gif = Path(where[0])
            assert gif.parent == out and gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a"), said  # there, before the answer
            judged.append(gif.stem)
            proc.stdin.write(answer + "\n")
            proc.stdin.flush()
        rest, errors = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, errors
    assert judged == ["anna-invite", "anna-fill-kettle", "ben-fill-kettle"]
    assert "accepted 2 demonstrations" in rest


@pytest.fixture
def assist_folder(tmp_path) -> Path:
    return tmp_path / "assist"


def test_assist_interactive_helps_and_quits(assist_folder) -> None:
    done = run("assist", "--user", "user4", "--interactive", "--out", assist_folder,
               input="?\nfocused\nfocused nosuch\nfocused completed\nquit\n", env=AT_80)
    assert done.exit_code == 0, done.output + repr(done.exception)
    text = " ".join(done.stdout.split())
    building = text.index("building the behavior repository and the CART")
    assert building < text.index("user state (")  # said before the first question
    states = "functioning: focused, distracted, memory_lapse, misjudgment, apathetic"
    assert text.count(states) >= 3  # at the start, on '?', on a single name
    assert "unknown activity state 'nosuch'" in text
    assert "user4: ended at the keyboard (quit) in 1 turn," in text
    log = read_log(next((assist_folder / "sessions").glob("*.jsonl")))
    assert log["n_turns"] == 1 and not log["interrupted"] and log["ended"] == "quit"


def test_assist_interactive_ends_cleanly_on_end_of_input(assist_folder) -> None:
    first = run("assist", "--user", "user4", "--interactive", "--out", assist_folder,
                input="focused completed\nfocused completed\n", env=AT_80)
    assert first.exit_code == 0 and first.exception is None, first.output + repr(first.exception)
    assert "Traceback" not in first.stderr
    assert "ended at the keyboard (end of input) in 2 turns" in " ".join(first.stdout.split())
    assert "2 turns over 1 session" in " ".join(first.stdout.split())  # the completed turns were stored
    again = run("assist", "--user", "user4", "--interactive", "--out", assist_folder, input="q\n", env=AT_80)
    assert again.exit_code == 0 and "building the behavior repository" not in again.stdout
    assert "in 0 turns" in " ".join(again.stdout.split())


def test_study_with_too_few_demonstrations_for_ten_folds_says_so_and_offers_folds(tmp_path) -> None:
    from cli_support import assert_user_error

    demos = tmp_path / "all.jsonl"
    assert run("demos", "simulate", demos, "--demonstrators", 1).exit_code == 0
    few = tmp_path / "few.jsonl"
    few.write_text("".join(demos.read_text().splitlines(keepends=True)[:8]))
    line = assert_user_error(run("study", "--demos", few, "--out", tmp_path / "out", "--episodes", 20, "--runs", 1), few)
    assert "too few for 10-fold cross-validation" in line and "--folds (2 to " in line
    assert_user_error(run("study", "--demos", few, "--folds", 1), "--folds: ")  # refused as it is parsed
    # With fewer folds the tree is trained, but 8 demonstrations cannot get a user through the tea.
    line = assert_user_error(run("study", "--demos", few, "--folds", 3, "--out", tmp_path / "out", "--episodes", 20,
                                 "--runs", 1), few)
    assert "can never get past step" in line and "no demonstration of" in line


def test_study_whose_behaviors_each_have_fewer_demonstrations_than_folds_says_so(tmp_path) -> None:
    """Enough demonstrations in all, but none of a behavior in every fold: scikit-learn's stratified
    folds refuse that (it was a traceback); the line gives the largest number of folds there can be."""
    import json
    from collections import Counter

    from cli_support import assert_user_error

    demos = tmp_path / "all.jsonl"
    assert run("demos", "simulate", demos, "--demonstrators", 2).exit_code == 0
    kept, seen = [], Counter()
    for line in demos.read_text().splitlines(keepends=True):
        behavior = json.loads(line)["behavior"]
        if seen[behavior] < 4:
            seen[behavior] += 1
            kept.append(line)
    few = tmp_path / "few.jsonl"
    few.write_text("".join(kept))
    assert len(kept) >= 10 and max(seen.values()) == 4
    line = assert_user_error(run("study", "--demos", few, "--out", tmp_path / "out", "--episodes", 20, "--runs", 1), few)
    assert "at most 4 of one behavior" in line and "--folds (2 to 4)" in line, line


def test_replaying_an_unusable_demonstration_warns(tmp_path) -> None:
    from cli_support import assert_ok

    demos = tmp_path / "d.jsonl"
    assert_ok(run("demos", "simulate", demos, "--demonstrators", 1))
    db = tmp_path / "b.db"
    assert_ok(run("repo", "import", demos, "--db", db))
    rows = json.loads(run("repo", "list", "--db", db, "--format", "json").stdout)[0]["rows"]
    bad = next(r for r in rows if not r["usable"])
    good = next(r for r in rows if r["usable"])
    shown = run("replay", bad["id"], "--db", db)
    assert_ok(shown)
    assert f"warning: {bad['id']} is unusable ({bad['unusable_reason']})" in shown.stderr
    assert "warning" not in run("replay", good["id"], "--db", db).stderr


@pytest.mark.parametrize("args", [
    ("ingest", "skeleton", "track.csv"), ("ingest", "skeleton", "body.json"), ("ingest", "skeleton", "recording"),
    ("ingest", "audio", "talk.wav", "--transcript", "talk.txt"),
])
def test_the_readme_commands_run_on_the_examples(tmp_path, args) -> None:
    import shutil

    shutil.copytree(EXAMPLES, tmp_path / "examples")
    done = assistlearn(*(f"examples/{a}" if i >= 2 and not a.startswith("-") else a for i, a in enumerate(args)),
                       cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "usable ->" in done.stdout or "2 utterances ->" in done.stdout, done.stdout


def test_every_file_a_readme_ingest_command_names_ships_in_examples() -> None:
    import re

    readme = (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")
    named = re.findall(r"^assistlearn ingest \w+ (\S+)", readme, re.MULTILINE)
    assert len(named) >= 6, named
    for name in named:  # a file of the user's own is a name in capitals (MY_CLIP.mp4)
        own = re.fullmatch(r"[A-Z][A-Z0-9_]*(\.\w+)?/?", name)
        assert own or (name.startswith("examples/") and (EXAMPLES.parent / name).exists()), name


def test_teach_refuses_sessions_already_in_the_repository_before_asking(tmp_path) -> None:
    db = tmp_path / "b.db"
    assert run("ingest", "session", EXAMPLES / "sessions", "--db", db).exit_code == 0
    again = run("teach", "--from", EXAMPLES / "sessions", "--db", db, input="", env=AT_80)
    assert again.exit_code == 2 and "every recording is already in the repository" in again.stderr
    assert "accept, redo or skip" not in again.stdout  # nobody was asked to judge a replay first


def test_teach_back_at_a_folder_replays_only_what_is_new_and_keeps_what_was_accepted_at_end_of_input(tmp_path) -> None:
    import shutil

    sessions = tmp_path / "sessions"
    shutil.copytree(EXAMPLES / "sessions", sessions)
    db = tmp_path / "b.db"
    first = sorted(p.name for p in sessions.iterdir() if p.is_dir())
    later = sessions / first[0]
    shutil.move(later, tmp_path / later.name)  # recorded later
    taught = run("teach", "--from", sessions, "--db", db, input="a\n" * 20, env=AT_80)
    assert taught.exit_code == 0, taught.output + repr(taught.exception)
    shutil.move(tmp_path / later.name, later)
    # Back at the folder: the new recording alone is replayed; no answer (end of input) keeps nothing new.
    again = run("teach", "--from", sessions, "--db", db, input="", env=AT_80)
    assert again.exit_code == 0 and again.exception is None, again.output + repr(again.exception)
    words = " ".join(again.stdout.split())
    assert "already in the repository, not replayed:" in words and later.name in words
    assert "no more answers (end of input); 0 accepted recordings kept" in words
    assert "Traceback" not in again.stderr and "Aborted" not in again.stdout + again.stderr
    answered = run("teach", "--from", sessions, "--db", db, input="a\n", env=AT_80)
    assert answered.exit_code == 0 and "accepted 1 demonstration" in " ".join(answered.stdout.split())
