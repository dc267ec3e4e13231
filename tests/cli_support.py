"""Helpers for the tests of the ``assistlearn`` command (``test_cli.py``, ``test_cli_study.py``).

A plain module, not a test file: the commands run in-process through typer's
``CliRunner``, and these check their exit status, their one-line errors, and what
they leave on disk. The fixtures both files share (the background study, the
simulated demonstrations, a corrupt database) are in ``conftest.py``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import signal
from pathlib import Path

from typer.testing import CliRunner

from assistlearn.cli import app

EPISODES = 30
# The variables that would change what a command prints: a traceback instead of the
# one-line error, progress bars on stderr, another repository.
RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None, "ASSISTLEARN_PROGRESS": None, "ASSISTLEARN_DB": None})


class TookTooLong(BaseException):
    """A command run with ``within`` that had not ended by then (not an ``Exception``: neither the
    command's error handler nor the runner takes it for the command's own failure)."""


@contextlib.contextmanager
def _bounded(seconds: float):
    """Stop the block with :class:`TookTooLong` after ``seconds`` (SIGALRM: a blocking read of a FIFO too)."""

    def expire(signum, frame):
        raise TookTooLong(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run(*args: str | Path, env: dict[str, str | None] | None = None, input: str | None = None,
        within: float | None = None):
    """``assistlearn ARGS`` in this process: ``env`` set in ``os.environ`` for the call (what the
    commands read when they run, never on import), ``input`` its standard input, stopped with
    :class:`TookTooLong` unless it ends ``within`` seconds. A test about the process itself (a
    signal, a kill, two at once, a blocked import, the entry point) starts a real one."""
    with _bounded(within) if within is not None else contextlib.nullcontext():
        return RUNNER.invoke(app, [str(a) for a in args], input=input, env=env, prog_name="assistlearn")


def said_lines(text: str) -> list[str]:
    """The lines of ``text``, each hanging continuation (a line starting with two spaces) joined back
    onto the line it continues: what a command said, whatever its width. The consoles take their
    width from COLUMNS when the CLI is first imported in a process, and pytest-xdist's workers have
    COLUMNS=80 then: an in-process run's ``env={"COLUMNS": ...}`` changes only what reads it later."""
    lines: list[str] = []
    for line in text.splitlines():
        if lines and line.startswith("  "):
            lines[-1] += " " + line.strip()
        else:
            lines.append(line)
    return lines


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


# -- bad demonstration records: what spoils line 5, and what the error must name ---------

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
