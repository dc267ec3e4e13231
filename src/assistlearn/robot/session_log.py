"""A session's log, written as the session goes: a killed process leaves every completed turn in it.

The log is JSON Lines (``sessions/<user>-<UTC time>-<random>.jsonl``), each line one object
with one key that says what it is:

``{"start": {...}}``
    The session's record as it starts: ``user``, ``activity``, ``session``, ``robot``, ``seed``,
    ``episodes_before`` (the activities the user's policy saw completed), ``user_episode`` (the
    user's earlier sessions with a turn, which drift follows) and, for a drifting simulated user
    only, ``phase`` (:class:`~assistlearn.users.PhaseInForce`; docs/sessions.md). A log of an
    earlier version has no ``phase``.
``{"turn": {...}}``
    One completed turn, appended right after the repository took it
    (:func:`~assistlearn.repository.turns.record_turn`), and flushed to the disk.
``{"end": {...}}``
    How the session ended: ``interrupted``, ``completed``, ``n_turns``, ``total_reward``, ``notes``,
    ``policy``, and ``ended`` or ``unsaved_turn`` when there is one.

:func:`read_log` puts the lines back together into the one record ``run_session`` returns
(the start's fields, ``turns``, the end's fields). A log without its end is a session whose
process was killed: it reads as ``"interrupted": true`` with the turns it has. A last line cut
off by the kill is left out with a warning. A log of an earlier version (``.json``, the whole
record written once at the session's end) is read as it is.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

from .._files import private_folder, read_text
from ..errors import AssistlearnError

LOG_SUFFIX = ".jsonl"
"""The suffix of the logs written now."""
OLD_LOG_SUFFIX = ".json"
"""The suffix of the logs of earlier versions (one JSON record, written at the session's end)."""
MAX_LOG_BYTES = 20_000_000
"""A session log larger than this is not read (a session of 500 turns is about 200 kB)."""


class TornLogWarning(UserWarning):
    """A session log's last line was cut off (its process was killed while writing it): left out."""


class SessionLog:
    """The log of one session, appended one line at a time, each flushed to the disk (``fsync``).

    The file is emptied when the log opens: the command or page that names the log may
    have created it (exclusively, so that no two sessions share a name) with nothing in it.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if self.path.suffix != LOG_SUFFIX:  # read_log reads a log by its suffix
            raise ValueError(f"a session log's name ends {LOG_SUFFIX}, got {str(path)!r}")
        private_folder(self.path.parent)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND, 0o600)

    def write(self, kind: str, data: dict) -> None:
        """Append ``{kind: data}`` as one line; on the disk when this returns."""
        line = (json.dumps({kind: data}) + "\n").encode("utf-8")
        while line:  # one write for a line in practice; a short write is finished, never left torn
            line = line[os.write(self._fd, line):]
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> SessionLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def is_log(path: Path) -> bool:
    """Whether ``path`` is named as a session log, of this version or an earlier one."""
    return path.suffix in (LOG_SUFFIX, OLD_LOG_SUFFIX)


def read_log(path: Path) -> dict[str, Any] | None:
    """The session record of the log ``path``, or ``None`` if it is not one (too large, not
    JSON, not a session's log, or a log with nothing in it yet)."""
    try:  # a regular file only: a FIFO named like a log would block its reader (a web page) for ever
        text = read_text(path, error=AssistlearnError, limit=MAX_LOG_BYTES)
    except AssistlearnError:  # not readable, too large, not a regular file, not UTF-8
        return None
    record = _old_record(text) if path.suffix == OLD_LOG_SUFFIX else _lines_record(path, text)
    return record if isinstance(record, dict) and isinstance(record.get("turns"), list) else None


def _old_record(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return None


def _lines_record(path: Path, text: str) -> dict | None:
    *lines, last = text.split("\n")  # ``last`` is "" when the last line was written whole
    if last:
        warnings.warn(f"{path}: the last line is cut off (its session was killed while writing it); left out",
                      TornLogWarning, stacklevel=3)
    parts = []
    for line in lines:
        try:
            part = json.loads(line)
        except ValueError:
            return None
        if not (isinstance(part, dict) and len(part) == 1 and isinstance(next(iter(part.values())), dict)):
            return None
        parts.append(next(iter(part.items())))
    if not parts or parts[0][0] != "start":
        return None
    record = dict(parts[0][1])
    record["turns"] = [data for kind, data in parts if kind == "turn"]
    ends = [data for kind, data in parts if kind == "end"]
    if ends:
        record.update(ends[-1])
    else:  # killed: what its turns say
        record.update({"interrupted": True, "completed": False, "n_turns": len(record["turns"]),
                       "total_reward": float(sum(_reward(t) for t in record["turns"]))})
    return record


def _reward(turn: dict) -> float:
    try:
        return float(turn.get("reward", 0.0))
    except (TypeError, ValueError):
        return 0.0
