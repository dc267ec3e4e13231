"""JSON Lines demonstrations: round trips and one clear error per kind of bad input."""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from assistlearn.activities import load_activity
from assistlearn.demonstrations import JOINT_NAMES, Demonstration, Utterance
from assistlearn.demonstrations.jsonl import DEMONSTRATION_SCHEMA, read_jsonl, write_jsonl
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.errors import DemonstrationError
from assistlearn.states import ActivityState, FunctioningState, MovementLabel, SpeechLabel
from names_support import name_characters

TEA = load_activity("tea-making")


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    return simulate_study(TEA, StudyConfig(n_demonstrators=2, seed=3))


def _record(demos: list[Demonstration]) -> dict:
    return demos[1].to_dict()


# -- round trips ---------------------------------------------------------------
def test_round_trip_of_a_study(tmp_path: Path, demos: list[Demonstration]) -> None:
    path = write_jsonl(tmp_path / "sub" / "study.jsonl", demos)
    back = read_jsonl(path, activity=TEA)
    assert back == demos
    assert [np.array_equal(a.joints, b.joints) for a, b in zip(back, demos)] == [True] * len(demos)
    assert len(path.read_text().splitlines()) == len(demos)


def test_written_records_match_the_published_schema(tmp_path: Path, demos: list[Demonstration]) -> None:
    path = write_jsonl(tmp_path / "s.jsonl", demos[:5])
    for line in path.read_text().splitlines():
        jsonschema.Draft202012Validator(DEMONSTRATION_SCHEMA).validate(json.loads(line))


_finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
_text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)


@st.composite
def demonstrations(draw) -> Demonstration:
    n_utt = draw(st.integers(0, 3))
    times = sorted(draw(st.lists(st.floats(0, 100, allow_nan=False), min_size=2 * n_utt, max_size=2 * n_utt)))
    utterances = tuple(
        Utterance(times[2 * i], times[2 * i + 1], draw(_text), draw(st.none() | st.just("a.wav")))
        for i in range(n_utt)
    )
    return Demonstration(
        id=draw(st.text(name_characters, min_size=1, max_size=12)),
        demonstrator=draw(st.text(name_characters, min_size=1, max_size=8)),
        activity="tea-making",
        number=draw(st.integers(1, 18)),
        behavior=draw(st.sampled_from(TEA.behavior_ids)),
        step=draw(st.sampled_from(TEA.step_ids)),
        functioning=draw(st.sampled_from(list(FunctioningState))),
        activity_state=draw(st.sampled_from(list(ActivityState))),
        utterances=utterances,
        joints=draw(hnp.arrays(np.float64, st.tuples(st.integers(1, 20), st.just(6)), elements=_finite)),
        rate_hz=draw(st.sampled_from([30.0, 15.0, 29.97])),
        usable=draw(st.booleans()),
        unusable_reason=draw(st.none() | _text),
        speech_label=draw(st.none() | st.sampled_from(list(SpeechLabel))),
        movement_label=draw(st.none() | st.sampled_from(list(MovementLabel))),
    )


@settings(max_examples=40, deadline=None)
@given(st.lists(demonstrations(), max_size=4, unique_by=lambda d: d.id))
def test_round_trip_property(demos: list[Demonstration]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = write_jsonl(Path(tmp) / "d.jsonl", demos)
        assert read_jsonl(path) == demos


def test_blank_lines_are_skipped_but_counted(tmp_path: Path, demos: list[Demonstration]) -> None:
    good = json.dumps(demos[0].to_dict())
    bad = demos[1].to_dict()
    del bad["behavior"]
    path = tmp_path / "b.jsonl"
    path.write_text(f"{good}\n\n{json.dumps(bad)}\n")
    with pytest.raises(DemonstrationError, match="line 3"):
        read_jsonl(path)
    path.write_text(f"\n{good}\n\n")
    assert read_jsonl(path) == demos[:1]


def test_a_byte_order_mark_and_raw_line_separators_in_a_text_read_as_written(tmp_path: Path, demos) -> None:
    record = demos[0].to_dict()
    record["utterances"][0]["text"] = "Shall we\u2028make tea\u0085now\u2029?"
    path = tmp_path / "u.jsonl"  # as JavaScript's JSON.stringify writes it, from Windows' Notepad
    path.write_bytes(b"\xef\xbb\xbf" + (json.dumps(record, ensure_ascii=False) + "\r\n").encode())
    (back,) = read_jsonl(path)  # was "not valid JSON (Unexpected UTF-8 BOM ...)", then "Unterminated string"
    assert back.utterances[0].text == record["utterances"][0]["text"]
    path.write_text("\r".join(json.dumps(d.to_dict()) for d in demos[:2]) + "\r")  # old Mac line ends
    assert read_jsonl(path) == demos[:2]


def test_write_refuses_non_finite_joints(tmp_path: Path, demos: list[Demonstration]) -> None:
    joints = np.array(demos[0].joints)
    joints[0, 0] = np.nan
    broken = Demonstration(**{**demos[0].__dict__, "joints": joints})
    with pytest.raises(ValueError, match="non-finite"):
        write_jsonl(tmp_path / "x.jsonl", [broken])
    assert not list(tmp_path.iterdir())  # nothing half-written is left


# -- bad input -------------------------------------------------------------------
def _del(*path: str):
    def edit(r: dict) -> None:
        for key in path[:-1]:
            r = r[key]
        del r[path[-1]]

    return edit


def _set(value, *path: str | int):
    def edit(r: dict) -> None:
        for key in path[:-1]:
            r = r[key]
        r[path[-1]] = value

    return edit


NAN = float("nan")
BAD = {
    "missing id": (_del("id"), "id"),
    "missing behavior": (_del("behavior"), "behavior"),
    "missing demonstrator": (_del("demonstrator"), "demonstrator"),
    "missing number": (_del("number"), "number"),
    "missing scenario": (_del("scenario"), "scenario"),
    "missing step": (_del("scenario", "step"), "scenario.step"),
    "missing joints": (_del("joints"), "joints"),
    "missing utterance start": (_del("utterances", 0, "start"), "utterances.0.start"),
    "id not a string": (_set(7, "id"), "id"),
    "empty id": (_set("", "id"), "id"),
    "number a string": (_set("3", "number"), "number"),
    "number a bool": (_set(True, "number"), "number"),
    "number a float": (_set(3.5, "number"), "number"),
    "scenario a list": (_set(["fill_kettle"], "scenario"), "scenario"),
    "unknown functioning": (_set("sleepy", "scenario", "functioning"), "scenario.functioning"),
    "unknown activity state": (_set("dancing", "scenario", "activity"), "scenario.activity"),
    "unknown speech label": (_set("shouty", "labels", "speech"), "labels.speech"),
    "unknown movement label": (_set("wild", "labels", "movement"), "labels.movement"),
    "utterances not a list": (_set("hello", "utterances"), "utterances"),
    "utterance text a number": (_set(5, "utterances", 0, "text"), "utterances.0.text"),
    "utterance ends before it starts": (_set(0.0, "utterances", 0, "end"), "utterances.0.end"),
    "utterance start NaN": (_set(NAN, "utterances", 0, "start"), "utterances.0.start"),
    "usable a string": (_set("yes", "usable"), "usable"),
    "reason a number": (_set(3, "unusable_reason"), "unusable_reason"),
    "rate zero": (_set(0, "rate_hz"), "rate_hz"),
    "rate NaN": (_set(NAN, "rate_hz"), "rate_hz"),
    "rate below a tracker's": (_set(0.001, "rate_hz"), "rate_hz"),  # the replay's GIF writer overflowed
    "rate tiny": (_set(1e-300, "rate_hz"), "rate_hz"),
    "rate above a tracker's": (_set(5000.0, "rate_hz"), "rate_hz"),
    "wrong joint names": (_set(["a", "b", "c", "d", "e", "f"], "joint_names"), "joint_names"),
    "unknown field": (_set("blue", "colour"), "colour"),
    "joints 5 columns": (lambda r: r.__setitem__("joints", [row[:5] for row in r["joints"]]), "joints"),
    "joints empty": (_set([], "joints"), "joints"),
    "joints ragged": (lambda r: r["joints"][2].append(0.0), "joints"),
    "joints flat": (_set([0.1] * 6, "joints"), "joints"),
    "joints string": (_set("0.1", "joints", 1, 2), "joints"),
    "joints bool": (_set(True, "joints", 1, 2), "joints"),
    "joints NaN": (_set(NAN, "joints", 3, 1), "joints.3.left_elbow_pitch"),
    "joints inf": (_set(float("inf"), "joints", 4, 5), "joints.4.right_elbow_yaw"),
}
ACTIVITY_BAD = {
    "unknown behavior": (_set("dance", "behavior"), "behavior"),
    "behavior of another number": (_set("invite", "behavior"), "behavior"),
    "unknown step": (_set("boil_egg", "scenario", "step"), "scenario.step"),
    "number not demonstrated": (_set(99, "number"), "number"),
    "other activity": (_set("laundry", "activity"), "activity"),
}


def _good_record(demos: list[Demonstration]) -> dict:
    record = copy.deepcopy(_record(demos))
    record["utterances"] = record["utterances"] or [{"start": 0.5, "end": 1.5, "text": "Fill the kettle."}]
    record["utterances"][0]["start"], record["utterances"][0]["end"] = 0.5, 1.5
    return record


def _write_with_bad_line(tmp: Path, demos: list[Demonstration], edit, position: int) -> tuple[Path, int, dict]:
    lines = [json.dumps(d.to_dict()) for d in demos[2 : 2 + 3]]
    bad = _good_record(demos)
    edit(bad)
    lines.insert(position, json.dumps(bad))  # json writes NaN/Infinity tokens: Python reads them
    path = tmp / "caregivers.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path, position + 1, bad


def _check(exc: DemonstrationError, path: Path, line: int, field: str, record: dict) -> None:
    message = str(exc)
    assert str(path) in message
    assert f"line {line}" in message
    assert f"field '{field}'" in message
    assert exc.field == field
    if isinstance(record.get("id"), str) and record["id"]:
        assert record["id"] in message


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(sorted(BAD)), position=st.integers(0, 3))
def test_every_bad_record_names_file_line_and_field(demos, case: str, position: int) -> None:
    edit, field = BAD[case]
    with tempfile.TemporaryDirectory() as tmp:
        path, line, record = _write_with_bad_line(Path(tmp), demos, edit, position)
        with pytest.raises(DemonstrationError) as info:
            read_jsonl(path)
        _check(info.value, path, line, field, record)


@pytest.mark.parametrize("case", sorted(ACTIVITY_BAD))
def test_records_must_fit_the_activity(tmp_path: Path, demos, case: str) -> None:
    edit, field = ACTIVITY_BAD[case]
    path, line, record = _write_with_bad_line(tmp_path, demos, edit, 1)
    read_jsonl(path)  # fine without an activity
    with pytest.raises(DemonstrationError) as info:
        read_jsonl(path, activity=TEA)
    _check(info.value, path, line, field, record)


@pytest.mark.parametrize("text", ["{not json", '{"id": "a",', "[1, 2, 3]", '"just a string"', "null"])
def test_lines_that_are_not_json_objects(tmp_path: Path, demos, text: str) -> None:
    path = tmp_path / "broken.jsonl"
    path.write_text(json.dumps(demos[0].to_dict()) + "\n" + text + "\n")
    with pytest.raises(DemonstrationError) as info:
        read_jsonl(path)
    assert str(path) in str(info.value) and "line 2" in str(info.value)


def test_duplicate_ids(tmp_path: Path, demos) -> None:
    path = tmp_path / "dup.jsonl"
    line = json.dumps(demos[0].to_dict())
    path.write_text(f"{line}\n{json.dumps(demos[1].to_dict())}\n{line}\n")
    with pytest.raises(DemonstrationError) as info:
        read_jsonl(path)
    _check(info.value, path, 3, "id", demos[0].to_dict())
    assert "duplicate" in str(info.value) and "line 1" in str(info.value)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationError, match="cannot read"):
        read_jsonl(tmp_path / "nope.jsonl")


_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=8,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from([*DEMONSTRATION_SCHEMA["properties"], "scenario.step", "scenario.functioning"]), value=_json)
def test_from_dict_fails_only_with_demonstration_error(demos, key: str, value) -> None:
    """Whatever a field holds, reading gives a record or a DemonstrationError, never a crash."""
    record = _good_record(demos)
    if "." in key:
        outer, inner = key.split(".")
        record[outer][inner] = value
    else:
        record[key] = value
    try:
        Demonstration.from_dict(record, file="f.jsonl", record="line 1")
    except DemonstrationError as exc:
        assert exc.file == "f.jsonl" and exc.record == "line 1"


def test_joint_names_constant_is_the_schema_constant() -> None:
    assert DEMONSTRATION_SCHEMA["properties"]["joint_names"]["const"] == list(JOINT_NAMES)


def test_a_joint_track_longer_than_a_day_names_rate_hz(demos) -> None:
    record = _good_record(demos)
    record["joints"], record["rate_hz"] = [[0.1] * 6] * 90_000, 1.0  # 25 h
    with pytest.raises(DemonstrationError, match=r"field 'rate_hz': 90000 frames at 1 Hz last 25.0 h, more than 24 h"):
        Demonstration.from_dict(record, file="x.jsonl", record=1)
