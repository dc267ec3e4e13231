"""A study whose repository leaves some users stuck runs the others and names those it cannot finish with.

The demonstrations are the simulated study's with some left out (as ``test_optimum_traps``'s
mask leaves out labeled behaviors): without the lapse behaviors' demonstrations with user3's
labels (assertive, low), user3 at 90% compliance can lapse where nothing the robot can show
helps. ``assistlearn study --demos`` runs on the file (in-process, ``cli_support.run``).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from cli_support import run

from assistlearn.agents.candidates import available_actions
from assistlearn.demonstrations.jsonl import write_jsonl
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.errors import UnfinishableError
from assistlearn.experiments.paper import PAPER_USERS
from assistlearn.labeling import label_demonstrations
from assistlearn.users import load_profile
from assistlearn.users.model import UserModel
from assistlearn.users.optimum import solve

LAPSES = ("reengage", "remind", "correct", "motivate")
"""The behaviors of tea-making's lapses (its assistance rules for a user who is not focused)."""


def without(tea, folder: Path, name: str, left_out) -> tuple[Path, set[str]]:
    """The simulated study without the demonstrations ``left_out(demo)`` picks (labeled as a new
    repository labels them), and the users it leaves stuck at some compliance (checked here:
    the premise of the tests)."""
    demos = simulate_study(tea, StudyConfig(seed=0))
    labeled, _ = label_demonstrations(demos, activity=tea)
    gone = {d.id for d in labeled if d.speech_label and d.movement_label and left_out(d)}
    kept = [d for d in demos if d.id not in gone]
    relabeled, _ = label_demonstrations(kept, activity=tea)
    counts = Counter((d.behavior, d.speech_label.value, d.movement_label.value) for d in relabeled if d.usable)
    mask = np.broadcast_to(available_actions(tea, counts), (tea.n_states, tea.n_actions))
    stuck = set()
    for user in PAPER_USERS:
        for compliance in (1.0, 0.9):
            try:
                solve(UserModel.build(tea, load_profile(user), compliance), mask=mask)
            except UnfinishableError:
                stuck.add(user)
    return write_jsonl(folder / name, kept), stuck


def study(out: Path, demos: Path):
    return run("study", "--demos", demos, "--out", out, "--episodes", "20", "--runs", "1", env={"COLUMNS": "80"})


def test_a_user_the_repository_traps_is_named_and_the_others_run(tea, tmp_path) -> None:
    demos, stuck = without(tea, tmp_path, "trap.jsonl", lambda d: d.behavior in LAPSES and
                           (d.speech_label.value, d.movement_label.value) == ("assertive", "low"))
    assert stuck == {"user3"}  # the premise
    done = study(tmp_path / "out", demos)
    assert done.exit_code == 0, (done.output, done.exception)
    # Named with where it gets stuck, in a table within 80 columns, after the headline.
    text = done.stdout
    table = text[text.index("Users the study cannot finish with"):]
    table = table[:table.index("\n\n")]
    assert all(len(line) <= 80 for line in table.splitlines()), table
    row = next(line for line in table.splitlines() if line.startswith("user3"))
    assert row.split() == ["user3", "90%", "invite", "distracted", "reengage", "assertive,", "low"]
    assert "The study ran user1, user2, user4, user5, user6." in " ".join(table.split())
    assert text.index("Headline") < text.index("Users the study cannot finish with")
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    (left_out,) = results["unfinishable_users"]
    assert {k: left_out[k] for k in ("user", "compliance", "step", "functioning", "behavior", "speech", "movement")} == {
        "user": "user3", "compliance": 0.9, "step": "invite", "functioning": "distracted", "behavior": "reengage",
        "speech": "assertive", "movement": "low"}
    assert "user3 can get stuck at step 'invite'" in left_out["message"]
    ran = {r["user"] for r in results["personalization"]}
    assert ran == set(PAPER_USERS) - {"user3"} and results["config"]["users"] == sorted(ran)
    assert all({r["user"] for r in results[k]["personalization"]} == ran for k in ("learner", "all_labels"))
    assert "Users the study cannot finish with" in (tmp_path / "out" / "report.html").read_text()


def test_a_study_that_traps_every_user_is_one_line(tea, tmp_path) -> None:
    demos, stuck = without(tea, tmp_path, "traps.jsonl", lambda d: d.behavior in LAPSES and
                           d.speech_label.value != "other")
    assert stuck == set(PAPER_USERS)
    out = tmp_path / "out"
    done = study(out, demos)
    assert done.exit_code == 2, (done.output, done.exception)
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"error: {demos}: with the labeled behaviors available, user1 can ")
    assert not out.exists()
