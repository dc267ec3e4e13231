"""The web app's own tables: accounts, the audit log, label corrections and unusable marks.

They sit in the behavior repository beside the demonstrations they are about, on the
same :class:`~assistlearn.repository.models.Base`, so one database is still the
robot's whole memory. A correction or a mark never loses what it replaces: the
demonstration row takes the new value (so every reader, the CART training first,
uses it), and the correction row keeps the old one with who changed it and when.

Every change made through the web app writes one :class:`AuditRow` in the same
transaction as the change itself (:func:`audited`): an entry exists exactly when
the change does.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import Boolean, CheckConstraint, DateTime, ForeignKey, Integer, String, Text, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from .._text import excerpt, name_problem
from ..errors import UsageError
from .models import Base, UtteranceRow
from .queries import MAX_NAME
from .store import Repository, _now, _utc
from .transactions import exclusive

ROLES = ("caregiver", "admin")
"""Account roles: a caregiver teaches, reviews and runs sessions; an admin also manages
accounts and deletes data."""


class AccountRow(Base):
    """A person who signs in to the web app; only a memory-hard hash of the password is kept."""

    __tablename__ = "accounts"
    __table_args__ = (CheckConstraint("role IN ('caregiver', 'admin')", name="ck_account_role"),)

    name: Mapped[str] = mapped_column(String(255), primary_key=True)
    role: Mapped[str] = mapped_column(String(16))
    password_hash: Mapped[str] = mapped_column(Text)
    """An argon2id hash in its PHC string form (``$argon2id$v=19$...``)."""
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class AuditRow(Base):
    """One change: who made it, what it was, to what, and when (UTC)."""

    __tablename__ = "audit"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    at: Mapped[datetime] = mapped_column(DateTime(timezone=True), index=True)
    who: Mapped[str] = mapped_column(String(255))
    action: Mapped[str] = mapped_column(String(64))
    target: Mapped[str] = mapped_column(Text)
    detail: Mapped[str] = mapped_column(Text)
    """JSON of what changed (old and new values)."""


class LabelCorrectionRow(Base):
    """A caregiver's correction of a demonstration's labels; ``*_before`` keep the originals."""

    __tablename__ = "label_corrections"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    demonstration_pk: Mapped[int] = mapped_column(ForeignKey("demonstrations.pk"), index=True)
    at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    who: Mapped[str] = mapped_column(String(255))
    speech_before: Mapped[str | None] = mapped_column(String(32))
    movement_before: Mapped[str | None] = mapped_column(String(32))
    speech: Mapped[str | None] = mapped_column(String(32))
    movement: Mapped[str | None] = mapped_column(String(32))


class UnusableMarkRow(Base):
    """A caregiver marked a demonstration unusable; ``*_before`` keep what it was."""

    __tablename__ = "unusable_marks"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    demonstration_pk: Mapped[int] = mapped_column(ForeignKey("demonstrations.pk"), index=True)
    at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    who: Mapped[str] = mapped_column(String(255))
    reason: Mapped[str] = mapped_column(Text)
    usable_before: Mapped[bool] = mapped_column(Boolean)
    reason_before: Mapped[str | None] = mapped_column(Text)


SITE_TABLES = (AccountRow.__tablename__, AuditRow.__tablename__, LabelCorrectionRow.__tablename__,
               UnusableMarkRow.__tablename__)
"""The tables of this module, added to an older repository when it is opened."""


@dataclass(frozen=True)
class Account:
    """A signed-up person (never their password hash)."""

    name: str
    role: str
    created: datetime

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "created": self.created.isoformat()}

    @property
    def admin(self) -> bool:
        return self.role == "admin"


@dataclass(frozen=True)
class AuditEntry:
    """One row of the audit log."""

    id: int
    at: datetime
    who: str
    action: str
    target: str
    detail: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "at": self.at.isoformat()}


def possible_name(name: Any) -> bool:
    """Whether ``name`` could be an account's (or a resident's, a robot's): 1 to 255 characters, each
    printable (:func:`~assistlearn._text.name_problem`), without surrounding spaces."""
    return isinstance(name, str) and 1 <= len(name) <= MAX_NAME and name_problem(name) is None and name == name.strip()


def check_name(name: Any, what: str = "account name") -> str:
    """``name`` if it is :func:`possible_name`; else a UsageError (quoting at most 40 characters of it)."""
    if not possible_name(name):
        why = name_problem(name) if isinstance(name, str) else None
        raise UsageError(f"{what} must be 1 to {MAX_NAME} printable characters without surrounding spaces, "
                         f"got {why or excerpt(name)}")
    return name


@contextmanager
def audited(repo: Repository, who: str, action: str, target: str, detail: dict[str, Any]) -> Iterator[Session]:
    """One transaction of ``repo`` that also writes the audit entry of the change it makes.

    The block may add to ``detail`` (old values it reads); the entry is written last,
    so a change that fails leaves no entry. Calls of ``repo`` in the block (an import) are
    part of the transaction (:mod:`.transactions`): committed with the entry, or not at all.
    """
    with exclusive(repo, action) as s:  # a writer from its start: two caregivers' changes take turns
        yield s
        s.add(AuditRow(at=_now(), who=who, action=action, target=target, detail=json.dumps(detail, sort_keys=True)))


def record_change(repo: Repository, who: str, action: str, target: str, detail: dict[str, Any]) -> None:
    """Write the audit entry of a change made elsewhere (a session started, a study job)."""
    with audited(repo, who, action, target, detail):
        pass


def audit_log(repo: Repository, *, limit: int | None = 200, target: str | None = None,
              action: str | None = None) -> list[AuditEntry]:
    """The newest ``limit`` audit entries (all with ``None``; of one ``target`` and one ``action``, if
    given), newest first."""
    query = select(AuditRow).order_by(AuditRow.id.desc()).limit(limit)
    if target is not None:
        query = query.where(AuditRow.target == target)
    if action is not None:
        query = query.where(AuditRow.action == action)
    with repo._transaction("query") as s:
        return [AuditEntry(r.id, _utc(r.at), r.who, r.action, r.target, json.loads(r.detail)) for r in s.scalars(query)]


def recording_files(repo: Repository) -> set[str]:
    """The recordings the repository's utterances name (``Utterance.audio``): files someone keeps."""
    with repo._transaction("query") as s:
        return set(s.scalars(select(UtteranceRow.audio).where(UtteranceRow.audio.is_not(None))))


def check_role(role: Any) -> str:
    """``role`` if it is one of :data:`ROLES`; else a UsageError."""
    if role not in ROLES:
        raise UsageError(f"unknown role {role!r} (choose from {', '.join(ROLES)})")
    return role


def _same_names(s: Session, name: str) -> list[AccountRow]:
    """The accounts whose name is ``name`` regardless of case, by name (one at most, but a repository
    made before names were unique regardless of case may hold two). Compared in Python, as
    ``str.casefold`` does: SQLite's ``lower()`` folds only ASCII letters, PostgreSQL's by its locale."""
    folded = name.casefold()
    return [r for r in s.scalars(select(AccountRow).order_by(AccountRow.name)) if r.name.casefold() == folded]


def check_new_name(repo: Repository, name: str) -> None:
    """UsageError naming the account if one is called ``name`` already, regardless of case (``ADA``
    beside ``ada`` would be two accounts that only the case of one letter tells apart)."""
    with repo._transaction("query") as s:
        taken = [r.name for r in _same_names(s, name)]
    if taken:
        also = "" if taken[0] == name else " (account names are the same whatever their case)"
        raise UsageError(f"there is already an account {taken[0]!r} in {repo.location}{also}")


def add_account(repo: Repository, name: str, role: str, password_hash: str, *, who: str) -> Account:
    """Store a new account (its password already hashed); UsageError if the name is taken, regardless
    of case (:func:`check_new_name`)."""
    check_name(name)
    check_role(role)
    created = _now()
    with audited(repo, who, "account.add", name, {"role": role}) as s:
        check_new_name(repo, name)  # inside the write transaction: two adds at once take turns
        s.add(AccountRow(name=name, role=role, password_hash=password_hash, created=created))
    return Account(name, role, created)


def account_hash(repo: Repository, name: str) -> tuple[Account, str] | None:
    """The account called ``name`` and its password hash, or ``None``.

    ``name`` names the account whatever its case (``ADA`` signs in as ``ada``). In a repository made
    before names were unique regardless of case, the exact name of one of two accounts that differ
    only by case names it; any other case of them names none (``None``, as for an unknown name)."""
    with repo._transaction("query") as s:
        row = s.get(AccountRow, name)
        if row is None:
            same = _same_names(s, name)
            row = same[0] if len(same) == 1 else None
        return None if row is None else (Account(row.name, row.role, _utc(row.created)), row.password_hash)


def set_password_hash(repo: Repository, name: str, password_hash: str) -> None:
    """Replace an account's hash (argon2 asks for it when its parameters have changed); not audited:
    the password stays the same."""
    with repo._transaction("saving the account") as s:
        row = s.get(AccountRow, name)
        if row is not None:
            row.password_hash = password_hash


def accounts(repo: Repository) -> list[Account]:
    """Every account, by name."""
    with repo._transaction("query") as s:
        return [Account(r.name, r.role, _utc(r.created)) for r in s.scalars(select(AccountRow).order_by(AccountRow.name))]
