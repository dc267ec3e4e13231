"""Whether ``study --out D`` may replace ``D/behaviors.db``: only a repository a study made there.

A study builds a fresh repository among its staged outputs and moves it over the one in the
folder. That is right for the repository an earlier study made, and would lose whatever else
was stored in it since: residents' policies and turns (``assist --out D``), demonstrations of
other imports (``ingest session ... --db D/behaviors.db``, ``repo import``), other models, the
web app's accounts and reviews. A study's own repository holds, besides the movement cut
points, only the import batches the study made there, only the models a study records (its
CART, :data:`~.study_files.CART`, and its learning curves, :data:`~.study_files.CURVES`), and nothing in any other table.

Which batches the study made, the repository itself says: the study names them in the setting
:data:`STUDY_IMPORTS` (:func:`mark_own`) of the repository it builds, never in one it is given
(``--db``), where its CART is trained on, and so records, the user's own imports. A repository
an older version's study built has no such setting; its study's batches are then those its first
model, the study's CART, was trained on, if the folder's ``results.json`` says its study learned
from no other repository (a study given ``--db D/behaviors.db`` wrote no such results in ``D``).
"""

from __future__ import annotations

import json
from pathlib import Path, PurePosixPath

from .._files import read_text
from .._outputs import RESULTS
from .._text import plural
from ..errors import RepositoryError, UsageError
from ..labeling import THRESHOLDS_SETTING
from ..repository import ModelInfo, Repository
from ..repository.contents import row_counts
from ..repository.models import DemonstrationRow, ImportBatch, JointFrame, Meta, ModelImport, ModelRow, PolicyRow, \
    Setting, UtteranceRow
from ..repository.policies import stored_policies
from .study_files import CART, CURVES

STUDY_IMPORTS = "study_imports"
"""The setting of a repository a study built: the ids of the import batches the study made there."""
STUDY_MODELS = {("cart", CART), ("learning_curves", CURVES)}
"""The models a study records: (kind, file within its output folder)."""
STUDY_TABLES = frozenset(row.__tablename__ for row in (Meta, ImportBatch, DemonstrationRow, UtteranceRow, JointFrame,
                                                        ModelRow, ModelImport, Setting))
"""The tables a study writes; what it writes in them is told apart by :func:`foreign_contents`."""


def check_replaceable(path: str | Path) -> None:
    """Refuse to replace the repository ``path`` unless it is missing or a study's own.

    Raises
    ------
    UsageError
        Naming ``path`` and what it holds that no study wrote (or why it cannot be read),
        and what to do instead.
    """
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return
    instead = "give another --out"
    try:
        with Repository(path, create=False) as repo:
            found = foreign_contents(repo, path.parent)
    except RepositoryError as exc:
        raise UsageError(f"{exc.message}; a study would replace it: {instead}", file=path) from None
    if found:
        raise UsageError(f"holds what no study wrote ({'; '.join(found)}), which a study would replace: {instead}, "
                         f"or learn from it with --db {path}", file=path)


def mark_own(repo: Repository) -> None:
    """Name every import batch of ``repo``, the repository a study has just built, as the study's own."""
    repo.set_setting(STUDY_IMPORTS, [batch.id for batch in repo.imports()])


def foreign_contents(repo: Repository, folder: Path) -> list[str]:
    """What ``repo``, the repository of the output folder ``folder``, holds that no study wrote there,
    in words; empty for a study's own repository."""
    found = []
    if policies := stored_policies(repo):
        found.append(f"residents' policies: {_some([f'{p.user} ({p.activity})' for p in policies])}")
    found += [f"{plural(n, 'row')} in table {table!r}" for table, n in row_counts(repo).items()
              if n and table not in STUDY_TABLES and table != PolicyRow.__tablename__]
    models, settings = repo.models(), repo.settings()
    marked = _mark(settings.get(STUDY_IMPORTS))
    own = marked if marked is not None else _older_study_imports(models, folder)
    if others := [b for b in repo.imports() if b.id not in own]:
        found.append(f"demonstrations imported from {_some([b.source or f'import {b.id}' for b in others])}")
    found += [f"the model {m.name!r} ({m.uri})" for m in models if not _study_model(m)]
    found += [f"the setting {key!r}" for key in settings
              if key != THRESHOLDS_SETTING and not (key == STUDY_IMPORTS and marked is not None)]
    return found


def _mark(value: object) -> set[int] | None:
    """The batches a :data:`STUDY_IMPORTS` setting names; ``None`` if there is none, or not one a study wrote."""
    if isinstance(value, list) and all(isinstance(b, int) and not isinstance(b, bool) for b in value):
        return set(value)
    return None


def _older_study_imports(models: list[ModelInfo], folder: Path) -> set[int]:
    """The batches an older version's study made in the repository of ``folder`` (it named none):
    those its first model, the study's CART, was trained on, if the study whose results are in
    ``folder`` built the repository (gave no ``--db``); otherwise none."""
    first = models[0] if models else None
    if first is None or first.kind != "cart" or not _study_model(first):
        return set()
    try:
        results = json.loads(read_text(folder / RESULTS, error=UsageError))
    except (UsageError, ValueError):  # none, or not JSON
        return set()
    config = results.get("config") if isinstance(results, dict) else None
    return set(first.trained_on) if isinstance(config, dict) and config.get("database", "") is None else set()


def _study_model(model: ModelInfo) -> bool:
    """Whether a model row is one a study records: its kind, and its file where the study puts it."""
    parts = PurePosixPath(Path(model.uri).as_posix()).parts
    return any(model.kind == kind and parts[-len(PurePosixPath(file).parts):] == PurePosixPath(file).parts
               for kind, file in STUDY_MODELS)


def _some(names: list[str], shown: int = 3) -> str:
    """The first few of ``names``, and how many more."""
    more = f" and {len(names) - shown} more" if len(names) > shown else ""
    return ", ".join(names[:shown]) + more
