"""Values that are not numbers: every number in a user's file and every numeric option is finite and in range.

A file's NaN or infinity gives one line naming the file and the field, exit status
2; an option's is refused as the command line is parsed, naming the option.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.main import get_command

from assistlearn.cli import app
from assistlearn.errors import AssistlearnError
from assistlearn.activities.lexicon import SpeechLexicon
from cli_support import assert_user_error, run

PROFILE = "name: u\npreferred: {speech: suggestive, movement: high}\n"


@pytest.mark.parametrize(("extra", "field"), [
    ("compliance: .nan\n", "compliance"),
    ("noise: .nan\n", "noise"),
    ("persistence: .inf\n", "persistence"),
    ("activity_persistence: -.inf\n", "activity_persistence"),
    ("lapse: {distracted: .nan}\n", "lapse.distracted"),
    ("declines: {invite: .nan}\n", "declines.invite"),
    ("seed: 1.0e+300\n", "seed"),
    ("drift:\n  - from_episode: 3\n    compliance: .nan\n", "drift.0.compliance"),
    ("drift:\n  - from_episode: .inf\n", "drift.0.from_episode"),
])
def test_a_profile_number_that_is_not_finite_is_one_line(extra, field, tmp_path) -> None:
    profile = tmp_path / "u.yaml"
    profile.write_text(PROFILE + extra, encoding="utf-8")
    assert_user_error(run("optimum", "--user", profile), profile, f"field '{field}'")


@pytest.mark.parametrize(("edit", "field"), [
    (lambda r: r.update(rate_hz=float("inf")), "rate_hz"),
    (lambda r: r.update(rate_hz=float("nan")), "rate_hz"),
    (lambda r: r.update(utterances=[{"start": float("nan"), "end": 1.0, "text": "hi"}]), "utterances.0.start"),
    (lambda r: r.update(number=1e300), "number"),
    (lambda r: r["joints"][0].__setitem__(1, float("-inf")), "joints.0.left_elbow_pitch"),
])
def test_a_demonstration_number_that_is_not_finite_is_one_line(edit, field, demos_file, tmp_path) -> None:
    records = [json.loads(x) for x in demos_file.read_text(encoding="utf-8").splitlines()[:3]]
    edit(records[1])
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")  # NaN, Infinity literals
    line = assert_user_error(run("demos", "check", bad), bad, "line 2", f"field '{field}'")
    assert "finite" in line or "range" in line or "non-finite" in line


def test_an_activity_number_that_is_not_finite_is_one_line(demos_file, tmp_path) -> None:
    from importlib import resources

    text = (resources.files("assistlearn.activities") / "data" / "tea-making.yaml").read_text(encoding="utf-8")
    assert "{number: 2," in text
    activity = tmp_path / "tea.yaml"
    activity.write_text(text.replace("{number: 2,", "{number: .nan,"), encoding="utf-8")
    assert_user_error(run("demos", "check", demos_file, "--activity", activity), activity,
                      "field 'demonstrations.1.number'", "not a finite number")


def test_a_lexicon_number_that_is_not_finite_names_the_field(tmp_path) -> None:
    lexicon = tmp_path / "lexicon.yaml"
    lexicon.write_text("imperative_verbs: [go, .nan]\n", encoding="utf-8")
    with pytest.raises(AssistlearnError, match=r"field 'imperative_verbs.1': not a finite number"):
        SpeechLexicon.from_yaml(lexicon)


# -- YAML 1.2: what a user wrote is what is read -------------------------------------------


@pytest.mark.parametrize(("extra", "field", "written"), [
    ("seed: 1:30\n", "seed", "'1:30'"),  # YAML 1.1: sexagesimal 90
    ("seed: 1_000\n", "seed", "'1_000'"),  # YAML 1.1: 1000
    ("seed: 0b11\n", "seed", "'0b11'"),  # YAML 1.1: 3
    ("compliance: 1:30.5\n", "compliance", "'1:30.5'"),  # YAML 1.1: 90.5
    ("drift:\n  - from_episode: 1:30\n", "drift.0.from_episode", "'1:30'"),
    ("drift:\n  - from_episode: 2\n    compliance: 1_0.5\n", "drift.0.compliance", "'1_0.5'"),
])
def test_a_yaml_1_1_number_form_is_text_named_by_its_field(extra, field, written, tmp_path) -> None:
    profile = tmp_path / "u.yaml"
    profile.write_text(PROFILE + extra, encoding="utf-8")
    assert_user_error(run("optimum", "--user", profile), profile, f"field '{field}'", written)


@pytest.mark.parametrize(("written", "seed"), [("017", 17), ("0x10", 16), ("0o17", 15), ("+12", 12)])
def test_a_yaml_integer_is_read_by_yaml_1_2(written, seed, tmp_path) -> None:
    from assistlearn.users import load_profile

    profile = tmp_path / "u.yaml"
    profile.write_text(PROFILE + f"seed: {written}\n", encoding="utf-8")
    assert load_profile(profile).seed == seed  # YAML 1.1: 017 is octal 15, 0o17 text


def test_yes_and_on_are_text_not_booleans(tmp_path) -> None:
    from importlib import resources

    from assistlearn.activities import load_activity

    text = (resources.files("assistlearn.activities") / "data" / "tea-making.yaml").read_text(encoding="utf-8")
    activity = tmp_path / "tea.yaml"
    activity.write_text(text.replace("optional: true", "optional: yes", 1), encoding="utf-8")
    with pytest.raises(AssistlearnError, match=r"optional'.*'yes' is not of type 'boolean'"):
        load_activity(activity)


def test_a_written_profile_reads_back_as_written() -> None:
    from assistlearn._syntax import parse_yaml
    from assistlearn.users.population import profile_yaml

    profile = {"name": "u", "description": "0o17", "kind": "1e3", "preferred": {"speech": "yes"}, "seed": 17}
    assert parse_yaml(profile_yaml(profile)) == profile
    assert yaml.safe_load(profile_yaml(profile)) == profile  # and by a YAML 1.1 reader


# -- options: every float option of every command, and every seed ------------------------


def _options(command, path: tuple[str, ...] = ()):
    if hasattr(command, "commands"):
        for name, sub in command.commands.items():
            yield from _options(sub, (*path, name))
        return
    for param in command.params:
        if param.opts[0].startswith("--") and not param.hidden:
            yield path, param


def _is_float(param) -> bool:
    annotation = param.type_descriptor.annotation  # float, Optional[float], list[float]
    return annotation is float or float in getattr(annotation, "__args__", ())


OPTIONS = list(_options(get_command(app)))
FLOATS = [(p, o.opts[0]) for p, o in OPTIONS if _is_float(o)]
SEEDS = [(p, o.opts[0]) for p, o in OPTIONS if o.name == "seed"]


def test_the_options_are_found() -> None:
    assert {(("study",), "--lam"), (("study",), "--alpha-power"), (("personalize",), "--compliance"),
            (("optimum",), "--compliance")} <= set(FLOATS)
    assert {("study", "--seed"), ("assist", "--seed"), ("demos", "simulate", "--seed")} <= {(*p, o) for p, o in SEEDS}


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e308"])
@pytest.mark.parametrize(("path", "option"), FLOATS, ids=lambda x: " ".join(x) if isinstance(x, tuple) else x)
def test_a_float_option_is_finite_and_in_range(path, option, value) -> None:
    line = assert_user_error(run(*path, option, value), f"{option}: {value} is not a number in ")  # as parsed
    assert line.endswith(f" (see 'assistlearn {' '.join(path)} --help')")


@pytest.mark.parametrize("value", ["-1", str(2**32), "1e3"])
@pytest.mark.parametrize(("path", "option"), SEEDS, ids=lambda x: " ".join(x) if isinstance(x, tuple) else x)
def test_a_seed_option_is_a_non_negative_32_bit_integer(path, option, value) -> None:
    assert_user_error(run(*path, option, value), f"{option}: ")
