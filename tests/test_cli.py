"""Tests of the ``assistlearn`` command: help, round trips, and one-line errors.

The commands run in-process through typer's ``CliRunner`` (helpers in ``cli_support``).
When the run includes the tests of the study's output folder (``test_cli_study.py``),
``assistlearn study`` is started in a subprocess before the first test here, so that
these quick tests run while it works.
"""

from __future__ import annotations

import json
import math
import re
import sqlite3
from pathlib import Path

import pytest
from typer.main import get_command

from assistlearn.cli import app
from assistlearn.demonstrations.jsonl import read_jsonl
from assistlearn.experiments.personalization import PAPER_USERS
from cli_support import BAD_RECORDS, EPISODES, RUNNER, assert_ok, assert_user_error, bad_file, edit_line, run, snapshot

# -- fixtures --------------------------------------------------------------------------


@pytest.fixture(scope="module", autouse=True)
def study_in_background(request) -> None:
    """Start the study now if a test of this run will read it (``conftest.study_process``)."""
    if any("study_process" in item.fixturenames for item in request.session.items):
        request.getfixturevalue("study_process")


@pytest.fixture(scope="module")
def imported(demos_file, tmp_path_factory):
    """A repository filled by ``repo import``: (db, its bytes, its records as ``repo export`` gives them)."""
    folder = tmp_path_factory.mktemp("imported")
    db = folder / "x.db"
    assert_ok(run("repo", "import", demos_file, "--db", db))
    return db, db.read_bytes(), exported(db, folder / "export.jsonl")


def exported(db: Path, path: Path) -> list[dict]:
    assert_ok(run("repo", "export", path, "--db", db))
    return [d.to_dict() for d in read_jsonl(path)]


@pytest.fixture
def repo_copy(imported, tmp_path) -> Path:
    """A copy of the imported repository to spoil."""
    db = tmp_path / "x.db"
    db.write_bytes(imported[1])
    return db


@pytest.fixture
def out_with_repo(imported, tmp_path) -> Path:
    """An output folder that holds a repository (OUT/behaviors.db) from before."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "behaviors.db").write_bytes(imported[1])
    return out


# -- 1. help ---------------------------------------------------------------------------


def _commands(command, path: tuple[str, ...] = ()):
    yield path, command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _commands(sub, path + (name,))


COMMANDS = list(_commands(get_command(app)))


def _invokes(path: tuple[str, ...]) -> str:
    """A pattern of a test invoking ``assistlearn PATH``: ``run("repo", "list", ...)``, an argv list, a tuple."""
    return r"[\[(]\s*" + r",\s*".join(re.escape(f'"{name}"') for name in path) + r"\s*[,)\]]"


def test_every_command_is_covered() -> None:
    # Every command of the app, found by walking typer's click group, is invoked by some test.
    tests = "\n".join(f.read_text(encoding="utf-8") for f in Path(__file__).parent.glob("*.py"))
    leaves = [path for path, command in COMMANDS if not getattr(command, "commands", None)]
    assert len(leaves) >= 19  # the walk found the sub-groups' commands
    assert [path for path in leaves if not re.search(_invokes(path), tests)] == []


@pytest.mark.parametrize("path, command", COMMANDS, ids=[" ".join(p) or "assistlearn" for p, _ in COMMANDS])
def test_help(path: tuple[str, ...], command) -> None:
    result = run(*path, "--help")
    assert_ok(result)
    assert "Usage: assistlearn" in result.stdout
    for param in command.params:
        if param.name == "help" or getattr(param, "hidden", False):  # hidden: deprecated aliases
            continue
        if param.param_type_name == "argument":
            assert param.name in result.stdout, param.name
        else:
            for opt in [*param.opts, *param.secondary_opts]:
                assert opt in result.stdout, opt
    for name in getattr(command, "commands", {}):
        assert name in result.stdout


@pytest.mark.parametrize("path", [p for p, _ in COMMANDS], ids=[" ".join(p) or "assistlearn" for p, _ in COMMANDS])
def test_help_fits_80_columns_with_no_word_cut(path: tuple[str, ...]) -> None:
    # At 80 columns rich cuts a word wider than its column with an ellipsis ("postgresql+psyco…"):
    # every word of every help text fits the narrowest column (assist's options, 19 characters).
    result = RUNNER.invoke(app, [*path, "--help"], prog_name="assistlearn", env={"COLUMNS": "80"})
    assert_ok(result)
    lines = result.stdout.splitlines()
    assert max(map(len, lines)) <= 80
    assert [line for line in lines if "\u2026" in line] == []


@pytest.mark.parametrize("path, command", COMMANDS, ids=[" ".join(p) or "assistlearn" for p, _ in COMMANDS])
def test_a_commands_summary_has_no_line_break_of_its_source(path: tuple[str, ...], command) -> None:
    # rich keeps a docstring's line breaks: a first paragraph over two source lines printed in its
    # group's listing as "(a joint beyond" and a new line "Casper's limits ...".
    assert "\n" not in (command.help or "").split("\n\n")[0].strip(), path


# -- 5. bad input: one line naming the file, status 2, the repository unchanged ----------


@pytest.mark.parametrize("case", BAD_RECORDS)
def test_repo_import_of_a_bad_file_changes_nothing(case, demos_file, imported, repo_copy, tmp_path) -> None:
    bad = bad_file(demos_file, tmp_path, case, new_ids=True)
    assert_user_error(run("repo", "import", bad, "--db", repo_copy), bad, "line 5", BAD_RECORDS[case][1])
    assert repo_copy.read_bytes() == imported[1]
    assert exported(repo_copy, tmp_path / "after.jsonl") == imported[2]


def test_repo_import_rejects_the_whole_file_when_one_id_is_there(demos_file, imported, repo_copy, tmp_path) -> None:
    # Every record is new but the last, which the repository already holds.
    records = demos_file.read_text(encoding="utf-8").splitlines()
    mixed = tmp_path / "mixed.jsonl"
    mixed.write_text("".join(r.replace('"id":"', '"id":"new-') + "\n" for r in records[:-1]) + records[-1] + "\n")
    assert_user_error(run("repo", "import", mixed, "--db", repo_copy), mixed, json.loads(records[-1])["id"], "field 'id'")
    assert repo_copy.read_bytes() == imported[1]
    assert exported(repo_copy, tmp_path / "after.jsonl") == imported[2]


@pytest.fixture
def foreign_db(tmp_path) -> Path:
    """A valid SQLite file that is not an assistlearn repository."""
    path = tmp_path / "foreign.db"
    conn = sqlite3.connect(path)
    with conn:
        conn.execute("create table patients (name text)")
        conn.execute("insert into patients values ('x')")
    conn.close()
    return path


DB_COMMANDS = {
    "repo list": lambda db, demos, out: ("repo", "list", "--db", db),
    "repo export": lambda db, demos, out: ("repo", "export", out / "x.jsonl", "--db", db),
    "repo import": lambda db, demos, out: ("repo", "import", demos, "--db", db),
    "study --database": lambda db, demos, out: ("study", "--database", db, "--out", out, "--episodes", EPISODES),
    "study --database --demos": lambda db, demos, out: ("study", "--database", db, "--demos", demos, "--out", out),
}


@pytest.mark.parametrize("which", ["corrupt_db", "foreign_db"])
@pytest.mark.parametrize("command", DB_COMMANDS)
def test_a_file_that_is_not_a_repository_is_refused_untouched(command, which, demos_file, tmp_path, request) -> None:
    db: Path = request.getfixturevalue(which)
    db_bytes = db.read_bytes()
    out = tmp_path / "out"
    out.mkdir()
    line = assert_user_error(run(*DB_COMMANDS[command](db, demos_file, out)), db)
    assert "repository" in line
    assert db.read_bytes() == db_bytes
    assert list(out.iterdir()) == []


@pytest.fixture
def bad_activities(tmp_path) -> dict[str, Path]:
    syntax = tmp_path / "syntax.yaml"
    syntax.write_text("name: broken\nbehaviors: [\n", encoding="utf-8")
    schema = tmp_path / "schema.yaml"
    schema.write_text("name: broken\nbehaviors: []\nsteps: 3\n", encoding="utf-8")
    return {"nosuch": Path("nosuch"), "syntax": syntax, "schema": schema}


ACTIVITY_COMMANDS = {
    "study": lambda a, demos, out: ("study", "--activity", a, "--out", out, "--episodes", EPISODES),
    "study --demos": lambda a, demos, out: ("study", "--activity", a, "--demos", demos, "--out", out),
    "personalize": lambda a, demos, out: ("personalize", "--activity", a, "--out", out),
    "optimum": lambda a, demos, out: ("optimum", "--activity", a),
    "demos simulate": lambda a, demos, out: ("demos", "simulate", out / "d.jsonl", "--activity", a),
    "demos check": lambda a, demos, out: ("demos", "check", demos, "--activity", a),
    "repo import": lambda a, demos, out: ("repo", "import", demos, "--db", out / "behaviors.db", "--activity", a),
}


@pytest.mark.parametrize("activity", ["nosuch", "syntax", "schema"])
@pytest.mark.parametrize("command", ACTIVITY_COMMANDS)
def test_a_bad_activity(command, activity, bad_activities, demos_file, out_with_repo) -> None:
    before = snapshot(out_with_repo)
    path = bad_activities[activity]
    assert_user_error(run(*ACTIVITY_COMMANDS[command](path, demos_file, out_with_repo)), path)
    assert snapshot(out_with_repo) == before


@pytest.mark.parametrize("content", [b"", b"not a zip file", b"PK\x03\x04" + bytes(64)], ids=["empty", "text", "broken zip"])
def test_a_file_that_is_not_a_tree(content: bytes, tmp_path) -> None:
    tree = tmp_path / "notatree.skops"
    tree.write_bytes(content)
    out = tmp_path / "out"
    assert_user_error(run("personalize", "--proposer", tree, "--out", out, "--episodes", EPISODES, "--runs", 1), tree)
    assert not out.exists()
    assert_user_error(run("explain", tree), tree)
    assert tree.read_bytes() == content


MISSING = {
    "repository": lambda path, tmp: ("repo", "export", tmp / "x.jsonl", "--db", path),
    "tree": lambda path, tmp: ("explain", path),
    "demonstrations": lambda path, tmp: ("demos", "check", path),
    "user": lambda path, tmp: ("optimum", "--user", path),
}


@pytest.mark.parametrize("what", MISSING)
def test_a_missing_file(what, tmp_path) -> None:
    missing = tmp_path / "nosuch.yaml"
    assert_user_error(run(*MISSING[what](missing, tmp_path)), missing)
    assert not missing.exists()


def test_user_data_is_printed_as_it_is(demos_file, tmp_path) -> None:
    """Square brackets in a record are text, not console markup (they crashed, or vanished)."""
    for i, value in enumerate(["[/]", "[red]dance"]):
        bad = edit_line(demos_file, tmp_path / f"bad{i}.jsonl", 2, lambda r: r.update(behavior=value))
        assert_user_error(run("demos", "check", bad), bad, f"unknown behavior '{value}'")
    record = json.loads(demos_file.read_text(encoding="utf-8").splitlines()[1])
    texts = edit_line(demos_file, tmp_path / "texts.jsonl", 2, lambda r: r.update(utterances=[{"start": 0, "end": 1, "text": "[/]x"}]))
    db = tmp_path / "x.db"
    assert_ok(run("repo", "import", texts, "--db", db))
    listing = run("repo", "list", "--db", db, "--demonstrator", record["demonstrator"], "--behavior", record["behavior"])
    assert_ok(listing)
    assert "[/]x" in listing.stdout


# -- 6. the optimum, and the bundled files ----------------------------------------------


def test_optimum_of_user1_who_always_complies() -> None:
    result = run("optimum", "--user", "user1", "--compliance", "1.0")
    assert_ok(result)
    assert "expected cumulative reward 1.0000" in " ".join(result.stdout.split())


def test_list_names_the_bundled_activity_and_users() -> None:
    result = run("list")
    assert_ok(result)
    assert "tea-making" in result.stdout
    assert all(u in result.stdout for u in PAPER_USERS)
    from assistlearn.users import bundled_population

    assert "population: 60 simulated users" in result.stdout and str(bundled_population()) in result.stdout


# -- 7. round trips --------------------------------------------------------------------


def test_demos_simulate_then_check(demos_file, tea) -> None:
    demos = read_jsonl(demos_file, activity=tea)
    result = run("demos", "check", demos_file)
    assert_ok(result)
    assert f"{len(demos)} demonstrations, all valid" in " ".join(result.stdout.split())
    assert {d.demonstrator for d in demos} == {"d01", "d02"}


def test_demos_simulate_is_reproducible(demos_file, tmp_path) -> None:
    again = tmp_path / "again.jsonl"
    assert_ok(run("demos", "simulate", again, "--demonstrators", 2, "--seed", 3))
    assert again.read_bytes() == demos_file.read_bytes()


def test_repo_import_then_export_gives_the_same_records(demos_file, tmp_path) -> None:
    db = tmp_path / "x.db"
    assert_ok(run("repo", "import", demos_file, "--db", db, "--no-label"))
    assert_ok(run("repo", "export", tmp_path / "exported.jsonl", "--db", db))
    assert read_jsonl(tmp_path / "exported.jsonl") == read_jsonl(demos_file)


def test_repo_import_labels_the_usable_demonstrations(demos_file, imported) -> None:
    original = [d.to_dict() for d in read_jsonl(demos_file)]
    labeled = imported[2]
    assert [d["id"] for d in labeled] == [d["id"] for d in original]
    for a, b in zip(original, labeled):
        assert {**b, "labels": None} == {**a, "labels": None}
        if b["usable"]:
            assert None not in b["labels"].values(), b["id"]



def _beyond_the_limits(record) -> None:
    record["joints"][4][3] = 3.5  # right shoulder past straight up (pi): the robot clips it
    record["joints"][6][3] = 3.6
    record["joints"][0][2] = math.pi / 2 + 1e-9  # left elbow yaw at its limit, but for rounding
    record["joints"][1][0] = 0.0  # left shoulder exactly at its lower limit


def test_demos_check_and_repo_import_warn_of_a_joint_beyond_casper_s_limits_and_keep_one_at_them(
        demos_file, tmp_path) -> None:
    beyond = edit_line(demos_file, tmp_path / "beyond.jsonl", 2, _beyond_the_limits)
    for every in ((), ("--all",)):
        result = run("demos", "check", beyond, *every)
        assert_ok(result)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"warning: {beyond}: record line 2, id ")
        assert "field 'joints.4.right_shoulder': frame 4: 3.5 rad is beyond Casper's limits [0, 3.142] " \
               "(and 1 more frame); the robot clips it" in lines[0]
        assert "1 joint beyond Casper's limits" in " ".join(result.stdout.split())
    imported = run("repo", "import", beyond, "--db", tmp_path / "x.db")  # the same line: the import stores it as it is
    assert_ok(imported)
    assert imported.stderr.strip().splitlines() == lines and "imported" in imported.stdout
    assert_ok(clean := run("demos", "check", demos_file))
    assert "warning" not in clean.stderr
    assert "warning" not in run("repo", "import", demos_file, "--db", tmp_path / "clean.db").stderr


def test_a_study_warns_of_a_joint_beyond_casper_s_limits_as_demos_check_does(demos_file, tmp_path) -> None:
    """``study --demos`` used to read the file without a word of it. It warns as it reads, before it
    learns: here the study stops at its cross-validation (more folds than demonstrations of any
    behavior), a second after, so the test need not learn."""
    beyond = edit_line(demos_file, tmp_path / "beyond.jsonl", 2, _beyond_the_limits)
    warned = run("demos", "check", beyond).stderr.strip().splitlines()
    studied = run("study", "--demos", beyond, "--out", tmp_path / "study", "--folds", 50)
    *lines, error = studied.stderr.strip().splitlines()
    assert studied.exit_code == 2 and lines == warned and "too few for 50-fold cross-validation" in error
    clean = run("study", "--demos", demos_file, "--out", tmp_path / "clean", "--folds", 50)
    assert clean.exit_code == 2 and len(clean.stderr.strip().splitlines()) == 1


def test_repo_export_onto_its_own_repository_or_into_a_folder_is_refused(repo_copy, tmp_path):
    before = repo_copy.read_bytes()
    assert_user_error(run("repo", "export", repo_copy, "--db", repo_copy), f"would overwrite the input {repo_copy}")
    (tmp_path / "link.jsonl").symlink_to(repo_copy)
    assert_user_error(run("repo", "export", tmp_path / "link.jsonl", "--db", repo_copy), "would overwrite the input")
    assert repo_copy.read_bytes() == before  # the demonstrations, policies and accounts all kept
    assert_user_error(run("repo", "export", tmp_path, "--db", repo_copy), f"{tmp_path}: is a directory")
    assert not list(tmp_path.glob(".*.tmp"))


def test_demos_simulate_onto_its_own_activity_file_is_refused(tmp_path):
    from assistlearn.activities import activity_path

    activity = tmp_path / "tea.yaml"
    activity.write_text(activity_path("tea-making").read_text(encoding="utf-8"), encoding="utf-8")
    before = activity.read_bytes()
    assert_user_error(run("demos", "simulate", "--demonstrators", 1, "--activity", activity, activity),
                      f"would overwrite the input {activity}")
    assert activity.read_bytes() == before
