"""The behavior repository: demonstrations, labels, trained models and settings in one database.

SQLite by default (a file in the working folder); any SQLAlchemy URL otherwise
(see :mod:`.opening`). Every write is one transaction, so a failed import
changes nothing.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator, Mapping
from contextlib import AbstractContextManager
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import Engine, bindparam, func, insert, select, update
from sqlalchemy.orm import Session

from ..demonstrations.record import JOINT_NAMES, Demonstration
from ..errors import DemonstrationError, RepositoryError, UsageError
from ..states import MovementLabel, SpeechLabel
from .models import DemonstrationRow, ImportBatch, JointFrame, ModelImport, ModelRow, Setting, UtteranceRow
from .opening import open_engine
from .queries import chunked, demonstration_filters, load_demonstrations, record_rows, vocabulary_value
from .records import LEGACY_MODEL_KINDS, ImportInfo, ModelInfo
from .transactions import repository_transaction

Filter = str | Iterable[str] | None
"""A query filter: one value, any of several, or ``None`` for no filtering."""
LabeledBehavior = tuple[str, SpeechLabel, MovementLabel]
"""``(behavior, speech, movement)``: one behavior displayed with one pair of labels."""


def no_such_demonstration(location: str, id: str) -> RepositoryError:
    """The error for an id the repository does not hold, and where the ids are."""
    return RepositoryError("no such demonstration in the repository (`assistlearn repo list` shows the ids)",
                           file=location, record=id)


FRAMES_PER_INSERT = 2_000
"""Joint frames sent to the database in one ``executemany``: about 2.5 MB of rows at a time."""


def _frame_rows(pks: list[int], tracks: list[np.ndarray]) -> Iterator[dict[str, Any]]:
    """The ``joint_frames`` rows of a batch, in order, made a chunk at a time."""
    for pk, joints in zip(pks, tracks):
        for start in range(0, len(joints), FRAMES_PER_INSERT):
            for f, angles in enumerate(joints[start:start + FRAMES_PER_INSERT].tolist(), start):
                yield {"demonstration_pk": pk, "frame": f, **dict(zip(JOINT_NAMES, angles))}


class Repository:
    """The behavior repository (see the module docstring).

    Parameters
    ----------
    url_or_path
        A file path (``"behaviors.db"``), ``":memory:"``, or an SQLAlchemy URL
        (``"sqlite:///x.db"``, ``"sqlite://"`` in memory, ``"postgresql://..."``).
    create
        Create the tables when the database is new or empty. With ``False`` a
        missing or empty database is an error.

    Raises
    ------
    RepositoryError
        When the database cannot be opened, is corrupt, is not an assistlearn
        repository, or has another schema version. The message names the file.

    Examples
    --------
    >>> with Repository("behaviors.db") as repo:            # doctest: +SKIP
    ...     repo.import_demonstrations(demos, source="study.jsonl")
    ...     repo.labeled_behaviors()
    """

    def __init__(self, url_or_path: str | Path, *, create: bool = True) -> None:
        engine, location, _ = open_engine(url_or_path, create=create)
        self.location: str = location
        """Where the repository is: its file, or its URL without the password."""
        self._engine: Engine | None = engine

    def _fail(self, message: str) -> RepositoryError:
        return RepositoryError(message, file=self.location)

    def _transaction(self, action: str) -> AbstractContextManager[Session]:
        """One transaction; database errors become a RepositoryError, anything raised rolls back. Begun
        inside another of this repository, it is part of that one (:mod:`.transactions`)."""
        return repository_transaction(self, self._engine, self.location, action)

    # -- demonstrations -----------------------------------------------------------
    def import_demonstrations(
        self, demos: Iterable[Demonstration | Mapping[str, Any]], source: str | Path | None = None
    ) -> int:
        """Add a batch of demonstrations in one transaction; return how many were added.

        Parameters
        ----------
        demos
            :class:`Demonstration` records, or dicts in the form of
            :meth:`Demonstration.to_dict`.
        source
            The file the batch came from: recorded with the batch and named in errors.

        Raises
        ------
        DemonstrationError
            If any record is malformed (a state or label that does not exist,
            joints not a finite ``(n, 6)`` array, ...) or its id is already in
            the repository or twice in the batch. Nothing is imported then.
        """
        src = None if source is None else str(source)
        checked = [record_rows(d, i, src) for i, d in enumerate(demos)]
        seen: dict[str, int] = {}
        for i, (row, _, _) in enumerate(checked):
            if row["id"] in seen:
                raise DemonstrationError(f"id appears twice in the batch (records {seen[row['id']]} and {i})",
                                         file=src, record=row["id"], field="id")
            seen[row["id"]] = i
        if not checked:
            return 0
        with self._transaction("import") as s:
            if taken := self.held(seen):
                raise DemonstrationError("id is already in the repository", file=src, record=taken[0], field="id")
            batch = ImportBatch(source=src, created=_now(), count=len(checked))
            s.add(batch)
            s.flush()
            # Plain executemany, then read the keys back by batch: RETURNING in parameter
            # order makes SQLite send one INSERT per record.
            s.execute(insert(DemonstrationRow.__table__), [{**row, "import_id": batch.id} for row, _, _ in checked])
            keys = dict(s.execute(select(DemonstrationRow.id, DemonstrationRow.pk)
                                  .where(DemonstrationRow.import_id == batch.id)).all())
            pks = [keys[row["id"]] for row, _, _ in checked]
            utterances = [{**u, "demonstration_pk": pk} for pk, (_, us, _) in zip(pks, checked) for u in us]
            if utterances:
                s.execute(insert(UtteranceRow.__table__), utterances)
            # Core executemany of plain dicts: tens of thousands of frames in a fraction of a second,
            # a chunk at a time (a frame as a dict of Python floats is over a hundred times its 48 bytes).
            for frames in chunked(_frame_rows(pks, [joints for _, _, joints in checked]), FRAMES_PER_INSERT):
                s.execute(insert(JointFrame.__table__), frames)
        return len(checked)

    def held(self, ids: Iterable[str]) -> list[str]:
        """Those of ``ids`` the repository holds a demonstration of, in the order given: a demonstration
        is its id, so importing one of these again is refused (:meth:`import_demonstrations`), and a
        recording ingested again is told apart from a new one by it (``teach``, the web app's Teach)."""
        ids = list(dict.fromkeys(ids))
        with self._transaction("query") as s:
            found = {i for chunk in chunked(ids)
                     for i in s.scalars(select(DemonstrationRow.id).where(DemonstrationRow.id.in_(chunk)))}
        return [i for i in ids if i in found]

    def demonstrations(
        self, *, behavior: Filter = None, speech: Filter = None, movement: Filter = None,
        demonstrator: Filter = None, step: Filter = None, functioning: Filter = None,
        activity_state: Filter = None, usable: bool | None = None, activity: Filter = None,
        labeled: bool | None = None,
    ) -> list[Demonstration]:
        """The demonstrations matching every given filter, in import order.

        Parameters
        ----------
        behavior, speech, movement, demonstrator, step, functioning, activity_state, activity
            A value (a string, or a state or label member), or a list of values
            of which any matches. ``None`` does not filter.
        usable
            Only usable (``True``) or only unusable (``False``) demonstrations.
        labeled
            Only those with both labels set (``True``) or not (``False``).

        Raises
        ------
        ValueError
            For a state or label that does not exist.
        """
        where = demonstration_filters(
            behavior=behavior, speech=speech, movement=movement, demonstrator=demonstrator, step=step,
            functioning=functioning, activity_state=activity_state, usable=usable, activity=activity,
            labeled=labeled,
        )
        with self._transaction("query") as s:
            return load_demonstrations(s, where, self.location)

    def export(self) -> list[Demonstration]:
        """Every demonstration, in import order: importing these elsewhere gives the same records."""
        return self.demonstrations()

    def get(self, id: str) -> Demonstration:
        """The demonstration with this id; a RepositoryError naming the id if there is none."""
        with self._transaction("query") as s:
            found = load_demonstrations(s, [DemonstrationRow.id == id], self.location)
        if not found:
            raise no_such_demonstration(self.location, id)
        return found[0]

    def count(self, **filters: Any) -> int:
        """How many demonstrations match the filters of :meth:`demonstrations`."""
        where = demonstration_filters(**filters)
        with self._transaction("count") as s:
            return s.scalar(select(func.count()).select_from(DemonstrationRow).where(*where))

    def set_labels(self, labels: Mapping[str, tuple[SpeechLabel | str | None, MovementLabel | str | None]]) -> int:
        """Set the ``(speech, movement)`` labels of demonstrations by id, all in one transaction.

        ``None`` clears a label. Returns how many demonstrations were updated.

        Raises
        ------
        DemonstrationError
            For a label that does not exist, naming the id and field.
        RepositoryError
            If an id is not in the repository; nothing is changed then.
        """
        rows = []
        for id, pair in labels.items():
            def fail(message: str, field: str, id: str = id) -> DemonstrationError:
                return DemonstrationError(message, file=self.location, record=id, field=field)
            try:
                speech, movement = pair
            except (TypeError, ValueError):
                raise fail(f"expected a (speech, movement) pair, got {pair!r}", "labels") from None
            rows.append({
                "b_id": id,
                "speech_label": None if speech is None else vocabulary_value(SpeechLabel, speech, "labels.speech", fail),
                "movement_label": None if movement is None else vocabulary_value(MovementLabel, movement,
                                                                      "labels.movement", fail),
            })
        if not rows:
            return 0
        with self._transaction("labeling") as s:
            for chunk in chunked(labels):
                found = set(s.scalars(select(DemonstrationRow.id).where(DemonstrationRow.id.in_(chunk))))
                missing = [i for i in chunk if i not in found]
                if missing:
                    raise no_such_demonstration(self.location, missing[0])
            table = DemonstrationRow.__table__
            s.connection().execute(
                update(table).where(table.c.id == bindparam("b_id")).values(
                    speech_label=bindparam("speech_label"), movement_label=bindparam("movement_label")),
                rows,
            )
        return len(rows)

    def labeled_behaviors(self, activity: str | None = None, usable_only: bool = True) -> dict[LabeledBehavior, int]:
        """How many demonstrations carry each ``(behavior, speech, movement)``; unlabeled ones are left out."""
        t = DemonstrationRow
        query = (select(t.behavior, t.speech_label, t.movement_label, func.count())
                 .where(t.speech_label.is_not(None), t.movement_label.is_not(None))
                 .group_by(t.behavior, t.speech_label, t.movement_label)
                 .order_by(t.behavior, t.speech_label, t.movement_label))
        if activity is not None:
            query = query.where(t.activity == activity)
        if usable_only:
            query = query.where(t.usable.is_(True))
        with self._transaction("query") as s:
            return {(b, SpeechLabel(sp), MovementLabel(mv)): n for b, sp, mv, n in s.execute(query)}

    def demonstrators(self) -> list[str]:
        """The demonstrators who have demonstrations in the repository, sorted."""
        return self._distinct(DemonstrationRow.demonstrator)

    def behaviors(self) -> list[str]:
        """The behaviors that have demonstrations in the repository, sorted."""
        return self._distinct(DemonstrationRow.behavior)

    def _distinct(self, column: Any) -> list[str]:
        with self._transaction("query") as s:
            return list(s.scalars(select(column).distinct().order_by(column)))

    def imports(self) -> list[ImportInfo]:
        """Every import batch, oldest first."""
        with self._transaction("query") as s:
            return [ImportInfo(b.id, b.source, _utc(b.created), b.count)
                    for b in s.scalars(select(ImportBatch).order_by(ImportBatch.id))]

    # -- models and settings ---------------------------------------------------------
    def add_model(
        self, name: str, kind: str, uri: str | Path, params: Any = None, metrics: Any = None, *,
        trained_on: Iterable[int] | None = None,
    ) -> int:
        """Record a trained model's metadata; return its id.

        Parameters
        ----------
        name, kind
            A name and what the model is, e.g. ``"cart"`` or ``"learning_curves"``.
        uri
            Path or URI of the saved artifact.
        params, metrics
            JSON values (dicts, lists, numbers, strings, booleans, ``None``).
        trained_on
            Ids of the import batches it was trained on; ``None`` means every
            batch in the repository now.

        Raises
        ------
        ValueError
            For an empty name, kind or uri, values that are not JSON, or an
            import batch that does not exist.
        """
        for arg, value in (("name", name), ("kind", kind), ("uri", str(uri))):
            if not isinstance(value, str) or not value:
                raise ValueError(f"model {arg} must be a non-empty string, got {value!r}")
        params, metrics = _json(params, "params"), _json(metrics, "metrics")
        with self._transaction("saving the model") as s:
            batches = set(s.scalars(select(ImportBatch.id)))
            wanted = sorted(batches) if trained_on is None else sorted(set(trained_on))
            unknown = [b for b in wanted if b not in batches]
            if unknown:
                raise UsageError(f"no import batch {unknown[0]} in {self.location}")
            model = ModelRow(name=name, kind=kind, created=_now(), uri=str(uri), params=params, metrics=metrics)
            s.add(model)
            s.flush()
            s.add_all(ModelImport(model_id=model.id, import_id=b) for b in wanted)
            return model.id

    def models(self, kind: str | None = None) -> list[ModelInfo]:
        """Stored models (of one ``kind``, if given), oldest first; an older row of a wrong kind
        as the kind it is (:data:`LEGACY_MODEL_KINDS`)."""
        with self._transaction("query") as s:
            models = s.scalars(select(ModelRow).order_by(ModelRow.id)).all()
            trained: dict[int, list[int]] = {}
            for m_id, b_id in s.execute(select(ModelImport.model_id, ModelImport.import_id)
                                        .order_by(ModelImport.model_id, ModelImport.import_id)):
                trained.setdefault(m_id, []).append(b_id)
            infos = [ModelInfo(m.id, m.name, LEGACY_MODEL_KINDS.get((m.name, m.kind), m.kind), _utc(m.created), m.uri,
                               m.params, m.metrics, tuple(trained.get(m.id, ()))) for m in models]
        return [m for m in infos if kind is None or m.kind == kind]

    def get_setting(self, key: str, default: Any = None) -> Any:
        """The JSON value stored under ``key``, or ``default``."""
        with self._transaction("query") as s:
            setting = s.get(Setting, key)
            return default if setting is None else setting.value

    def set_setting(self, key: str, value: Any) -> None:
        """Store a JSON value (e.g. movement thresholds) under ``key``, replacing any old one."""
        if not isinstance(key, str) or not key:
            raise ValueError(f"setting key must be a non-empty string, got {key!r}")
        value = _json(value, f"setting {key!r}")
        with self._transaction("saving the setting") as s:
            s.merge(Setting(key=key, value=value))

    def settings(self) -> dict[str, Any]:
        """Every setting as a dict."""
        with self._transaction("query") as s:
            return {x.key: x.value for x in s.scalars(select(Setting).order_by(Setting.key))}

    # -- lifetime ---------------------------------------------------------------------
    def close(self) -> None:
        """Release the database connections; the repository cannot be used afterwards."""
        if self._engine is not None:
            self._engine.dispose()
            self._engine = None

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._engine is None

    def __enter__(self) -> Repository:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Repository({self.location!r})"


def _json(value: Any, what: str) -> Any:
    """``value`` as it will come back from the database; ValueError if it is not JSON."""
    try:
        return json.loads(json.dumps(value, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} must be a JSON value (no NaN or infinity): {exc}") from None


def _now() -> datetime:
    return datetime.now(timezone.utc)


def _utc(moment: datetime) -> datetime:
    # SQLite keeps no time zone; every time is written in UTC.
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=timezone.utc)
