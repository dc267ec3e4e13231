"""What the command says when something is missing or wrong: extras, user errors, bugs, small words."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from rich.text import Text
from typer.main import get_command

from assistlearn import __version__
from assistlearn._text import plural
from assistlearn.cli import app
from assistlearn.errors import AssistlearnError, MissingExtraError, UsageError, require
from cli_support import assert_ok, assert_user_error, edit_line, run


def _run_without(module: str, *argv: str, cwd) -> subprocess.CompletedProcess:
    # The module cannot be imported (None in sys.modules), as when its extra is not installed.
    code = (f"import sys; sys.modules[{module!r}] = None; from assistlearn.cli import main; "
            f"sys.argv = ['assistlearn', *{list(argv)!r}]; main()")
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


@pytest.mark.parametrize("argv, words", [(["optimum", "--user", "bad.yaml"], "bad.yaml: field 'preferred'"),
                                         (["personalize", "--learner", "nope"], "unknown learner 'nope'")])
def test_a_mistake_in_what_is_read_first_is_told_before_the_lfd_loads(argv, words, tmp_path) -> None:
    # scikit-learn (and the study's tables) cost about 2 s of start-up: not for telling a mistake.
    (tmp_path / "bad.yaml").write_text("name: bad\ncompliance: 0.9\n", encoding="utf-8")
    result = _run_without("sklearn", *argv, cwd=tmp_path)
    assert result.returncode == 2 and words in result.stderr and "Traceback" not in result.stderr, result.stderr


@pytest.mark.parametrize("module", ["cv2", "mediapipe"])
def test_a_missing_extra_is_one_line_with_the_install_command(module, tmp_path) -> None:
    video = tmp_path / "clip.mp4"
    video.write_bytes(b"\0" * 64)
    result = _run_without(module, "ingest", "video", str(video), cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ") and "[video] extra" in lines[0]  # mediapipe imports cv2: either names it
    assert lines[0].endswith(": .venv/bin/pip install -e '.[video]'")
    assert len(lines[0]) <= 80, lines[0]  # read in an 80-column terminal


@pytest.mark.parametrize("module", ["cv2", "mediapipe"])
def test_a_missing_video_is_said_before_a_missing_extra(module, tmp_path) -> None:
    result = _run_without(module, "ingest", "video", "clip.mp4", cwd=tmp_path)  # no such file, no extra
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip() == "error: clip.mp4: no such file"


def test_a_missing_core_dependency_names_the_reinstall(tmp_path) -> None:
    with pytest.raises(MissingExtraError, match=r"^testing needs assistlearn_no_such_module: \.venv/bin/pip install -e \.$") as info:
        require("assistlearn_no_such_module", None, "testing")
    assert isinstance(info.value, AssistlearnError) and isinstance(info.value, ImportError)


def _help_texts(command, path=()):
    yield path, command.help or ""
    for param in command.params:
        yield path, getattr(param, "help", None) or ""
    for name, sub in getattr(command, "commands", {}).items():
        yield from _help_texts(sub, path + (name,))


def test_no_help_text_loses_brackets_to_rich_markup() -> None:
    # typer renders help as rich markup: a bare "[video]" is a style tag and vanishes.
    for path, text in _help_texts(get_command(app)):
        assert Text.from_markup(text).plain == text.replace("\\[", "["), (path, text)
    result = run("ingest", "video", "--help")
    assert_ok(result)
    assert "(the [video] extra)" in result.stdout


def test_version() -> None:
    result = run("--version")
    assert_ok(result)
    assert result.stdout.strip() == f"assistlearn {__version__}"


def test_plural() -> None:
    assert (plural(1, "utterance"), plural(0, "utterance"), plural(2, "body", "bodies")) == ("1 utterance", "0 utterances", "2 bodies")


def test_ingest_audio_with_a_transcript_says_1_utterance(tmp_path) -> None:
    wav, transcript = tmp_path / "talk.wav", tmp_path / "talk.txt"
    # The transcript stands in for recognition; the recording is read for its length (3 s).
    from audio_support import write_wav

    write_wav(wav, np.zeros(3 * 16000), 16000)
    transcript.write_text("0.5 2.0 Please pour the water into the cup.\n", encoding="utf-8")
    result = run("ingest", "audio", wav, "--transcript", transcript)
    assert_ok(result)
    assert "1 utterance -> " in result.stdout
    assert len(json.loads((tmp_path / "talk.json").read_text(encoding="utf-8"))) == 1


def test_demos_check_all_lists_every_bad_record(demos_file, tmp_path) -> None:
    bad = edit_line(demos_file, tmp_path / "bad.jsonl", 2, lambda r: r.update(behavior="dance"))
    edit_line(bad, bad, 6, lambda r: r.pop("behavior"))
    first = assert_user_error(run("demos", "check", bad), "line 2")
    assert "line 6" not in first
    result = run("demos", "check", bad, "--all")
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 3 and "line 2" in lines[0] and "line 6" in lines[1], lines
    assert lines[2].startswith(f"{bad}: 2 bad records of ")
    assert_ok(run("demos", "check", demos_file, "--all"))


@pytest.mark.parametrize("option", ["--behavior", "--demonstrator", "--speech"])
def test_repo_list_of_an_unknown_name_is_a_user_error(option, demos_file, tmp_path) -> None:
    db = tmp_path / "x.db"
    assert_ok(run("repo", "import", demos_file, "--db", db))
    assert_user_error(run("repo", "list", "--db", db, option, "nosuch"), "nosuch")


def test_a_bug_shows_its_traceback_and_says_it_is_a_bug(monkeypatch, tmp_path) -> None:
    import assistlearn.users.population as population

    def broken(*args, **kwargs):
        raise ValueError("an internal mistake")

    monkeypatch.setattr(population, "write_population", broken)
    result = run("users", "generate", "--kind", "global", "--out", tmp_path)
    assert result.exit_code == 1, result.output
    assert "Traceback" in result.stderr and "ValueError: an internal mistake" in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith("this is a bug in assistlearn")


def test_a_bad_option_value_is_a_usage_error_and_a_value_error() -> None:
    from assistlearn.users.population import write_population

    with pytest.raises(UsageError, match="unknown kind of user 'nosuch'") as info:
        write_population("unused", None, "nosuch", 1, 0)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("args, words", [
    (("study", "--learner", "pooledd"), "--learner: unknown learner 'pooledd' (choose from pooled, shared, paper)"),
    (("personalize", "--learner", "x"), "--learner: unknown learner 'x' (choose from pooled, shared, paper, limit)"),
    (("assist", "--user", "user4", "--learner", "x"), "--learner: unknown learner 'x'"),
    (("replay", "anna-invite", "--robot", "simm"), "--robot: unknown robot backend 'simm' (choose from console,"),
    (("users", "generate", "--kind", "bystep", "--out", "unused"), "--kind: unknown kind of user 'bystep'"),
])
def test_an_unknown_name_for_an_option_names_the_option(args, words) -> None:
    line = assert_user_error(run(*args), words)
    assert f"see 'assistlearn {' '.join(args[:2 if args[0] == 'users' else 1])} --help'" in line


def test_the_console_robot_never_prints_control_characters():
    import io

    from assistlearn.robot.backends import make_robot

    stream = io.StringIO()
    make_robot("console", stream=stream)._line(0.0, "say", "Fill \x1b[2Jthe kettle\r\x07 \ud800 thé")
    out = stream.getvalue()
    assert out == "[say] Fill \\x1b[2Jthe kettle\\r\\x07 \\ud800 thé\n"
    assert not any(ord(c) < 32 for c in out[:-1])


def test_a_lone_surrogate_is_refused_by_check_and_import_before_a_database_exists(tmp_path) -> None:
    from assistlearn.activities import load_activity
    from assistlearn.demonstrations.jsonl import write_jsonl
    from assistlearn.demonstrations.study import StudyConfig, simulate_study

    demos = [d for d in simulate_study(load_activity("tea-making"), StudyConfig(n_demonstrators=1)) if d.utterances][:2]
    good = tmp_path / "good.jsonl"
    write_jsonl(good, demos)
    records = [json.loads(line) for line in good.read_text().splitlines()]
    records[1]["utterances"][0]["text"] += "\ud800"
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join(json.dumps(r) + "\n" for r in records))  # json escapes the surrogate
    for args in (("demos", "check", bad), ("repo", "import", bad, "--db", tmp_path / "new.db")):
        line = assert_user_error(run(*args), bad, "utterances.0.text")
        assert "not valid Unicode" in line
    assert not (tmp_path / "new.db").exists()


def _skeleton_csv(path, frames: int, far: bool = False):
    from assistlearn.ingest.track import USED_JOINTS

    rows = ["frame,joint,x,y,z"]
    for f in range(frames):
        for i, joint in enumerate(USED_JOINTS):
            x = 1e308 if far and f == 0 and i == 0 else 0.1 * i + 0.01 * f
            rows.append(f"{f},{joint},{x},{0.3 - 0.05 * i},2.0")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_a_one_frame_track_is_unusable_and_a_coordinate_past_any_sensor_is_refused(tmp_path) -> None:
    one = _skeleton_csv(tmp_path / "one.csv", 1)
    result = run("ingest", "skeleton", one)
    assert_ok(result)
    assert "unusable: one frame only" in " ".join(result.output.split())
    far = _skeleton_csv(tmp_path / "far.csv", 10, far=True)
    line = assert_user_error(run("ingest", "skeleton", far), far)
    assert "more than 100 m from the sensor" in line


def test_the_command_line_never_prints_control_characters_from_data() -> None:
    import io

    from assistlearn.cli._common import _Console

    out = io.StringIO()
    _Console(file=out, markup=False, width=200).print("utterance: Fill \x1b[2Jthe kettle\nnext line")
    assert out.getvalue() == "utterance: Fill \\x1b[2Jthe kettle\nnext line\n"


USAGE_ERRORS = [  # a command line click refuses: what the one line says, and whose help it points to
    (("compare-learners", "--compliance", "2"), "--compliance: 2 is not a number in (0, 1]", "compare-learners"),
    (("compare-learners", "--compliance", "nan"), "--compliance: nan is not a number in (0, 1]", "compare-learners"),
    (("users", "generate", "--n", "0"), "--n: Input should be greater than or equal to 1", "users generate"),
    # one value twice would run, and count, every user twice
    (("compare-learners", "--compliance", "1.0", "--compliance", "1"), "--compliance: 1 given twice",
     "compare-learners"),
    (("personalize", "--compliance", "0.9", "--compliance", "0.5", "--compliance", "0.90"),
     "--compliance: 0.9 given twice", "personalize"),
    # no "(Possible options: --out)": difflib found '--out' close to '--nosuch' for the '--' they share
    (("compare-learners", "--nosuch"), "No such option: --nosuch", "compare-learners"),
    (("compare-learners", "--complance", "1"), "No such option: --complance (Possible options: --compliance)",
     "compare-learners"),
    (("--nosuch",), "No such option: --nosuch", ""),
    (("users", "generate", "--n", "3"), "Missing option '--kind'", "users generate"),
    (("demos", "simulate"), "Missing argument 'out'", "demos simulate"),
    (("nosuch",), "No such command 'nosuch'", ""),
    (("users", "nosuch"), "No such command 'nosuch'", "users"),
    (("repo", "list", "extra"), "Got unexpected extra argument(s) (extra)", "repo list"),
    # click leaves this one without its command: no help is named rather than the wrong one
    (("compare-learners", "--compliance"), "Option '--compliance' requires an argument", None),
]


@pytest.mark.parametrize(("args", "says", "command"), USAGE_ERRORS, ids=[" ".join(a) for a, *_ in USAGE_ERRORS])
def test_a_usage_error_is_one_line_naming_what_was_wrong(args, says, command) -> None:
    line = assert_user_error(run(*args), says)  # neither click's usage nor typer's box
    see = "" if command is None else f" (see '{f'assistlearn {command}'.strip()} --help')"
    assert line == f"error: {says}{see}"


def test_a_group_run_bare_still_prints_its_help() -> None:
    result = run("users")
    assert result.exit_code == 2 and "Usage: assistlearn users" in result.output and "error:" not in result.output


def test_the_console_script_gives_the_same_one_line() -> None:
    script = os.path.join(os.path.dirname(sys.executable), "assistlearn")
    env = {k: v for k, v in os.environ.items() if k != "ASSISTLEARN_DEBUG"}
    result = subprocess.run([script, "compare-learners", "--compliance", "2"], capture_output=True, text=True,
                            env=env, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    assert result.stderr == ("error: --compliance: 2 is not a number in (0, 1] "
                             "(see 'assistlearn compare-learners --help')\n")


@pytest.mark.parametrize("args", [("personalize", "--users", ""), ("compare-learners", "--population", "")])
def test_an_empty_list_of_users_is_refused_not_read_as_the_default(args, tmp_path) -> None:
    # a script's --users "$USERS" with the variable unset ran the paper's six (or all 60) unasked
    assert_user_error(run(*args, "--episodes", "20", "--runs", "1", "--out", tmp_path / "o"), "empty item")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("option, kind", [("--user", "user profile"), ("--activity", "activity")])
def test_an_empty_user_or_activity_name_is_said_so_not_read_as_the_folder_dot(option, kind) -> None:
    line = assert_user_error(run("optimum", option, ""), f"an empty name is no {kind} file")
    assert "not a regular file" not in line
