"""What an ``ingest`` command writes never replaces what it reads, and a transcript must be its
recording's: each refused in one line before any work."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from audio_support import write_wav
from cli_support import assert_ok, assert_user_error, run, snapshot
from session_support import write_skeleton

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.fixture
def recording(tmp_path) -> Path:
    """examples/talk.wav (two utterances in about 6 s) and its transcript, copied."""
    for name in ("talk.wav", "talk.txt"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    return tmp_path / "talk.wav"


def test_an_output_that_is_an_input_is_refused_and_the_input_kept(recording, tmp_path) -> None:
    transcript = recording.with_suffix(".txt")
    video = tmp_path / "clip.avi"
    video.write_bytes(b"RIFF....AVI not decoded: refused before")
    skeleton = tmp_path / "track.csv"
    write_skeleton(skeleton)
    before = snapshot(tmp_path)
    cases = [
        (("ingest", "audio", recording, "--out", recording), recording),
        (("ingest", "audio", recording, "--transcript", transcript, "--out", transcript), transcript),
        (("ingest", "video", video, "--out", video), video),  # before MediaPipe is looked for
        (("ingest", "skeleton", skeleton, "--out", skeleton), skeleton),
    ]
    for argv, lost in cases:
        line = assert_user_error(run(*argv), lost, "would overwrite the input")
        assert "give another --out" in line
    # A transcript named like the default output (FILE with .json) is an input too.
    as_json = recording.with_suffix(".json")
    as_json.write_text('[{"start": 0.5, "end": 2.0, "text": "Fill the kettle."}]', encoding="utf-8")
    line = assert_user_error(run("ingest", "audio", recording, "--transcript", as_json), as_json)
    assert "as no --out was given" in line
    assert snapshot(tmp_path) == {**before, "talk.json": snapshot(tmp_path)["talk.json"]}
    assert_ok(run("ingest", "audio", recording, "--transcript", transcript, "--out", tmp_path / "out.json"))


@pytest.mark.parametrize("path", [".", ".."])
def test_a_folder_given_as_a_recording_is_one_line(tmp_path, monkeypatch, path) -> None:
    monkeypatch.chdir(tmp_path)
    assert_user_error(run("ingest", "video", path), path, "not a video file")
    assert_user_error(run("ingest", "skeleton", path), path)  # a folder would be a ROS 2 bag: it has no metadata


def test_an_output_that_is_a_folder_is_refused_before_recognition(recording, tmp_path) -> None:
    (tmp_path / "dir.json").mkdir()
    assert_user_error(run("ingest", "audio", recording, "--out", tmp_path / "dir.json"), tmp_path / "dir.json",
                      "is a folder")


def test_a_transcript_needs_its_recording(recording, tmp_path) -> None:
    transcript = recording.with_suffix(".txt")
    missing = tmp_path / "missing.wav"
    assert_user_error(run("ingest", "audio", missing, "--transcript", transcript), missing)
    assert not missing.with_suffix(".json").exists()
    late = tmp_path / "late.txt"
    late.write_text("0.5 1.5 Fill the kettle.\n100 105 Now turn the kettle on.\n", encoding="utf-8")
    line = assert_user_error(run("ingest", "audio", recording, "--transcript", late), late, recording)
    assert "utterance 2 ends at 105 s" in line
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing said\n", encoding="utf-8")
    assert_user_error(run("ingest", "audio", recording, "--transcript", empty), empty, "holds no utterance")


def test_silence_is_no_speech_named_by_the_recording(tmp_path) -> None:
    silent = write_wav(tmp_path / "silent.wav", np.zeros(16000), 16000)
    assert_user_error(run("ingest", "audio", silent), silent, "no speech found")
