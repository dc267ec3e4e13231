"""The behavior repository: demonstrations with their labels, trained models and settings.

SQLAlchemy 2 on SQLite by default, any database by URL. Each demonstration is
stored as rows (scalars, utterances, one row per joint frame), so it can be
queried in SQL as well as through :class:`Repository`.
"""

from .models import SCHEMA_VERSION
from .store import ImportInfo, LabeledBehavior, ModelInfo, Repository

__all__ = ["SCHEMA_VERSION", "ImportInfo", "LabeledBehavior", "ModelInfo", "Repository"]
