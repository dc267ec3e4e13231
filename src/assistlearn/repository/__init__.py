"""The behavior repository: demonstrations with their labels, trained models, settings and users' policies.

SQLAlchemy 2 on SQLite by default, any database by URL. Each demonstration is
stored as rows (scalars, utterances, one row per joint frame), so it can be
queried in SQL as well as through :class:`Repository`; a user's learned policy
is stored whole (:mod:`.policies`).
"""

from . import site  # noqa: F401  (registers the web app's tables on the same Base)
from .models import SCHEMA_VERSION
from .policies import PolicyInfo, load_policy, save_policy
from .records import ImportInfo, ModelInfo
from .store import LabeledBehavior, Repository

__all__ = ["SCHEMA_VERSION", "ImportInfo", "LabeledBehavior", "ModelInfo", "PolicyInfo", "Repository", "load_policy",
           "save_policy"]
