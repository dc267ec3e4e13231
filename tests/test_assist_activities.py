"""One working folder, several activities: a CART per activity, and a tree or repository made for
another activity refused in one line (never a traceback from deep inside the tree)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cli_support import assert_ok, assert_user_error, run

from assistlearn.activities import load_activity
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import import_labeled
from assistlearn.lfd import CARTPolicy, state_features
from assistlearn.repository import Repository
from assistlearn.robot.workspace import Workspace

SHOES = """\
name: shoes
behaviors:
  - {id: invite, name: Invite to the activity}
  - {id: instruct, name: Instruct next step}
  - {id: reengage, name: Re-engage}
steps:
  - {id: start, behavior: invite, action: put on your shoes}
  - {id: tie, behavior: instruct, action: tie the laces}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {}
    behavior: reengage
start: {step: start, functioning: focused, activity: idle}
demonstrations:
  - {number: 1, text: Please put on your shoes, behavior: invite, scenario: {step: start, functioning: focused, activity: idle}}
  - {number: 2, text: Now tie the laces, behavior: instruct, scenario: {step: tie, functioning: focused, activity: completed}}
  - {number: 3, text: Look over here and keep going, behavior: reengage, scenario: {step: any, functioning: distracted, activity: idle}}
"""
"""A small activity of our own, with demonstrations to simulate its study from."""


@pytest.fixture(scope="module")
def shoes(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("shoes") / "shoes.yaml"
    path.write_text(SHOES, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def tea_folder(tea, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("assist")
    Workspace(folder, tea).prepare(seed=0)[0].close()
    return folder


def shoes_cart(shoes: Path, path: Path) -> Path:
    activity = load_activity(str(shoes))
    X, y = state_features(activity, [d for d in simulate_study(activity, StudyConfig(seed=0)) if d.usable])
    return CARTPolicy.for_activity(activity, random_state=0).fit(X, y).save(path)


def test_a_folder_serves_a_second_activity_with_its_own_tree(tea_folder, shoes, tmp_path) -> None:
    folder = tmp_path / "work"
    shutil.copytree(tea_folder, folder)
    tea_tree = (folder / "cart-tea-making.skops").read_bytes()
    done = run("assist", "--user", "user4", "--activity", shoes, "--robot", "console", "--max-turns", "3",
               "--out", folder)
    assert_ok(done)
    assert "the simulated study of 'shoes'" in done.stderr  # what was added to the folder's repository, said
    assert (folder / "cart-tea-making.skops").read_bytes() == tea_tree  # tea-making's tree untouched
    assert CARTPolicy.load(folder / "cart-shoes.skops").mismatch(load_activity(str(shoes))) is None
    with Repository(folder / "behaviors.db", create=False) as repo:
        assert repo.count(activity="shoes", usable=True) > 0 and repo.count(activity="tea-making") > 0
    assert_ok(run("assist", "--user", "user4", "--robot", "console", "--max-turns", "2", "--out", folder))


def test_a_folder_made_before_keeps_its_cart_skops_for_the_activity_it_fits(tea_folder, shoes, tmp_path) -> None:
    folder = tmp_path / "work"
    folder.mkdir()
    shutil.copy(tea_folder / "behaviors.db", folder / "behaviors.db")
    shutil.copy(tea_folder / "cart-tea-making.skops", folder / "cart.skops")  # the name before
    assert_ok(run("assist", "--user", "user1", "--robot", "console", "--max-turns", "2", "--out", folder))
    assert not (folder / "cart-tea-making.skops").exists()
    assert_ok(run("assist", "--user", "user1", "--activity", shoes, "--robot", "console", "--max-turns", "2",
                  "--out", folder))
    assert (folder / "cart-shoes.skops").exists() and (folder / "cart.skops").exists()


def test_a_tree_of_an_activity_whose_steps_changed_is_learned_again(tea_folder, shoes, tmp_path) -> None:
    folder = tmp_path / "work"
    shutil.copytree(tea_folder, folder)
    assert_ok(run("assist", "--user", "user4", "--activity", shoes, "--robot", "console", "--max-turns", "2",
                  "--out", folder))
    # The same activity's name, its two steps in the other order: the stored tree's step codes mean other steps.
    swapped = tmp_path / "shoes-swapped.yaml"
    lines = SHOES.splitlines(keepends=True)
    start, tie = (i for i, line in enumerate(lines) if line.startswith("  - {id: start") or line.startswith("  - {id: tie"))
    lines[start], lines[tie] = lines[tie], lines[start]
    swapped.write_text("".join(lines).replace("start: {step: start", "start: {step: tie"), encoding="utf-8")
    done = run("assist", "--user", "user5", "--activity", swapped, "--robot", "console", "--max-turns", "2",
               "--out", folder)
    assert_ok(done)
    assert "learned for another version of 'shoes': learned again" in done.stderr
    assert CARTPolicy.load(folder / "cart-shoes.skops").step_names_ == ("tie", "start")


def test_a_database_without_the_activity_is_refused_before_any_session(shoes, tea_folder, tmp_path) -> None:
    work = tmp_path / "work"
    line = assert_user_error(run("assist", "--user", "user4", "--activity", shoes, "--robot", "console",
                                 "--out", work, "--db", tea_folder / "behaviors.db"),
                             tea_folder / "behaviors.db", "'shoes'", "repo import")
    assert "no usable demonstration" in line
    assert not (work / "sessions").exists() or not any((work / "sessions").iterdir())  # no empty log left
    with Repository(tea_folder / "behaviors.db", create=False) as repo:
        assert repo.count(activity="shoes") == 0  # nothing added to a database of the user's


@pytest.mark.parametrize("command", [("personalize", "--users", "user4"),
                                     ("compare-learners", "--population", "user4", "--learners", "paper")])
def test_a_tree_of_another_activity_as_proposer_is_one_line(shoes, tmp_path, command) -> None:
    cart = shoes_cart(shoes, tmp_path / "shoes.skops")
    line = assert_user_error(run(*command, "--proposer", cart, "--episodes", "20", "--runs", "1",
                                 "--compliance", "1", "--out", tmp_path / "out"), cart, "'tea-making'")
    assert "learned for the steps (start, tie)" in line
    assert not (tmp_path / "out").exists()


def test_a_tree_that_predicts_behaviors_the_activity_lacks_is_named(shoes, tmp_path) -> None:
    # The same steps, a behavior fewer: the tree still proposes 'reengage'.
    fewer = tmp_path / "fewer.yaml"
    fewer.write_text(SHOES.replace("  - {id: reengage, name: Re-engage}\n", "")
                     .replace("behavior: reengage", "behavior: instruct"), encoding="utf-8")
    cart = shoes_cart(shoes, tmp_path / "shoes.skops")
    line = assert_user_error(run("personalize", "--users", "user4", "--activity", fewer, "--proposer", cart,
                                 "--episodes", "20", "--runs", "1", "--compliance", "1", "--out", tmp_path / "out"),
                             cart)
    assert "predicts behaviors that activity 'shoes' does not have: (reengage)" in line


def test_a_db_file_that_does_not_exist_is_refused_not_made(tmp_path) -> None:
    """A mistyped ``--db`` would start every resident over, unseen: refused, as ``replay`` refuses it."""
    from cli_support import assert_user_error, run

    typo = tmp_path / "behaviours.db"
    line = assert_user_error(run("assist", "--user", "user1", "--db", typo, "--out", tmp_path / "a", "--max-turns", 2),
                             typo)
    assert "no such repository" in line and "repo upgrade" in line
    assert not typo.exists()


def test_a_killed_first_runs_temporary_cart_is_removed_by_the_next(tea, tea_folder) -> None:
    stale = tea_folder / ".cart-tea-making.skops.ka3n_nqo.tmp"  # what a run killed while saving the CART left
    stale.write_bytes(b"")
    Workspace(tea_folder, tea).prepare(seed=0)[0].close()
    assert not stale.exists()


def test_a_user_the_repository_leaves_stuck_is_warned_of_and_the_stop_at_max_turns_says_why(tmp_path):
    # Only the invitation demonstrated (the docs' first example): the session ran to --max-turns and
    # said nothing of why. Now a warning line up front, the session still runs, and its end says why.
    from cli_support import run, said_lines

    activity = tmp_path / "shoes.yaml"
    activity.write_text(SHOES.split("  - {number: 2")[0], encoding="utf-8")
    done = run("assist", "--activity", activity, "--user", "user4", "--out", tmp_path / "work", "--max-turns", "30",
               env={"COLUMNS": "400"})
    assert done.exit_code == 0, (done.output[-2000:], done.exception)
    warning = next(line for line in said_lines(done.stderr) if line.startswith("warning: "))
    assert "user4 can never get past step 'tie': no demonstration of 'instruct'" in warning
    lines = said_lines(done.stdout)
    end = next(i for i, line in enumerate(lines) if line.startswith("user4: stopped at --max-turns in 30 turns"))
    assert lines[end + 1].startswith("why: with the labeled behaviors available, user4 can never get past step 'tie'")
