"""Records and SQL for the repository tests: a valid demonstration, record equality to the bit,
one statement run outside assistlearn, and a repository as it was when schema revisions began."""

from __future__ import annotations

import zlib

import numpy as np
from alembic import command
from sqlalchemy import create_engine, text

from assistlearn.demonstrations.record import Demonstration, Utterance
from assistlearn.repository.migrating import BASELINE, _config
from assistlearn.states import ActivityState, FunctioningState


def make_demo(id: str, **fields) -> Demonstration:
    """A valid demonstration; ``fields`` override any attribute."""
    rng = np.random.default_rng(zlib.crc32(id.encode()))
    base = dict(
        id=id, demonstrator="caregiver-1", activity="tea-making", number=1, behavior="instruct_next_step",
        step="boil_water", functioning=FunctioningState.FOCUSED, activity_state=ActivityState.COMPLETED,
        utterances=(Utterance(0.0, 1.2, "fill the kettle"), Utterance(2.5, 3.0, "good", audio="a/1.wav")),
        joints=rng.uniform(-1.5, 1.5, size=(12, 6)),
    )
    base.update(fields)
    return Demonstration(**base)


def same_records(got: list[Demonstration], want: list[Demonstration]) -> bool:
    """Equal records, and joint angles equal to the bit (-0.0 normalized: SQLite keeps no sign of zero)."""
    return got == want and all((g.joints + 0.0).tobytes() == (w.joints + 0.0).tobytes() for g, w in zip(got, want))


def sql(url: str, statement: str, **params) -> list[tuple]:
    """Run one SQL statement (with ``:name`` parameters) on the database at ``url`` outside assistlearn;
    its rows (if any)."""
    engine = create_engine(url)
    try:
        with engine.begin() as conn:
            result = conn.execute(text(statement), params)
            return [tuple(row) for row in result] if result.returns_rows else []
    finally:
        engine.dispose()


def at_baseline(url: str) -> None:
    """Make the empty database at ``url`` a repository of the baseline revision (the schema when
    revisions began), by running that revision alone."""
    engine = create_engine(url)
    try:
        with engine.begin() as conn:
            command.upgrade(_config(conn), BASELINE)
    finally:
        engine.dispose()
