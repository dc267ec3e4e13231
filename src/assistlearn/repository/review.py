"""Reviewing demonstrations: a page of the list, corrections of labels, unusable marks, deletion, coverage.

The list reads only the demonstration rows (and the words of the page's rows), never
joint frames, so a page of a repository of any size is two small queries. A change
goes through :func:`~assistlearn.repository.site.audited`: the demonstration row,
the correction (or mark) that keeps the old value, and the audit entry are one
transaction.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import delete, func, select

from ..errors import RepositoryError, UsageError
from ..states import MovementLabel, SpeechLabel
from .models import DemonstrationRow, JointFrame, PolicyRow, UtteranceRow
from .queries import demonstration_filters
from .site import LabelCorrectionRow, UnusableMarkRow, audited
from .policies import PolicyInfo, _info
from .store import Repository, _now, _utc, no_such_demonstration

MAX_REASON = 500
"""The longest reason a demonstration is unusable for (the form's limit, kept by the server too)."""


@dataclass(frozen=True)
class DemoSummary:
    """One row of the demonstrations list."""

    id: str
    behavior: str
    step: str
    demonstrator: str
    functioning: str
    activity_state: str
    speech_label: str | None
    movement_label: str | None
    usable: bool
    unusable_reason: str | None
    words: str
    """The utterances' texts, joined."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class LabelCorrection:
    """A correction of a demonstration's labels: what they were, what they became, who, when."""

    at: datetime
    who: str
    speech_before: str | None
    movement_before: str | None
    speech: str | None
    movement: str | None

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "at": self.at.isoformat()}


@dataclass(frozen=True)
class UnusableMark:
    """A caregiver's mark that a demonstration is unusable, and what it was before."""

    at: datetime
    who: str
    reason: str
    usable_before: bool
    reason_before: str | None

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "at": self.at.isoformat()}


def demonstration_page(repo: Repository, *, offset: int = 0, limit: int = 50,
                       **filters: Any) -> tuple[list[DemoSummary], int]:
    """The ``limit`` demonstrations from ``offset`` matching ``filters`` (those of
    ``Repository.demonstrations``), in import order, and how many match in all."""
    if offset < 0 or not 1 <= limit <= 1000:
        raise ValueError(f"offset must be >= 0 and limit in 1..1000, got {offset}, {limit}")
    where = demonstration_filters(**filters)
    t = DemonstrationRow
    with repo._transaction("query") as s:
        total = s.scalar(select(func.count()).select_from(t).where(*where))
        rows = s.scalars(select(t).where(*where).order_by(t.pk).offset(offset).limit(limit)).all()
        words: dict[int, list[str]] = {}
        if rows:
            for pk, text in s.execute(select(UtteranceRow.demonstration_pk, UtteranceRow.text)
                                      .where(UtteranceRow.demonstration_pk.in_([r.pk for r in rows]))
                                      .order_by(UtteranceRow.demonstration_pk, UtteranceRow.position)):
                words.setdefault(pk, []).append(text)
        return [DemoSummary(r.id, r.behavior, r.step, r.demonstrator, r.functioning, r.activity_state, r.speech_label,
                            r.movement_label, r.usable, r.unusable_reason, " ".join(words.get(r.pk, [])))
                for r in rows], total


def _row(s, repo: Repository, id: str) -> DemonstrationRow:
    row = s.scalars(select(DemonstrationRow).where(DemonstrationRow.id == id)).first()
    if row is None:
        raise no_such_demonstration(repo.location, id)
    return row


def correct_labels(repo: Repository, id: str, speech: SpeechLabel | str | None, movement: MovementLabel | str | None,
                   *, who: str) -> LabelCorrection:
    """Set a demonstration's labels to ``speech`` and ``movement``, keeping the old ones in a correction.

    The demonstration row takes the new labels, so the next CART training (and every other
    reader) uses them; the correction row and the audit entry say who changed them and when.

    Raises
    ------
    ValueError
        For a label that does not exist.
    UsageError
        If the demonstration has these labels already (a correction would change nothing).
    RepositoryError
        If there is no such demonstration.
    """
    speech = None if speech in (None, "") else SpeechLabel.parse(speech).value
    movement = None if movement in (None, "") else MovementLabel.parse(movement).value
    detail: dict[str, Any] = {"speech": speech, "movement": movement}
    with audited(repo, who, "labels.correct", id, detail) as s:
        row = _row(s, repo, id)
        if (row.speech_label, row.movement_label) == (speech, movement):
            raise UsageError(f"{id} has these labels already ({speech or 'none'} speech, {movement or 'none'} "
                             "movement): nothing to correct")
        detail.update(speech_before=row.speech_label, movement_before=row.movement_label)
        correction = LabelCorrectionRow(demonstration_pk=row.pk, at=_now(), who=who, speech_before=row.speech_label,
                                        movement_before=row.movement_label, speech=speech, movement=movement)
        s.add(correction)
        row.speech_label, row.movement_label = speech, movement
        return LabelCorrection(correction.at, who, correction.speech_before, correction.movement_before, speech, movement)


def mark_unusable(repo: Repository, id: str, reason: str, *, who: str) -> UnusableMark:
    """Mark a demonstration unusable for ``reason`` (kept with who and when, and what it was).

    Raises
    ------
    UsageError
        For an empty reason, or one over :data:`MAX_REASON` characters.
    RepositoryError
        If there is no such demonstration.
    """
    reason = reason.strip() if isinstance(reason, str) else ""
    if not reason:
        raise UsageError("say why the demonstration is unusable")
    if len(reason) > MAX_REASON:
        raise UsageError(f"a reason is at most {MAX_REASON} characters, got {len(reason):,}")
    detail: dict[str, Any] = {"reason": reason}
    with audited(repo, who, "demonstration.unusable", id, detail) as s:
        row = _row(s, repo, id)
        detail.update(usable_before=row.usable, reason_before=row.unusable_reason)
        mark = UnusableMarkRow(demonstration_pk=row.pk, at=_now(), who=who, reason=reason, usable_before=row.usable,
                               reason_before=row.unusable_reason)
        s.add(mark)
        row.usable, row.unusable_reason = False, reason
        return UnusableMark(mark.at, who, reason, mark.usable_before, mark.reason_before)


def history(repo: Repository, id: str) -> tuple[list[LabelCorrection], list[UnusableMark]]:
    """A demonstration's label corrections and unusable marks, oldest first."""
    with repo._transaction("query") as s:
        pk = _row(s, repo, id).pk
        corrections = [LabelCorrection(_utc(c.at), c.who, c.speech_before, c.movement_before, c.speech, c.movement)
                       for c in s.scalars(select(LabelCorrectionRow).where(LabelCorrectionRow.demonstration_pk == pk)
                                          .order_by(LabelCorrectionRow.id))]
        marks = [UnusableMark(_utc(m.at), m.who, m.reason, m.usable_before, m.reason_before)
                 for m in s.scalars(select(UnusableMarkRow).where(UnusableMarkRow.demonstration_pk == pk)
                                    .order_by(UnusableMarkRow.id))]
    return corrections, marks


def delete_demonstration(repo: Repository, id: str, *, who: str) -> None:
    """Delete a demonstration with its words, frames, corrections and marks (audited)."""
    with audited(repo, who, "demonstration.delete", id, {}) as s:
        pk = _row(s, repo, id).pk
        for table, column in ((UtteranceRow, UtteranceRow.demonstration_pk), (JointFrame, JointFrame.demonstration_pk),
                              (LabelCorrectionRow, LabelCorrectionRow.demonstration_pk),
                              (UnusableMarkRow, UnusableMarkRow.demonstration_pk)):
            s.execute(delete(table).where(column == pk))
        s.execute(delete(DemonstrationRow).where(DemonstrationRow.pk == pk))


def coverage(repo: Repository, activity: str | None = None) -> dict[tuple[str, str, str, str], int]:
    """How many usable, labeled demonstrations there are per ``(behavior, speech, movement, step)``."""
    t = DemonstrationRow
    query = (select(t.behavior, t.speech_label, t.movement_label, t.step, func.count())
             .where(t.usable.is_(True), t.speech_label.is_not(None), t.movement_label.is_not(None))
             .group_by(t.behavior, t.speech_label, t.movement_label, t.step))
    if activity is not None:
        query = query.where(t.activity == activity)
    with repo._transaction("query") as s:
        return {(b, sp, mv, st): n for b, sp, mv, st, n in s.execute(query)}



def residents(repo: Repository, activity: str) -> list[PolicyInfo]:
    """What is known of every stored policy for ``activity`` (not the agents), by user."""
    with repo._transaction("query") as s:
        return [_info(row) for row in s.scalars(select(PolicyRow).where(PolicyRow.activity == activity)
                                                 .order_by(PolicyRow.user))]
