"""Names from files are never paths, links never lead out of a session, errors never echo contents.

Each command runs with a working folder ``work/`` as the current folder; whatever a
file says, nothing is written outside it, and a refused file gives one line naming
the file and the field, without the file's contents.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from assistlearn._files import SAFE_NAME, file_stem
from assistlearn._text import name_problem, printable
from cli_support import assert_ok, assert_user_error, run, snapshot
from names_support import HOSTILE, hostile_names
from session_support import make_session, write_skeleton

SECRET = "SECRET-CONTENT:x:0:0:root:/root:/bin/bash"


@pytest.fixture
def work(tmp_path, monkeypatch) -> Path:
    """The working folder, made the current folder; ``tmp_path`` around it holds what must not change."""
    folder = tmp_path / "a" / "work"
    folder.mkdir(parents=True)
    (tmp_path / "secret.txt").write_text(SECRET + "\n", encoding="utf-8")
    monkeypatch.chdir(folder)
    return folder


def outside(work: Path) -> dict[str, str]:
    """Every file under the test's folder that is not in ``work``."""
    root = work.parent.parent
    return {k: v for k, v in snapshot(root).items() if not k.startswith("a/work/")}


@pytest.mark.parametrize("name", ["../../x", "/tmp/x", "..", ".hidden", "a/b", "a\\b", "é", "x" * 200, "ok\n", ""])
def test_a_file_stem_is_one_safe_component(name) -> None:
    stem = file_stem(name)
    assert re.fullmatch(SAFE_NAME, stem) and "/" not in stem and not stem.startswith(".")
    assert file_stem(name) == stem and (stem == name) == bool(re.fullmatch(SAFE_NAME, name))


def test_file_stems_of_different_names_differ() -> None:
    assert len({file_stem(n) for n in ["../x", "./x", "_x", "x/", "x"]}) == 5


@pytest.mark.parametrize("id_", ["../../x", "/tmp/x", ".x", "a/b"])
def test_a_session_id_that_is_a_path_is_refused(id_, work) -> None:
    make_session(work / "sessions" / "s1", id_=json.dumps(id_))
    before = outside(work)
    assert_user_error(run("ingest", "session", "sessions", "--db", "b.db"), "scenario.yaml", "field 'id'")
    for command in (("teach", "--from", "sessions", "--db", "b.db", "--robot", "sim"),):
        assert_user_error(run(*command), "scenario.yaml", "field 'id'")
    assert outside(work) == before


def test_a_session_folder_named_unsafely_needs_an_id(work) -> None:
    make_session(work / "sessions" / "a b;c")
    assert_user_error(run("ingest", "session", "sessions", "--db", "b.db"), "scenario.yaml", "field 'id'")


@pytest.mark.parametrize("name", ["../../ESCAPED", "/tmp/ESCAPED", "a/b", ".hidden"])
def test_a_profile_name_that_is_a_path_is_refused(name, work) -> None:
    profile = work / "evil.yaml"
    profile.write_text(f"name: {json.dumps(name)}\npreferred: {{speech: suggestive, movement: high}}\n", encoding="utf-8")
    before = outside(work)
    for command in (("assist", "--user", profile, "--out", "out", "--robot", "sim", "--max-turns", 1),
                    ("optimum", "--user", profile)):
        assert_user_error(run(*command), profile, "field 'name'")
    assert outside(work) == before
    assert not (work / "out").exists()


def test_replay_of_a_demonstration_whose_id_is_a_path_writes_in_the_working_folder(demos_file, work) -> None:
    records = [json.loads(x) for x in demos_file.read_text(encoding="utf-8").splitlines()[:2]]
    records[1]["id"] = "../../x"
    demos = work / "demos.jsonl"
    demos.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    assert_ok(run("repo", "import", demos, "--db", "b.db"))
    before = outside(work)
    assert_ok(run("replay", "../../x", "--db", "b.db", "--robot", "sim"))
    assert outside(work) == before
    gifs = list(work.glob("*.gif"))
    assert [g.name for g in gifs] == [f"{file_stem('../../x')}.gif"]


# -- links out of a session folder, and contents in errors ------------------------------


@pytest.mark.parametrize("name", ["scenario.yaml", "transcript.txt", "skeleton.csv", "audio.wav"])
def test_a_link_out_of_the_session_folder_is_refused_without_its_contents(name, work) -> None:
    session = make_session(work / "sessions" / "s1")
    (session / name).unlink(missing_ok=True)
    (session / name).symlink_to(work.parent.parent / "secret.txt")
    line = assert_user_error(run("ingest", "session", "sessions", "--db", "b.db"), name, "outside its session folder")
    assert "SECRET" not in line and "root" not in line
    assert not (work / "b.db").exists() or "s1" not in run("repo", "list", "--db", "b.db").output


def test_a_link_inside_the_session_folder_is_read(work) -> None:
    session = make_session(work / "sessions" / "s1")
    write_skeleton(session / "track.csv", wave=0.5)
    (session / "skeleton.csv").unlink()
    (session / "skeleton.csv").symlink_to("track.csv")
    assert_ok(run("ingest", "session", "sessions", "--db", "b.db"))


@pytest.mark.parametrize("name", ["transcript.txt", "skeleton.csv"])
def test_a_bad_session_file_is_named_not_echoed(name, work) -> None:
    session = make_session(work / "sessions" / "s1")
    (session / name).write_text(SECRET + "\n", encoding="utf-8")
    line = assert_user_error(run("ingest", "session", "sessions", "--db", "b.db"), name)
    assert "SECRET" not in line and "root" not in line


# -- control and bidirectional characters in names and ids ------------------------------
# One rule (_text.name_problem) for every name and id a file or a form gives: what is printed,
# stored in the repository or made part of a path reads as what it is.


def test_every_hostile_character_is_refused_naming_it_and_where_it_is() -> None:
    for base in ("anna", "tea-making", "x"):
        for name, kind, at in hostile_names(base):
            problem = name_problem(name)
            assert problem is not None and f"character {at} is {kind} (U+{ord(name[at - 1]):04X})" in problem, name
    assert "a lone surrogate (U+D800)" in name_problem("a\ud800")


@settings(max_examples=300, deadline=None)
@given(st.text(st.characters(codec="utf-8") | st.sampled_from(sorted(HOSTILE)), max_size=12))
def test_a_name_is_kept_exactly_when_the_console_shows_it_as_written(text) -> None:
    assert (name_problem(text) is None) == (printable(text) == text)


@pytest.mark.parametrize("name", ["Zoë", "Łódź", "日本語", "مرحبا", "שלום", "🫖 tea", "a-b_c.d", "tea making", "ÿ"])
def test_names_in_any_script_are_kept(name) -> None:
    assert name_problem(name) is None


SHOES = yaml.safe_load((Path(__file__).parents[1] / "docs" / "activities.md").read_text(encoding="utf-8")
                       .split("```yaml\n")[1].split("```")[0])
"""The docs' example activity."""


def _put(data: dict, where: tuple, value: str) -> dict:
    data = copy.deepcopy(data)
    *path, last = where
    inner = data
    for key in path:
        inner = inner[key]
    inner[last] = value
    return data


@pytest.mark.parametrize("where", [("name",), ("behaviors", 0, "id"), ("behaviors", 0, "name"), ("steps", 1, "id")])
def test_an_activity_name_or_id_with_a_hostile_character_is_one_line(where, work) -> None:
    value = SHOES[where[0]] if len(where) == 1 else SHOES[where[0]][where[1]][where[2]]
    field = ".".join(map(str, where))
    for name, kind, at in hostile_names(value):
        path = work / "hostile.yaml"
        path.write_text(yaml.safe_dump(_put(SHOES, where, name)), encoding="utf-8")
        line = assert_user_error(run("optimum", "--activity", path, "--user", "user1"), path, f"field '{field}'")
        assert f"character {at} is {kind}" in line, (name, line)
    path.write_text(yaml.safe_dump(SHOES), encoding="utf-8")
    assert_ok(run("optimum", "--activity", path, "--user", "user1"))


@pytest.mark.parametrize("field, value", [("name", "user9"), ("kind", "by-step")])
def test_a_profile_name_or_kind_with_a_hostile_character_is_one_line(field, value, work) -> None:
    profile = work / "hostile.yaml"
    for name, kind, at in hostile_names(value):  # "user9\n" matched the name's pattern (`$` before a newline)
        data = {"name": "u", "preferred": {"speech": "assertive", "movement": "high"}, field: name}
        profile.write_text(yaml.safe_dump(data), encoding="utf-8")
        line = assert_user_error(run("optimum", "--user", profile), profile, f"field '{field}'")
        assert f"character {at} is {kind}" in line, (name, line)
    assert not (work / "sessions").exists()


@pytest.mark.parametrize("field", ["id", "demonstrator", "activity", "behavior", "scenario.step"])
def test_a_demonstration_name_or_id_with_a_hostile_character_is_refused_by_check_and_import(field, demos_file,
                                                                                           work) -> None:
    first = json.loads(demos_file.read_text(encoding="utf-8").splitlines()[0])
    value = first["scenario"]["step"] if field == "scenario.step" else first[field]
    names = [*hostile_names(value), (value + "\ud800", "a lone surrogate", len(value) + 1)]
    for i, (name, kind, at) in enumerate(names):
        record = copy.deepcopy(first)
        (record["scenario"] if field == "scenario.step" else record)[field.split(".")[-1]] = name
        demos = work / "hostile.jsonl"
        demos.write_text(json.dumps(record) + "\n", encoding="utf-8")
        commands = [("demos", "check", demos)] + ([("repo", "import", demos, "--db", "b.db")] if i % 4 == 0 else [])
        for command in commands:
            line = assert_user_error(run(*command), demos, f"field '{field}'")
            assert f"character {at} is {kind}" in line, (name, line)
    assert not (work / "b.db").exists()


@pytest.mark.parametrize("field", ["id", "demonstrator"])
def test_a_session_id_or_demonstrator_with_a_hostile_character_is_one_line(field, work) -> None:
    for j, (name, kind, at) in enumerate(hostile_names("anna-1")):
        session = make_session(work / "sessions" / f"s{j}")
        scenario = session / "scenario.yaml"
        data = {**yaml.safe_load(scenario.read_text(encoding="utf-8")), field: name}
        scenario.write_text(yaml.safe_dump(data), encoding="utf-8")
        line = assert_user_error(run("ingest", "session", session, "--db", "b.db"), "scenario.yaml", f"field '{field}'")
        assert f"character {at} is {kind}" in line, (name, line)
    assert not (work / "b.db").exists()


def test_a_robot_id_with_a_hostile_character_is_one_line(work) -> None:
    for name, kind, at in hostile_names("room-1")[::4]:
        line = assert_user_error(run("assist", "--user", "user1", "--robot-id", name, "--out", "out", "--max-turns", 1),
                                 "robot id")
        assert f"character {at} is {kind}" in line, (name, line)
    assert not (work / "out").exists()
