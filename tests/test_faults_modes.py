"""Health data at rest: files of demonstrations, residents' policies and logs are the owner's only.

Whatever the umask, the repository, the session logs, exports and ingested
utterances or joint tracks are created 0600, and the folders made for them 0700.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from cli_support import assert_ok, run
from session_support import write_skeleton


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture(autouse=True)
def open_umask():
    """The most permissive umask: only what the code asks for restricts the modes."""
    old = os.umask(0o000)
    yield
    os.umask(old)


def test_repository_export_and_their_folders(demos_file, tmp_path) -> None:
    db = tmp_path / "new" / "behaviors.db"
    db.parent.mkdir()
    assert_ok(run("repo", "import", demos_file, "--db", db))
    assert mode(db) == 0o600
    assert_ok(run("repo", "export", tmp_path / "exports" / "deep" / "x.jsonl", "--db", db))
    assert mode(tmp_path / "exports" / "deep" / "x.jsonl") == 0o600
    assert mode(tmp_path / "exports") == mode(tmp_path / "exports" / "deep") == 0o700
    assert_ok(run("demos", "simulate", tmp_path / "sim" / "d.jsonl", "--demonstrators", 1))
    assert mode(tmp_path / "sim" / "d.jsonl") == 0o600 and mode(tmp_path / "sim") == 0o700


def test_assist_working_folder_repository_and_session_logs(tmp_path) -> None:
    out = tmp_path / "work" / "assist"
    assert_ok(run("assist", "--user", "user4", "--out", out, "--max-turns", 2))
    assert mode(tmp_path / "work") == mode(out) == mode(out / "sessions") == 0o700
    assert mode(out / "behaviors.db") == 0o600
    logs = list((out / "sessions").glob("*.jsonl"))
    assert logs and all(mode(log) == 0o600 for log in logs)


def test_ingested_joint_tracks_and_utterances(tmp_path) -> None:
    track = tmp_path / "track.csv"
    write_skeleton(track, wave=0.5)
    assert_ok(run("ingest", "skeleton", track, "--out", tmp_path / "o" / "track.json"))
    assert mode(tmp_path / "o" / "track.json") == 0o600 and mode(tmp_path / "o") == 0o700
    from assistlearn.labeling import LabeledUtterance, write_utterances  # what `ingest audio` writes with
    from assistlearn.states import SpeechLabel

    write_utterances([LabeledUtterance(0.2, 1.8, "hi", SpeechLabel.OTHER)], tmp_path / "u" / "u.json")
    assert mode(tmp_path / "u" / "u.json") == 0o600 and mode(tmp_path / "u") == 0o700
