"""Demonstrations as JSON Lines: one :meth:`Demonstration.to_dict` object per line.

JSON Lines suits demonstrations: a study appends one line per demonstration, a
broken line names its own line number, and ``grep``/``jq`` work on it. The format
is :data:`DEMONSTRATION_SCHEMA`; ``docs/demonstrations.md`` describes it field by
field with an example line.

Reading checks every line and stops at the first problem with a
:class:`~assistlearn.errors.DemonstrationError` that names the file, the record
(``line N``, and the id where it is known) and the field.
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._files import open_private, read_text
from .._schema import validate
from .._syntax import JSONProblem, parse_json
from .._text import excerpt
from ..errors import DemonstrationError
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel
from .record import FRAME_RATE_HZ, JOINT_NAMES, MAX_RATE_HZ, MIN_RATE_HZ, Demonstration, beyond_limits

if TYPE_CHECKING:
    from ..activities import Activity

_SECONDS = {"type": "number", "minimum": 0}
_STRING = {"type": "string", "minLength": 1}

DEMONSTRATION_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "assistlearn demonstration",
    "description": "One caregiver demonstrating one behavior in one scenario (one JSON Lines record).",
    "type": "object",
    "required": ["id", "demonstrator", "activity", "number", "behavior", "scenario", "utterances", "joints"],
    "additionalProperties": False,
    "properties": {
        "id": {**_STRING, "description": "Unique within a file."},
        "demonstrator": {**_STRING, "description": "Who demonstrated (a pseudonym: this is health data)."},
        "activity": {**_STRING, "description": "The activity's name, e.g. tea-making."},
        "number": {
            "type": "integer",
            "minimum": 1,
            "description": "The demonstrated behavior's number in the activity file (Table 1).",
        },
        "behavior": {**_STRING, "description": "The behavior class id (Table 3)."},
        "scenario": {
            "type": "object",
            "description": "The environment state the behavior was demonstrated for.",
            "required": ["step", "functioning", "activity"],
            "additionalProperties": False,
            "properties": {
                "step": {**_STRING, "description": "Step id (robot activity state s_r)."},
                "functioning": {"enum": list(FunctioningState.names())},
                "activity": {"enum": list(ActivityState.names())},
            },
        },
        "utterances": {
            "type": "array",
            "description": "What the demonstrator said, in order; empty when no speech was recorded.",
            "items": {
                "type": "object",
                "required": ["start", "end", "text"],
                "additionalProperties": False,
                "properties": {
                    "start": {**_SECONDS, "description": "Seconds from the demonstration's start."},
                    "end": {**_SECONDS, "description": "Seconds from the demonstration's start, >= start."},
                    "text": {"type": "string"},
                    "audio": {"type": "string", "description": "Path of the recorded audio, if kept."},
                },
            },
        },
        "rate_hz": {"type": "number", "minimum": MIN_RATE_HZ, "maximum": MAX_RATE_HZ, "default": FRAME_RATE_HZ,
                    "description": "Frame rate of joints, Hz: a skeleton tracker's."},
        "joint_names": {"const": list(JOINT_NAMES), "description": "Columns of joints."},
        "joints": {
            "type": "array",
            "minItems": 1,
            "description": "Robot arm joint angles in radians, one row of 6 per frame.",
            "items": {"type": "array", "minItems": 6, "maxItems": 6, "items": {"type": "number"}},
        },
        "usable": {"type": "boolean", "default": True},
        "unusable_reason": {"type": ["string", "null"], "default": None},
        "labels": {
            "type": ["object", "null"],
            "additionalProperties": False,
            "properties": {
                "speech": {"enum": [*SpeechLabel.names(), None]},
                "movement": {"enum": [*MovementLabel.names(), None]},
            },
        },
    },
}
"""JSON schema (draft 2020-12) of one record, as written by :meth:`Demonstration.to_dict`."""

# Checking every angle through jsonschema costs seconds on a study; the joints are
# checked by ``validate_joints`` (shape, numbers, finite) with the same rules instead.
_FAST_SCHEMA = copy.deepcopy(DEMONSTRATION_SCHEMA)
_FAST_SCHEMA["properties"]["joints"] = {"type": "array"}


def write_jsonl(path: str | Path, demos: Iterable[Demonstration]) -> Path:
    """Write demonstrations to a JSON Lines file, one record per line.

    The file is written to a temporary name and renamed, so a failure leaves any
    earlier file as it was.

    Parameters
    ----------
    path
        The file to write; parent folders are created.
    demos
        The demonstrations, written in order.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If a demonstration holds a non-finite number (JSON has none).
    """
    path = Path(path)
    with open_private(path, "w") as out:  # demonstrations are health data: 0600, folders 0700
        for demo in demos:
            try:
                line = json.dumps(demo.to_dict(), separators=(",", ":"), allow_nan=False)
            except ValueError:
                raise ValueError(f"demonstration {demo.id!r} holds a non-finite number") from None
            out.write(line + "\n")
    return path


def read_jsonl(path: str | Path, activity: Activity | None = None) -> list[Demonstration]:
    """Read and check the demonstrations of a JSON Lines file.

    Parameters
    ----------
    path
        The file. Blank lines are skipped (they still count for line numbers).
    activity
        If given, each record must belong to it: the same activity name, a
        ``number`` among its demonstrations with that entry's behavior, and a
        known step.

    Returns
    -------
    list of Demonstration
        In file order.

    Raises
    ------
    DemonstrationError
        At the first bad line: not JSON, not matching :data:`DEMONSTRATION_SCHEMA`
        (missing field, wrong type, unknown state or label name), joints of the
        wrong shape or not finite, a duplicate id, or not fitting ``activity``.
    """
    return _read(path, activity, every=False)[0]


def check_jsonl(
    path: str | Path, activity: Activity | None = None, *, every: bool = True,
) -> tuple[list[Demonstration], list[DemonstrationError], list[DemonstrationError]]:
    """Check every record of a JSON Lines file, as :func:`read_jsonl` does, without stopping at the
    first bad one (unless not ``every``: then the first bad one raises, as there).

    Returns
    -------
    (list of Demonstration, list of DemonstrationError, list of DemonstrationError)
        The good records, an error for each bad one, and the warnings of the good ones: a joint
        beyond Casper's limits (:func:`~.record.beyond_limits`), one per record and joint; all in
        file order. An unreadable file still raises :class:`DemonstrationError`.
    """
    warnings: list[DemonstrationError] = []
    demos, errors = _read(path, activity, every=every, warnings=warnings)
    return demos, errors, warnings


_LINE_END = re.compile(r"\r\n|\r|\n")
"""Where a record ends: no JSON text holds a raw CR or LF (inside a string they are escaped)."""


def _read(path: str | Path, activity: Activity | None, *, every: bool, warnings: list | None = None):
    path = Path(path)
    # A byte order mark (Windows' editors write one) is no part of the first record. Records are split
    # at line ends only: str.splitlines also splits at U+2028, U+0085 ..., which a JSON string may hold
    # as they are (JavaScript's JSON.stringify and json.dumps(ensure_ascii=False) write them so).
    text = read_text(path, error=DemonstrationError, encoding="utf-8-sig")
    demos: list[Demonstration] = []
    errors: list[DemonstrationError] = []
    seen: dict[str, int] = {}
    for n, line in enumerate(_LINE_END.split(text), start=1):
        if not line.strip():
            continue
        try:
            demo = _parse_line(line, path, n)
            record = _record(n, demo.id)
            if demo.id in seen:
                raise DemonstrationError(
                    f"duplicate id (first on line {seen[demo.id]})", file=path, record=record, field="id"
                )
            seen[demo.id] = n
            if activity is not None:
                check_activity(demo, activity, file=path, record=record)
            if warnings is not None:
                warnings += beyond_limits(demo.joints, lambda message, field, r=record: DemonstrationError(
                    message, file=path, record=r, field=field))
        except DemonstrationError as exc:
            if not every:
                raise
            errors.append(exc)
            continue
        demos.append(demo)
    return demos, errors


def check_activity(
    demo: Demonstration, activity: Activity, *, file: str | Path | None = None, record: str | int | None = None
) -> None:
    """Check that a demonstration fits an activity (see :func:`read_jsonl`).

    Raises
    ------
    DemonstrationError
        Naming the first field that does not fit.
    """

    def fail(message: str, field: str) -> DemonstrationError:
        return DemonstrationError(message, file=file, record=record, field=field)

    if demo.activity != activity.name:
        raise fail(f"activity {demo.activity!r} is not {activity.name!r}", "activity")
    if demo.behavior not in activity.behavior_ids:
        raise fail(f"unknown behavior {demo.behavior!r} (choose from {', '.join(activity.behavior_ids)})", "behavior")
    if demo.step not in activity.step_ids:
        raise fail(f"unknown step {demo.step!r} (choose from {', '.join(activity.step_ids)})", "scenario.step")
    entries = {d.number: d for d in activity.demonstrations}
    if demo.number not in entries:
        raise fail(f"number {demo.number} is not one of the activity's demonstrations {sorted(entries)}", "number")
    expected = entries[demo.number].behavior
    if demo.behavior != expected:
        raise fail(f"demonstration {demo.number} is behavior {expected!r}, not {demo.behavior!r}", "behavior")


def _record(line: int, id_: Any) -> str:
    return f"line {line}, id {excerpt(id_)}" if isinstance(id_, str) and id_ else f"line {line}"


def _parse_line(line: str, path: Path, n: int) -> Demonstration:
    try:
        # NaN and Infinity parse to floats so that the field check below can name them.
        data = parse_json(line)
    except JSONProblem as exc:
        message = f"not valid JSON ({exc.problem}" + ("" if exc.column is None else f" at column {exc.column}") + ")"
        raise DemonstrationError(message, file=path, record=f"line {n}") from None
    record = _record(n, data.get("id") if isinstance(data, dict) else None)
    if not isinstance(data, dict):
        raise DemonstrationError(f"expected a JSON object, got {type(data).__name__}", file=path, record=record)
    try:
        # validate_joints checks the joints' numbers (finite, shape) and names the field 'joints'.
        validate(data, _FAST_SCHEMA, file=path, error=DemonstrationError, numbers_checked=frozenset({"joints"}))
    except DemonstrationError as exc:
        raise DemonstrationError(exc.message, file=path, record=record, field=exc.field) from None
    return Demonstration.from_dict(data, file=str(path), record=record)
