"""The typed records the repository returns about its imports and its trained models."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Any


@dataclass(frozen=True)
class ImportInfo:
    """One import batch: ``count`` records from ``source`` at ``created`` (UTC)."""

    id: int
    source: str | None
    created: datetime
    count: int


LEGACY_MODEL_KINDS: dict[tuple[str, str], str] = {("q_policies", "q_policy"): "learning_curves"}
"""``(name, stored kind) -> kind`` of rows that older versions recorded under a wrong kind: the
study's learning curves (``curves.json``) were ``q_policies`` of kind ``q_policy``, though no
policy is in that file. :meth:`Repository.models` reads them as the kind they are; the rows
themselves are left as they were written."""


@dataclass(frozen=True)
class ModelInfo:
    """Metadata of a trained model stored with :meth:`Repository.add_model`."""

    id: int
    name: str
    kind: str
    """What the artifact is, e.g. ``"cart"`` or ``"learning_curves"`` (see :data:`LEGACY_MODEL_KINDS`)."""
    created: datetime
    uri: str
    """Path or URI of the artifact (JSON, ``.npz`` or skops; never pickle)."""
    params: Any
    metrics: Any
    trained_on: tuple[int, ...]
    """Ids of the import batches the model was trained on."""
