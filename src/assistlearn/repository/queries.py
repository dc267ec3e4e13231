"""Between records and rows: checking records for insert, query filters, loading.

Kept apart from :mod:`.store` so that the translation between
:class:`~assistlearn.demonstrations.Demonstration` and the tables can be read
(and tested) without the transaction and error handling around it.
"""

from __future__ import annotations

import math
from itertools import chain
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from sqlalchemy import ColumnElement, select
from sqlalchemy.orm import Session

from ..demonstrations.record import (MAX_NAME, Demonstration, Utterance, is_real, unicode_text, validate_joints,
                                     validate_name, validate_rate)
from ..errors import DemonstrationError, RepositoryError
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel, _Vocabulary
from .models import JOINT_COLUMNS, DemonstrationRow, JointFrame, UtteranceRow

_INT32 = 2**31


def check_records(records: Iterable[Demonstration | Mapping[str, Any]], source: str | None = None) -> None:
    """What the repository checks of each record before it writes, without a database: a command can
    tell what a new repository would refuse before it makes one (:func:`record_rows`)."""
    for index, record in enumerate(records):
        record_rows(record, index, source)


def record_rows(
    record: Demonstration | Mapping[str, Any], index: int, source: str | None
) -> tuple[dict[str, Any], list[dict[str, Any]], np.ndarray]:
    """Check one record and split it into its demonstration row, utterance rows and joints.

    Parameters
    ----------
    record
        A :class:`Demonstration`, or a dict in the form of :meth:`Demonstration.to_dict`.
    index
        Position of the record in its batch, named in errors when it has no usable id.
    source
        File the batch came from, named in errors.

    Raises
    ------
    DemonstrationError
        Naming the record's id (or its index) and the field that does not fit.
    """
    demo = _as_demonstration(record, index, source)
    rec: str | int = demo.id if isinstance(demo.id, str) and demo.id else index

    def fail(message: str, field: str) -> DemonstrationError:
        return DemonstrationError(message, file=source, record=rec, field=field)

    row: dict[str, Any] = {
        name: validate_name(getattr(demo, name), name, fail)
        for name in ("id", "demonstrator", "activity", "behavior", "step")
    }
    number = demo.number
    if not isinstance(number, (int, np.integer)) or isinstance(number, bool) or not -_INT32 <= number < _INT32:
        raise fail(f"expected a 32-bit integer, got {number!r}", "number")
    joints = validate_joints(demo.joints, fail)
    rate = validate_rate(demo.rate_hz, len(joints), fail)
    if not isinstance(demo.usable, (bool, np.bool_)):
        raise fail(f"expected true or false, got {demo.usable!r}", "usable")
    if demo.unusable_reason is not None:
        _text(demo.unusable_reason, "unusable_reason", fail)
    row.update(
        number=int(number),
        functioning=vocabulary_value(FunctioningState, demo.functioning, "scenario.functioning", fail),
        activity_state=vocabulary_value(ActivityState, demo.activity_state, "scenario.activity", fail),
        rate_hz=float(rate),
        n_frames=len(joints),
        usable=bool(demo.usable),
        unusable_reason=demo.unusable_reason,
        speech_label=_label(SpeechLabel, demo.speech_label, "labels.speech", fail),
        movement_label=_label(MovementLabel, demo.movement_label, "labels.movement", fail),
    )
    return row, _utterance_rows(demo.utterances, fail), joints


def _as_demonstration(record: Any, index: int, source: str | None) -> Demonstration:
    if isinstance(record, Demonstration):
        return record
    if not isinstance(record, Mapping):
        raise DemonstrationError(
            f"expected a Demonstration or a dict, got {type(record).__name__}", file=source, record=index
        )
    rec = record.get("id", index)
    try:
        return Demonstration.from_dict(dict(record), file=source, record=rec)
    except KeyError as exc:
        raise DemonstrationError("missing required field", file=source, record=rec, field=str(exc.args[0])) from None
    except (TypeError, ValueError, AttributeError) as exc:
        # from_dict converts some fields with int()/float() and lets their errors through.
        raise DemonstrationError(f"malformed record: {exc}", file=source, record=rec) from None


def _text(value: Any, field: str, fail) -> str:
    if not isinstance(value, str):
        raise fail(f"expected a string, got {value!r}", field)
    if "\x00" in value:  # SQLite keeps it, PostgreSQL cannot: refused on every back end alike
        raise fail("the string contains a NUL character, which a database cannot store as text", field)
    return unicode_text(value, field, fail)


def vocabulary_value(cls: type[_Vocabulary], value: Any, field: str, fail) -> str:
    """The string value of a state or label; ``fail(message, field)`` builds the error if it is none."""
    try:
        return cls.parse(value).value
    except (ValueError, TypeError) as exc:
        raise fail(str(exc), field) from None


def _label(cls: type[_Vocabulary], value: Any, field: str, fail) -> str | None:
    return None if value is None else vocabulary_value(cls, value, field, fail)


def _utterance_rows(utterances: Any, fail) -> list[dict[str, Any]]:
    if not isinstance(utterances, (tuple, list)):
        raise fail(f"expected a sequence of utterances, got {type(utterances).__name__}", "utterances")
    rows = []
    for i, u in enumerate(utterances):
        if not isinstance(u, Utterance):
            raise fail(f"expected an Utterance, got {type(u).__name__}", f"utterances.{i}")
        for key in ("start", "end"):
            value = getattr(u, key)
            if not is_real(value) or not math.isfinite(value):
                raise fail(f"expected a finite number of seconds, got {value!r}", f"utterances.{i}.{key}")
        if u.end < u.start:
            raise fail(f"end {u.end} is before start {u.start}", f"utterances.{i}.end")
        if u.audio is not None:
            _text(u.audio, f"utterances.{i}.audio", fail)
        rows.append({
            "position": i,
            "start_s": float(u.start),
            "end_s": float(u.end),
            "text": _text(u.text, f"utterances.{i}.text", fail),
            "audio": u.audio,
        })
    return rows


# -- filters ------------------------------------------------------------------
_FILTER_COLUMNS = {
    "behavior": (DemonstrationRow.behavior, None),
    "speech": (DemonstrationRow.speech_label, SpeechLabel),
    "movement": (DemonstrationRow.movement_label, MovementLabel),
    "demonstrator": (DemonstrationRow.demonstrator, None),
    "step": (DemonstrationRow.step, None),
    "functioning": (DemonstrationRow.functioning, FunctioningState),
    "activity_state": (DemonstrationRow.activity_state, ActivityState),
    "activity": (DemonstrationRow.activity, None),
}
FILTERS = (*_FILTER_COLUMNS, "usable", "labeled")
"""Keyword filters accepted by ``Repository.demonstrations`` and ``Repository.count``."""


def demonstration_filters(**filters: Any) -> list[ColumnElement[bool]]:
    """SQL conditions for the keyword filters of ``Repository.demonstrations``.

    A filter left at ``None`` does not filter. A string (or vocabulary member)
    matches that value; a list, tuple or set matches any of its values.
    ``usable`` and ``labeled`` (both labels set) take ``True`` or ``False``.

    Raises
    ------
    TypeError
        For an unknown filter.
    ValueError
        For a state or label that does not exist, or a non-boolean
        ``usable``/``labeled``.
    """
    unknown = sorted(set(filters) - set(FILTERS))
    if unknown:
        # TypeError, as Python raises for an unknown keyword of a function with explicit ones.
        raise TypeError(f"unknown filter {unknown[0]!r} (choose from {', '.join(FILTERS)})")
    where: list[ColumnElement[bool]] = []
    for name, value in filters.items():
        if value is None:
            continue
        if name in ("usable", "labeled"):
            if not isinstance(value, bool):
                raise ValueError(f"filter {name!r} takes True or False, got {value!r}")
            if name == "usable":
                where.append(DemonstrationRow.usable.is_(value))
            else:
                both = DemonstrationRow.speech_label.is_not(None) & DemonstrationRow.movement_label.is_not(None)
                where.append(both if value else ~both)
            continue
        column, vocabulary = _FILTER_COLUMNS[name]
        if isinstance(value, str):
            values = [value]
        elif isinstance(value, (list, tuple, set, frozenset)):
            values = list(value)
        else:
            raise ValueError(f"filter {name!r} takes a string or a list of strings, got {value!r}")
        if vocabulary is not None:
            values = [vocabulary.parse(v).value for v in values]
        elif not all(isinstance(v, str) for v in values):
            raise ValueError(f"filter {name!r} takes strings, got {value!r}")
        where.append(column == values[0] if len(values) == 1 else column.in_(values))
    return where


# -- loading ------------------------------------------------------------------
def load_demonstrations(session: Session, where: list[ColumnElement[bool]], where_file: str) -> list[Demonstration]:
    """The demonstrations matching ``where``, in import order, with three queries in all.

    Utterances and joint frames of all matching demonstrations come in one query
    each (selected by a subquery, so there is no limit on how many match), then
    are split by demonstration in NumPy.
    """
    rows = session.scalars(select(DemonstrationRow).where(*where).order_by(DemonstrationRow.pk)).all()
    if not rows:
        return []
    pks = select(DemonstrationRow.pk).where(*where).scalar_subquery() if where else None

    utt = select(UtteranceRow).order_by(UtteranceRow.demonstration_pk, UtteranceRow.position)
    if pks is not None:
        utt = utt.where(UtteranceRow.demonstration_pk.in_(pks))
    utterances: dict[int, list[Utterance]] = {}
    for u in session.scalars(utt):
        utterances.setdefault(u.demonstration_pk, []).append(Utterance(u.start_s, u.end_s, u.text, u.audio))

    frames = select(JointFrame.demonstration_pk, *JOINT_COLUMNS).order_by(JointFrame.demonstration_pk, JointFrame.frame)
    if pks is not None:
        frames = frames.where(JointFrame.demonstration_pk.in_(pks))
    result = session.execute(frames).all()
    width = 1 + len(JOINT_COLUMNS)
    # fromiter over the flattened rows: np.array() on SQLAlchemy rows probes each one and is 10x slower.
    table = np.fromiter(chain.from_iterable(result), dtype=np.float64, count=len(result) * width).reshape(-1, width)
    # Rows come sorted by demonstration: find where each one's block starts.
    owners, starts, counts = np.unique(table[:, 0].astype(np.int64), return_index=True, return_counts=True)
    blocks = {int(pk): (int(s), int(c)) for pk, s, c in zip(owners, starts, counts)}

    out = []
    for row in rows:
        start, count = blocks.get(row.pk, (0, 0))
        if count != row.n_frames:
            raise RepositoryError(
                f"corrupt database: {count} joint frames stored, {row.n_frames} expected",
                file=where_file, record=row.id, field="joints",
            )
        joints = table[start:start + count, 1:].copy()
        joints.setflags(write=False)
        out.append(Demonstration(
            id=row.id,
            demonstrator=row.demonstrator,
            activity=row.activity,
            number=row.number,
            behavior=row.behavior,
            step=row.step,
            functioning=FunctioningState(row.functioning),
            activity_state=ActivityState(row.activity_state),
            utterances=tuple(utterances.get(row.pk, ())),
            joints=joints,
            rate_hz=row.rate_hz,
            usable=row.usable,
            unusable_reason=row.unusable_reason,
            speech_label=None if row.speech_label is None else SpeechLabel(row.speech_label),
            movement_label=None if row.movement_label is None else MovementLabel(row.movement_label),
        ))
    return out


def chunked(values: Iterable[Any], size: int = 500) -> Iterable[list[Any]]:
    """Split ``values`` into lists of at most ``size``, under every database's bound-parameter limit."""
    chunk: list[Any] = []
    for value in values:
        chunk.append(value)
        if len(chunk) == size:
            yield chunk
            chunk = []
    if chunk:
        yield chunk
