"""The web app's records in its work folder: one JSON file per thing that must outlive the server.

Study jobs (:mod:`.study_jobs`) and pending uploads (:mod:`.pending`) keep each thing
as ``<id>.json`` in a private folder (0700), written atomically and 0600 by
:func:`~assistlearn._files.write_json`. A record that cannot be read is never rewritten
or removed: :func:`scan` names it, and the page shows its name.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from .._files import read_bytes
from ..errors import AssistlearnError

T = TypeVar("T")

MAX_RECORD_BYTES = 1_000_000
"""A record larger than this is not read (a study job's record holds a few fields)."""


class RecordError(AssistlearnError):
    """A file in one of the web app's record folders is not a record: missing, too large, not a
    regular file, not JSON, or a field missing or wrong (named as ``field``)."""


def read_record(path: Path, from_dict: Callable[[Any], T], limit: int = MAX_RECORD_BYTES) -> T | None:
    """The record at ``path`` built by ``from_dict`` (which raises :class:`RecordError`, or
    ValueError or TypeError, for what is not one), or ``None`` if there is none to read.

    The file is read as :func:`~assistlearn._files.read_bytes` reads what a user gives: a
    device, a FIFO or a folder in its place is never opened for reading, and at most
    ``limit`` bytes are read.
    """
    try:
        return from_dict(json.loads(read_bytes(path, error=RecordError, limit=limit)))
    except (RecordError, ValueError, TypeError, RecursionError):  # RecursionError: JSON nested too deep
        return None


def scan(folder: Path, record_id: str, get: Callable[[str], T | None]) -> tuple[list[T], list[str]]:
    """Every record of ``folder`` read by ``get`` (by id, the file's stem), and the names of the
    ``*.json`` files that are not one (a stem that is no ``record_id``, or ``get`` gave ``None``)."""
    found, unreadable = [], []
    for path in sorted(folder.glob("*.json")):
        item = get(path.stem) if re.fullmatch(record_id, path.stem) else None
        if item is None:
            unreadable.append(path.name)
        else:
            found.append(item)
    return found, unreadable
