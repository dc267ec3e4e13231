"""Whether ``study --out D`` may replace ``D/behaviors.db``: only a repository a study made there.

A study builds a fresh repository among its staged outputs and moves it over the one in the
folder. That is right for the repository an earlier study made, and would lose whatever else
was stored in it since: residents' policies and turns (``assist --out D``), demonstrations of
other imports (``ingest session ... --db D/behaviors.db``, ``repo import``), other models, the
web app's accounts and reviews. A study's own repository holds, besides the movement cut
points, only import batches a study's CART was trained on, only the models a study records
(its CART, :data:`CART`, and its learning curves, :data:`CURVES`), and nothing in any other table.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath

from .._text import plural
from ..errors import RepositoryError, UsageError
from ..labeling import THRESHOLDS_SETTING
from ..repository import ModelInfo, Repository
from ..repository.contents import row_counts
from ..repository.models import DemonstrationRow, ImportBatch, JointFrame, Meta, ModelImport, ModelRow, PolicyRow, \
    Setting, UtteranceRow
from ..repository.policies import stored_policies

REPOSITORY = "behaviors.db"
"""The study's repository in its output folder (unless ``--db`` names another)."""
CART = "models/cart.skops"
"""The study's CART in its output folder, as its model row names it."""
CURVES = "curves.json"
"""The study's learning curves in its output folder, as its model row names them."""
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
            found = foreign_contents(repo)
    except RepositoryError as exc:
        raise UsageError(f"{exc.message}; a study would replace it: {instead}", file=path) from None
    if found:
        raise UsageError(f"holds what no study wrote ({'; '.join(found)}), which a study would replace: {instead}, "
                         f"or learn from it with --db {path}", file=path)


def foreign_contents(repo: Repository) -> list[str]:
    """What ``repo`` holds that no study wrote there, in words; empty for a study's own repository."""
    found = []
    if policies := stored_policies(repo):
        found.append(f"residents' policies: {_some([f'{p.user} ({p.activity})' for p in policies])}")
    found += [f"{plural(n, 'row')} in table {table!r}" for table, n in row_counts(repo).items()
              if n and table not in STUDY_TABLES and table != PolicyRow.__tablename__]
    models = repo.models()
    ours = [m for m in models if _study_model(m)]
    trained = {batch for m in ours if m.kind == "cart" for batch in m.trained_on}
    if others := [b for b in repo.imports() if b.id not in trained]:
        found.append(f"demonstrations imported from {_some([b.source or f'import {b.id}' for b in others])}")
    found += [f"the model {m.name!r} ({m.uri})" for m in models if m not in ours]
    found += [f"the setting {key!r}" for key in repo.settings() if key != THRESHOLDS_SETTING]
    return found


def _study_model(model: ModelInfo) -> bool:
    """Whether a model row is one a study records: its kind, and its file where the study puts it."""
    parts = PurePosixPath(Path(model.uri).as_posix()).parts
    return any(model.kind == kind and parts[-len(PurePosixPath(file).parts):] == PurePosixPath(file).parts
               for kind, file in STUDY_MODELS)


def _some(names: list[str], shown: int = 3) -> str:
    """The first few of ``names``, and how many more."""
    more = f" and {len(names) - shown} more" if len(names) > shown else ""
    return ", ".join(names[:shown]) + more
