"""Unbounded input: devices, FIFOs, alias bombs, archives that unpack to gigabytes, huge values.

Each case runs the real command in a subprocess under a timeout: it must end at once
with one short line and exit status 2, never hang, fill memory or print the value.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from session_support import make_session

LINE_LIMIT = 400  # characters of the one error line: a bounded excerpt, never the value


def command(*args: str | Path, env: dict | None = None) -> str:
    """Run ``assistlearn ARGS``; assert it refused at once (status 2, one short line); return the line."""
    base = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    proc = subprocess.run([sys.executable, "-m", "assistlearn", *map(str, args)], capture_output=True, text=True,
                          timeout=30, env={**base, **(env or {})}, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2, proc.stderr[-2000:]
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: ") and len(line) < LINE_LIMIT, line[:LINE_LIMIT]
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
