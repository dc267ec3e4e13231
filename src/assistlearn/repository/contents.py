"""How many rows each table of a repository holds: what a command that would replace the
whole file (``study --out``, :mod:`assistlearn.experiments.replacing`) checks it for."""

from __future__ import annotations

from sqlalchemy import func, select

from . import site  # noqa: F401  (the web app's tables are the repository's too)
from .models import Base
from .store import Repository


def row_counts(repo: Repository) -> dict[str, int]:
    """Rows of every table of the repository's schema, by table name (in one transaction)."""
    with repo._transaction("query") as s:
        return {table.name: s.scalar(select(func.count()).select_from(table)) or 0
                for table in Base.metadata.sorted_tables}
