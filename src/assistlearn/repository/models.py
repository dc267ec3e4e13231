"""The behavior repository's tables, as SQLAlchemy 2 ORM classes.

One row per demonstration, per utterance and per joint frame, so that every part
of a demonstration can be queried in plain SQL (``SELECT avg(left_shoulder) FROM
joint_frames ...``) rather than hidden in a blob. Vocabulary columns are strings
with ``CHECK`` constraints, so a row written by hand in SQL cannot hold a state or
label that the package does not know either. The one blob is a user's learned
policy (:class:`PolicyRow`): the agent's own ``.npz`` file, read and written whole.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    CheckConstraint,
    DateTime,
    Double,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from ..demonstrations.record import JOINT_NAMES
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel

SCHEMA_VERSION = 1
"""Version of the table layout below; bump it with every incompatible change."""
APPLICATION = "assistlearn"
"""Marker in the meta table telling an assistlearn repository from other databases."""
ADDED_TABLES = ("policies",)
"""Tables added to schema version 1 without changing the others: opening a repository
that lacks them adds them (older assistlearn versions ignore them)."""


def _one_of(column: str, names: tuple[str, ...], *, nullable: bool = False) -> CheckConstraint:
    allowed = ", ".join(f"'{n}'" for n in names)
    condition = f"{column} IN ({allowed})"
    if nullable:
        condition = f"{column} IS NULL OR {condition}"
    return CheckConstraint(condition, name=f"ck_{column}")


class Base(DeclarativeBase):
    """Declarative base of the repository tables."""


class Meta(Base):
    """Key/value facts about the repository itself (application marker, schema version)."""

    __tablename__ = "assistlearn_meta"

    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    value: Mapped[str] = mapped_column(Text)


class ImportBatch(Base):
    """One call of :meth:`Repository.import_demonstrations`: where the records came from."""

    __tablename__ = "imports"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    source: Mapped[str | None] = mapped_column(Text)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    count: Mapped[int] = mapped_column(Integer)


class DemonstrationRow(Base):
    """The scalar fields of one :class:`~assistlearn.demonstrations.Demonstration`.

    ``pk`` grows with every insert, so ordering by it gives import order; the
    record's own ``id`` is a unique string chosen by whoever recorded it.
    """

    __tablename__ = "demonstrations"
    __table_args__ = (
        _one_of("functioning", FunctioningState.names()),
        _one_of("activity_state", ActivityState.names()),
        _one_of("speech_label", SpeechLabel.names(), nullable=True),
        _one_of("movement_label", MovementLabel.names(), nullable=True),
        CheckConstraint("n_frames > 0", name="ck_n_frames"),
        Index("ix_demonstrations_behavior_labels", "behavior", "speech_label", "movement_label"),
        Index("ix_demonstrations_scenario", "step", "functioning", "activity_state"),
    )

    pk: Mapped[int] = mapped_column(Integer, primary_key=True)
    id: Mapped[str] = mapped_column(String(255), unique=True)
    import_id: Mapped[int] = mapped_column(ForeignKey("imports.id"), index=True)
    demonstrator: Mapped[str] = mapped_column(String(255), index=True)
    activity: Mapped[str] = mapped_column(String(255), index=True)
    number: Mapped[int] = mapped_column(Integer)
    behavior: Mapped[str] = mapped_column(String(255))
    step: Mapped[str] = mapped_column(String(255))
    functioning: Mapped[str] = mapped_column(String(32))
    activity_state: Mapped[str] = mapped_column(String(32))
    rate_hz: Mapped[float] = mapped_column(Double)
    n_frames: Mapped[int] = mapped_column(Integer)
    """Stored so that the frames of many demonstrations, read in one query, can be split."""
    usable: Mapped[bool] = mapped_column(Boolean)
    unusable_reason: Mapped[str | None] = mapped_column(Text)
    speech_label: Mapped[str | None] = mapped_column(String(32))
    movement_label: Mapped[str | None] = mapped_column(String(32))


class UtteranceRow(Base):
    """One utterance of a demonstration; ``position`` keeps the spoken order."""

    __tablename__ = "utterances"

    demonstration_pk: Mapped[int] = mapped_column(ForeignKey("demonstrations.pk"), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    # "_s" names say the unit and keep clear of SQL's reserved word END.
    start_s: Mapped[float] = mapped_column(Double)
    end_s: Mapped[float] = mapped_column(Double)
    text: Mapped[str] = mapped_column(Text)
    audio: Mapped[str | None] = mapped_column(Text)


class JointFrame(Base):
    """One frame of a demonstration's arm motion: the six robot joint angles in radians.

    Columns follow :data:`~assistlearn.demonstrations.JOINT_NAMES`. ``Double`` is
    8-byte REAL on SQLite and double precision elsewhere, so float64 angles
    come back exactly (SQLite reads -0.0 back as 0.0, which compares equal).
    """

    __tablename__ = "joint_frames"

    demonstration_pk: Mapped[int] = mapped_column(ForeignKey("demonstrations.pk"), primary_key=True)
    frame: Mapped[int] = mapped_column(Integer, primary_key=True)
    left_shoulder: Mapped[float] = mapped_column(Double)
    left_elbow_pitch: Mapped[float] = mapped_column(Double)
    left_elbow_yaw: Mapped[float] = mapped_column(Double)
    right_shoulder: Mapped[float] = mapped_column(Double)
    right_elbow_pitch: Mapped[float] = mapped_column(Double)
    right_elbow_yaw: Mapped[float] = mapped_column(Double)


class ModelRow(Base):
    """Metadata of a trained model; the artifact itself lives at ``uri`` (JSON, ``.npz``, skops)."""

    __tablename__ = "models"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(255))
    kind: Mapped[str] = mapped_column(String(64), index=True)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    uri: Mapped[str] = mapped_column(Text)
    params: Mapped[Any] = mapped_column(JSON)
    metrics: Mapped[Any] = mapped_column(JSON)


class ModelImport(Base):
    """Which import batches a model was trained on (many to many)."""

    __tablename__ = "model_imports"

    model_id: Mapped[int] = mapped_column(ForeignKey("models.id"), primary_key=True)
    import_id: Mapped[int] = mapped_column(ForeignKey("imports.id"), primary_key=True)


class PolicyRow(Base):
    """A user's learned policy for one activity, stored whole: the agent's ``.npz`` bytes.

    Rewritten after every completed turn of an assistance session (see
    :mod:`assistlearn.repository.policies`), so it is always the policy as it
    was after the last completed turn.
    """

    __tablename__ = "policies"
    __table_args__ = (
        CheckConstraint("turns >= 0", name="ck_policy_turns"),
        CheckConstraint("sessions >= 0", name="ck_policy_sessions"),
    )

    user: Mapped[str] = mapped_column(String(255), primary_key=True)
    activity: Mapped[str] = mapped_column(String(255), primary_key=True)
    npz: Mapped[bytes] = mapped_column(LargeBinary)
    """:meth:`TabularAgent.save <assistlearn.agents.base.TabularAgent.save>`'s file, byte for byte (NumPy arrays and JSON; loaded without pickle)."""
    turns: Mapped[int] = mapped_column(Integer)
    """Completed turns the policy has learned from, over all sessions."""
    sessions: Mapped[int] = mapped_column(Integer)
    """Sessions with at least one completed turn."""
    updated: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    robot: Mapped[str | None] = mapped_column(String(255))
    """The robot that wrote it last (``assist --robot-id``); ``None`` when none was named."""


class TurnRow(Base):
    """One completed turn of an assistance session, stored in the transaction that updates the policy.

    So the turns stored are the turns the policies have learned from, one for one,
    whichever robot ran them; ``robot`` and ``session`` say which run it was.
    """

    __tablename__ = "turns"
    __table_args__ = (
        CheckConstraint("number >= 1", name="ck_turn_number"),
        Index("ix_turns_user_activity", "user", "activity"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user: Mapped[str] = mapped_column(String(255))
    activity: Mapped[str] = mapped_column(String(255))
    robot: Mapped[str | None] = mapped_column(String(255))
    session: Mapped[str] = mapped_column(String(64), index=True)
    """The session's id, as its log names it."""
    number: Mapped[int] = mapped_column(Integer)
    """1 for the session's first turn."""
    state: Mapped[int] = mapped_column(Integer)
    action: Mapped[int] = mapped_column(Integer)
    reward: Mapped[float] = mapped_column(Double)
    next_state: Mapped[int] = mapped_column(Integer)
    done: Mapped[bool] = mapped_column(Boolean)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class Setting(Base):
    """A user setting such as movement-label thresholds, stored as JSON."""

    __tablename__ = "settings"

    key: Mapped[str] = mapped_column(String(255), primary_key=True)
    value: Mapped[Any] = mapped_column(JSON)


JOINT_COLUMNS = tuple(JointFrame.__table__.c[name] for name in JOINT_NAMES)
"""The angle columns of ``joint_frames`` in the order of ``JOINT_NAMES``.

Looking them up by name makes a renamed joint fail at import, not corrupt data.
"""
