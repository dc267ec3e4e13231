"""Unbounded input: devices, FIFOs, alias bombs, archives that unpack to gigabytes, huge values.

Each case runs the command (in-process, ``cli_support.run``) under a time bound: it must end
at once with one short line and exit status 2, never hang, fill memory or print the value.
"""

from __future__ import annotations

import io
import os
import shutil
import zipfile
from pathlib import Path

import pytest

from cli_support import assert_user_error, run
from session_support import make_session

LINE_LIMIT = 400  # characters of the one error line: a bounded excerpt, never the value
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def command(*args: str | Path, env: dict | None = None) -> str:
    """Run ``assistlearn ARGS``; assert it refused at once (status 2, one short line); return the line.

    "At once" is a bound generous enough for a loaded machine (it was 30 s of a subprocess, which a
    busy CI once exceeded): a hang, or a read of an endless file, is stopped there and fails."""
    line = assert_user_error(run(*args, env=env, within=60))
    assert len(line) < LINE_LIMIT, line[:LINE_LIMIT]
    return line


ALIAS_BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))


@pytest.mark.parametrize("option", ["--user", "--activity"])
def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path, option) -> None:
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(ALIAS_BOMB)
    line = command("optimum", option, bomb)
    assert "aliases" in line and str(bomb) in line


def test_a_fifo_or_a_device_is_never_read(tmp_path) -> None:
    fifo = tmp_path / "skeleton.csv"
    os.mkfifo(fifo)  # no writer: a blocking open would wait for ever
    assert "not a regular file" in command("ingest", "skeleton", fifo)
    (tmp_path / "audio.wav").symlink_to("/dev/zero")  # endless: read whole, it fills memory
    assert "not a regular file" in command("ingest", "audio", tmp_path / "audio.wav")
    assert "not a regular file" in command("optimum", "--user", fifo)
    assert "not a regular file" in command("repo", "list", "--db", fifo)


def test_a_session_with_a_fifo_or_a_device_is_refused(tmp_path) -> None:
    session = make_session(tmp_path / "s1")
    (session / "skeleton.csv").unlink()
    os.mkfifo(session / "skeleton.csv")
    assert "skeleton.csv" in command("ingest", "session", session, "--db", tmp_path / "b.db")
    other = make_session(tmp_path / "s2")
    (other / "audio.wav").symlink_to("/dev/urandom")
    command("ingest", "session", other, "--db", tmp_path / "b.db")
    assert not (tmp_path / "b.db").exists() or (tmp_path / "b.db").stat().st_size == 0


def test_the_file_size_limit_is_settable(tmp_path) -> None:
    profile = tmp_path / "user.yaml"
    profile.write_text("name: big\n" + "#" * 300_000 + "\n")
    line = command("optimum", "--user", profile, env={"ASSISTLEARN_MAX_FILE_MB": "0.1"})
    assert "file too large" in line and "ASSISTLEARN_MAX_FILE_MB" in line
    assert "ASSISTLEARN_MAX_FILE_MB" in command("optimum", "--user", profile, env={"ASSISTLEARN_MAX_FILE_MB": "nan"})


def test_a_model_archive_that_unpacks_too_big_is_refused(tmp_path) -> None:
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("schema.json", b"{" + b" " * (3 * 2**20) + b"}")  # 3 MB of spaces, a few KB zipped
    bomb = tmp_path / "cart.skops"
    bomb.write_bytes(data.getvalue())
    assert bomb.stat().st_size < 100_000
    line = command("explain", bomb, env={"ASSISTLEARN_MAX_FILE_MB": "1"})
    assert "too large unpacked" in line and str(bomb) in line


def test_a_huge_bad_value_is_shown_as_a_short_excerpt(tmp_path) -> None:
    bundled = Path(__file__).parents[1] / "src" / "assistlearn" / "users" / "profiles" / "user1.yaml"
    profile = tmp_path / "user.yaml"
    profile.write_text(bundled.read_text().replace("compliance: 1.0", "compliance: " + "x" * 1_000_000))
    line = command("optimum", "--user", profile)
    assert "compliance" in line and "x" * 100 not in line


USER1 = Path(__file__).parents[1] / "src" / "assistlearn" / "users" / "profiles" / "user1.yaml"
NESTED_YAML = "name: deep\npreferred:\n" + "".join("  " * (i + 1) + "- \n" for i in range(200))


@pytest.mark.parametrize("text, words", [
    (USER1.read_text() + "compliance: 0.5\n", "key 'compliance' given twice at line"),  # which one was meant?
    (USER1.read_text().replace("compliance: 1.0", "compliance: " + "9" * 5000), "an integer of 5000 digits"),
    (NESTED_YAML, "nested more than 64 levels deep"),
    ("name: big\ndescription: " + "x" * (5 * 2**20) + "\n", "the limit is 4 MB, for a YAML file"),
])
def test_a_yaml_file_python_cannot_hold_is_one_line(tmp_path, text, words) -> None:
    # Each would otherwise be a traceback (int conversion, recursion) or minutes and gigabytes of parsing.
    profile = tmp_path / "user.yaml"
    profile.write_text(text)
    line = command("optimum", "--user", profile)
    assert words in line and str(profile) in line


def test_a_number_written_1e_3_is_a_number(tmp_path) -> None:
    # YAML 1.1 reads 1e-3 (no dot) as text; JSON and YAML 1.2 as a number, and so do we.
    from assistlearn.users import load_profile

    profile = tmp_path / "user.yaml"
    profile.write_text(USER1.read_text().replace("compliance: 1.0", "compliance: 9e-1"))
    assert load_profile(profile).compliance == 0.9


@pytest.mark.parametrize("line, words", [
    ('{"id": "a", "id": "b"}', "key 'id' given twice"),
    ('{"id": ' + "9" * 5000 + "}", "an integer of 5000 digits"),
    ("[" * 100_000, "nested too deeply"),
])
def test_a_json_record_python_cannot_hold_is_one_line(tmp_path, line, words) -> None:
    demos = tmp_path / "demos.jsonl"
    demos.write_text(line + "\n")
    assert words in command("demos", "check", demos)
    body = tmp_path / "body.json"
    body.write_text(line)
    assert words in command("ingest", "skeleton", body)


def test_a_bag_folder_whose_metadata_is_hostile_is_one_line(tmp_path) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information:\n" + NESTED_YAML)
    assert "not a ROS 2 bag: its metadata.yaml is not valid YAML (nested more than" in command("ingest", "skeleton", bag)
    (bag / "metadata.yaml").write_bytes(b"\xc6\xff" * 100)
    assert "metadata.yaml: not utf-8 text" in command("ingest", "skeleton", bag)


@pytest.mark.parametrize("mode", ["file", "message", "FILE"])
def test_a_bag_folder_whose_metadata_says_compressed_is_refused_before_rosbags_unpacks_it(tmp_path, mode) -> None:
    bag = tmp_path / "bag"
    shutil.copytree(EXAMPLES / "recording", bag)
    metadata = (bag / "metadata.yaml").read_text()
    (bag / "metadata.yaml").write_text(metadata.replace("compression_format: ''", "compression_format: zstd")
                                       .replace("compression_mode: ''", f"compression_mode: {mode}"))
    # was backports.zstd's ZstdError traceback (file), or rosbags unpacking without a bound
    assert command("ingest", "skeleton", bag) == (f"error: {bag}: field 'compression_mode': a compressed bag: "
                                                  "decompress it first (ros2 bag decompress), or record it "
                                                  "without compression")


@pytest.mark.parametrize("compliance, words", [
    ("1.0e-300", "complies too rarely (compliance 1e-300)"),  # finishable, beyond a float's precision
    ("0.0", "with compliance 0"),  # not a missing demonstration: nothing helps
])
def test_a_user_who_almost_never_complies_is_told_by_the_compliance(tmp_path, compliance, words) -> None:
    profile = tmp_path / "user.yaml"
    profile.write_text(USER1.read_text().replace("compliance: 1.0", f"compliance: {compliance}"))
    line = command("optimum", "--user", profile)
    assert words in line and "field 'compliance'" in line


def test_a_compliance_option_too_small_to_compute_is_one_line() -> None:
    assert "complies too rarely (compliance 1e-16)" in command("optimum", "--user", "user4", "--compliance", "1e-16")


def test_demonstrations_without_movement_are_one_line_and_make_no_repository(tmp_path, demos_file) -> None:
    import json

    first = json.loads(Path(demos_file).read_text().splitlines()[0])
    still = tmp_path / "still.jsonl"
    still.write_text(json.dumps({**first, "joints": first["joints"][:1]}) + "\n")  # one frame: no movement
    db = tmp_path / "new.db"
    line = command("repo", "import", still, "--db", db)
    assert "no demonstration has two frames or more" in line and str(still) in line
    assert not db.exists()
    long_id = tmp_path / "long.jsonl"
    long_id.write_text(json.dumps({**first, "id": "x" * 300}) + "\n")  # more than the repository's VARCHAR(255)
    assert "field 'id': expected 1 to 255 characters, got 300" in command("demos", "check", long_id)


def test_a_record_a_new_repository_would_refuse_makes_none(tmp_path) -> None:
    session = make_session(tmp_path / "s1")
    (session / "transcript.txt").write_text("0.2 1.8 fill\x00 the kettle\n")  # SQLite keeps a NUL, PostgreSQL cannot
    db = tmp_path / "new.db"
    assert "NUL character" in command("ingest", "session", session, "--db", db)
    assert not db.exists()


def test_two_users_of_one_name_are_refused_not_merged(tmp_path) -> None:
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(USER1.read_text().replace("name: user1", "name: u"))
    line = command("personalize", "--users", tmp_path, "--episodes", "20", "--runs", "1", "--out", tmp_path / "out")
    assert "the user name 'u' is also the name of" in line and "b.yaml" in line
    assert "is given twice" in command("compare-learners", "--population", "user4,user4", "--out", tmp_path / "out")


def test_a_compliance_whose_episodes_outrun_the_simulator_is_refused_before_it_misleads(tmp_path) -> None:
    # At 0.001 an episode takes 12,000 turns with the best help: cut at 10,000, a learner's return read
    # above the optimum and "converged" at episode 0. At 0.01 (1,200 turns) it runs.
    line = command("personalize", "--users", "user1", "--compliance", "0.001", "--episodes", "20", "--runs", "1",
                   "--out", tmp_path / "low")
    assert "user1 at compliance 0.001" in line and "12,000 turns on average" in line and "field 'compliance'" in line
    assert not (tmp_path / "low").exists()


def test_episodes_that_outrun_the_simulator_name_the_field_that_makes_them_slow(tmp_path) -> None:
    # A user who follows the help but seldom completes a step when focused (0.002, no noise): the
    # slow field is the profile's activity_response, not the compliance.
    from types import SimpleNamespace

    import numpy as np

    from assistlearn.activities import load_activity
    from assistlearn.errors import UnfinishableError
    from assistlearn.experiments.cases import UserCase, check_fits
    from assistlearn.users import load_profile

    profile = tmp_path / "slow.yaml"
    text = USER1.read_text().replace("compliance: 1.0", "compliance: 0.9").replace("noise: 0.2", "noise: 0.0")
    profile.write_text(text + "activity_response:\n  focused: {completed: 0.002, repeating: 0.998}\n")
    tea = load_activity("tea-making")
    case = UserCase.build(tea, load_profile(profile), 0, 0, 0.9, 20)
    mask = np.ones((tea.n_states, tea.n_actions), bool)
    check_fits(case, 0, SimpleNamespace(turns=(1000.0, 300.0)), 10_000, mask)  # fits: nothing said
    with pytest.raises(UnfinishableError) as refused:
        check_fits(case, 0, SimpleNamespace(turns=(6000.0, 1700.0)), 10_000, mask)
    assert refused.value.field == "activity_response.focused.completed" and "0.002" in refused.value.message


def test_a_drift_entry_in_every_episode_is_refused_before_its_tables_fill_memory(tmp_path) -> None:
    """A case's phases are solved together: 1,000 phases of tea-making would need 58 GB of tables at once."""
    user = tmp_path / "restless.yaml"
    entries = "".join(f"  - {{from_episode: {e}, preferred: {{speech: {('other', 'assertive')[e % 2]}}}}}\n"
                      for e in range(1, 1000))
    user.write_text(f"name: restless\npreferred: {{speech: assertive, movement: high}}\ndrift:\n{entries}")
    for args in (("personalize", "--users", user, "--out", tmp_path / "p"),
                 ("compare-learners", "--population", user, "--out", tmp_path / "c")):
        line = command(*args, "--episodes", "1000", "--runs", "1", "--compliance", "1")
        assert f"{user}: field 'drift'" in line and "1,000 phases" in line and "fewer drift entries" in line
    assert not (tmp_path / "p").exists() and not (tmp_path / "c").exists()
