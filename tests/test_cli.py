"""Tests of the ``assistlearn`` command: help, the study's files, round trips, and one-line errors.

``assistlearn study`` runs once, through the real entry point (``python -m
assistlearn``) in a subprocess started before the first test, so the quick tests
run while it works; the tests that read its folder come last. The other commands
run in-process through typer's ``CliRunner``.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import sqlite3
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.main import get_command
from typer.testing import CliRunner

from assistlearn.activities import load_activity
from assistlearn.cli import app
from assistlearn.demonstrations.jsonl import read_jsonl
from assistlearn.experiments.personalization import PAPER_USERS
from assistlearn.lfd import CARTPolicy
from assistlearn.repository import Repository

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EPISODES = 30
# The variables that would change what a command prints: a traceback instead of the
# one-line error, progress bars on stderr.
RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None, "ASSISTLEARN_PROGRESS": None})


def run(*args: str | Path):
    return RUNNER.invoke(app, [str(a) for a in args], prog_name="assistlearn")


def assert_ok(result) -> None:
    assert result.exit_code == 0, result.output + repr(result.exception)


def assert_user_error(result, *names: str | Path) -> str:
    """Exit status 2 with one line on stderr that names each of ``names``; return the line."""
    assert result.exit_code == 2, result.output + repr(result.exception)
    assert isinstance(result.exception, SystemExit), result.exception  # nothing escaped the handler
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    for name in names:
        assert str(name) in lines[0], (name, lines[0])
    return lines[0]


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` by relative path -> sha256 of its bytes."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*")) if p.is_file()
    }


def edit_line(source: Path, target: Path, line: int, edit) -> Path:
    """Copy a JSON Lines file with ``edit(record)`` applied to line ``line`` (1-based)."""
    records = [json.loads(x) for x in source.read_text(encoding="utf-8").splitlines()]
    edit(records[line - 1])
    # json.dumps writes NaN for float("nan"): the non-JSON literal a careless writer produces.
    target.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return target


# -- fixtures --------------------------------------------------------------------------


@pytest.fixture(scope="module", autouse=True)
def study_process(tmp_path_factory):
    """Start ``assistlearn study --out DIR --episodes 30 --runs 1``; yield (DIR, process, log folder)."""
    out, logs = tmp_path_factory.mktemp("study"), tmp_path_factory.mktemp("study-logs")
    argv = [sys.executable, "-m", "assistlearn", "study", "--out", str(out), "--episodes", str(EPISODES), "--runs", "1"]
    # Files, not pipes: nobody reads the output until the study is needed.
    with open(logs / "stdout", "wb") as stdout, open(logs / "stderr", "wb") as stderr:
        env = {k: v for k, v in os.environ.items() if k not in RUNNER.env}
        proc = subprocess.Popen(argv, stdout=stdout, stderr=stderr, env=env)
    yield out, proc, logs
    if proc.poll() is None:  # a run of a few tests did not need it
        proc.kill()
        proc.wait()


@pytest.fixture(scope="module")
def study(study_process):
    """The finished study: (DIR, its stdout, results.json)."""
    out, proc, logs = study_process
    proc.wait(timeout=600)
    stderr = (logs / "stderr").read_text(encoding="utf-8")
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    stdout = (logs / "stdout").read_text(encoding="utf-8")
    return out, stdout, json.loads((out / "results.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def demos_file(tmp_path_factory) -> Path:
    """A small simulated study (2 demonstrators) written by ``demos simulate``."""
    path = tmp_path_factory.mktemp("demos") / "demos.jsonl"
    assert_ok(run("demos", "simulate", path, "--demonstrators", 2, "--seed", 3))
    return path


@pytest.fixture(scope="module")
def tea():
    return load_activity("tea-making")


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


def test_every_command_is_covered() -> None:
    paths = {p for p, _ in COMMANDS}
    assert {("study",), ("personalize",), ("optimum",), ("list",), ("explain",), ("demos", "simulate"),
            ("demos", "check"), ("repo", "import"), ("repo", "export"), ("repo", "list")} <= paths


@pytest.mark.parametrize("path, command", COMMANDS, ids=[" ".join(p) or "assistlearn" for p, _ in COMMANDS])
def test_help(path: tuple[str, ...], command) -> None:
    result = run(*path, "--help")
    assert_ok(result)
    assert "Usage: assistlearn" in result.stdout
    for param in command.params:
        if param.name == "help":
            continue
        if param.param_type_name == "argument":
            assert param.name in result.stdout, param.name
        else:
            for opt in [*param.opts, *param.secondary_opts]:
                assert opt in result.stdout, opt
    for name in getattr(command, "commands", {}):
        assert name in result.stdout


# -- 5. bad input: one line naming the file, status 2, the repository unchanged ----------

BAD_RECORDS = {
    "missing field": (lambda r: r.pop("behavior"), "field 'behavior'"),
    "unknown behavior": (lambda r: r.update(behavior="dance"), "field 'behavior'"),
    "unknown functioning state": (lambda r: r["scenario"].update(functioning="sleepy"), "field 'scenario.functioning'"),
    "joints of wrong shape": (lambda r: r["joints"][3].pop(), "field 'joints"),
    "NaN in joints": (lambda r: r["joints"][3].__setitem__(2, float("nan")), "field 'joints"),
}


def bad_file(demos_file: Path, folder: Path, case: str, *, new_ids: bool = False) -> Path:
    """``demos_file`` with line 5 spoiled as ``BAD_RECORDS[case]`` says."""
    bad = edit_line(demos_file, folder / "bad.jsonl", 5, BAD_RECORDS[case][0])
    if new_ids:  # so that only the spoiled record is wrong for a repository that has the others
        bad.write_text(bad.read_text(encoding="utf-8").replace('"id": "', '"id": "new-'), encoding="utf-8")
    return bad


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
def corrupt_db(tmp_path) -> Path:
    path = tmp_path / "corrupt.db"
    path.write_bytes(np.random.default_rng(0).bytes(8192))
    return path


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
    assert_user_error(run("personalize", "--tree", tree, "--out", out, "--episodes", EPISODES, "--runs", 1), tree)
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


# -- 2. the study's files (these wait for the study) --------------------------------------


def test_study_prints_where_its_files_are(study) -> None:
    out, stdout, _ = study
    text = " ".join(stdout.split())
    assert f"results: {out / 'results.json'}" in text
    assert f"report: {out / 'report.html'}" in text


def test_results_lfd(study, tea) -> None:
    lfd = study[2]["lfd"]
    assert 0.0 <= lfd["cv_accuracy"] <= 1.0
    assert len(tea.behavior_ids) == 9
    assert set(lfd["per_behavior"]) == set(tea.behavior_ids)
    for behavior, rates in lfd["per_behavior"].items():
        for key in ("tpr", "fnr", "fpr"):
            assert 0.0 <= rates[key] <= 1.0, (behavior, key)
        assert rates["tpr"] + rates["fnr"] == pytest.approx(1.0), behavior
    assert type(lfd["n_demonstrations"]) is int and type(lfd["n_usable"]) is int
    assert 0 < lfd["n_usable"] <= lfd["n_demonstrations"]
    assert sum(r["support"] for r in lfd["per_behavior"].values()) == lfd["n_usable"]


def test_results_label_counts_cover_the_usable_demonstrations(study) -> None:
    results = study[2]
    speech, movement = results["labels"]["speech"], results["labels"]["movement"]
    assert set(speech) == {"assertive", "suggestive", "other"}
    assert set(movement) == {"high", "medium", "low"}
    assert sum(speech.values()) == results["lfd"]["n_usable"]
    assert sum(movement.values()) == results["lfd"]["n_usable"]


def test_results_personalization_records(study) -> None:
    records = study[2]["personalization"]
    assert {r["method"] for r in records} == {"lfd_rl", "rl_only"}
    assert {r["compliance"] for r in records} == {1.0, 0.9}
    assert {r["user"] for r in records} == set(PAPER_USERS)
    keys = {(r["method"], r["compliance"], r["user"]) for r in records}
    assert len(keys) == len(records) == 2 * 2 * len(PAPER_USERS)  # one per (method, compliance, user)
    for r in records:
        conv = r["convergence_episode"]
        assert conv is None or (type(conv) is int and 0 <= conv < EPISODES), conv
        assert r["converged"] == (conv is not None)
        assert type(r["first_episode_steps"]) is float and r["first_episode_steps"] >= 1
        assert type(r["optimal_return"]) is float


def test_figures_are_png_files(study) -> None:
    out, _, results = study
    figures = sorted((out / "figures").glob("*.png"))
    assert {Path(p) for k, p in results["files"].items() if k != "report"} == set(figures)
    assert len(figures) >= 5
    for png in figures:
        data = png.read_bytes()
        assert data[:8] == PNG_SIGNATURE, png
        assert data[12:16] == b"IHDR", png
        width, height = struct.unpack(">II", data[16:24])
        assert width >= 200 and height >= 200, (png, width, height)
        assert len(data) > 10_000, png


def test_report_references_every_figure(study) -> None:
    out, _, results = study
    assert results["files"]["report"] == str(out / "report.html")
    page = (out / "report.html").read_text(encoding="utf-8")
    sources = set(re.findall(r"<img src='([^']+)'", page))
    assert sources == {f"figures/{p.name}" for p in (out / "figures").glob("*.png")}


def test_the_saved_cart_loads_and_explains_itself(study, tea) -> None:
    out, _, results = study
    path = out / "models" / "cart.skops"
    assert results["lfd"]["model"] == str(path)
    policy = CARTPolicy.load(path)
    assert set(map(str, policy.classes_)) <= set(tea.behavior_ids)
    rules = policy.explain()
    assert rules == results["lfd"]["rules"]
    result = run("explain", path)
    assert_ok(result)
    assert "behavior:" in result.stdout
    printed = {line.strip() for line in result.stdout.splitlines()}
    assert {line.strip() for line in rules.splitlines()} <= printed


def test_the_repository_holds_every_demonstration(study) -> None:
    out, _, results = study
    db = out / "behaviors.db"
    assert results["repository"] == str(db)
    assert not (out / "behaviors.db.building").exists()
    with Repository(db, create=False) as repo:
        assert repo.count() == results["lfd"]["n_demonstrations"]
        assert sum(d.usable for d in repo.demonstrations()) == results["lfd"]["n_usable"]
        n_milk = repo.count(behavior="ask_milk")
    assert n_milk > 0
    result = run("repo", "list", "--db", db, "--behavior", "ask_milk")
    assert_ok(result)
    assert result.stdout.lstrip().startswith(f"{n_milk} demonstrations")
    assert "ask_sugar" not in result.stdout


@pytest.fixture
def after_study(study, tmp_path) -> Path:
    """A copy of the study's folder: where a good study ran."""
    return Path(shutil.copytree(study[0], tmp_path / "out"))


@pytest.mark.parametrize("case", BAD_RECORDS)
def test_study_with_a_bad_demonstration_file_changes_nothing(case, demos_file, after_study, tmp_path) -> None:
    bad = bad_file(demos_file, tmp_path, case)
    before, db_bytes = snapshot(after_study), (after_study / "behaviors.db").read_bytes()
    result = run("study", "--demos", bad, "--out", after_study, "--episodes", EPISODES, "--runs", 1)
    record_id = json.loads(demos_file.read_text(encoding="utf-8").splitlines()[4])["id"]
    assert_user_error(result, bad, f"line 5, id '{record_id}'", BAD_RECORDS[case][1])
    assert (after_study / "behaviors.db").read_bytes() == db_bytes
    assert snapshot(after_study) == before


def test_study_with_an_empty_demonstration_file(after_study, tmp_path) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("", encoding="utf-8")
    before = snapshot(after_study)
    assert_user_error(run("study", "--demos", empty, "--out", after_study, "--episodes", EPISODES), empty)
    assert snapshot(after_study) == before


def test_study_with_a_corrupt_database_changes_nothing(after_study, corrupt_db) -> None:
    before, db_bytes = snapshot(after_study), corrupt_db.read_bytes()
    assert_user_error(run("study", "--database", corrupt_db, "--out", after_study, "--episodes", EPISODES), corrupt_db)
    assert corrupt_db.read_bytes() == db_bytes
    assert snapshot(after_study) == before
