"""Printing tables: one helper for every command that prints one, in ``--format table|json|csv``."""

from __future__ import annotations

import json
from typing import Sequence

import typer

from .._tables import Column, Shown, Table, tables_csv
from ..errors import UsageError
from ._common import console, err

FORMATS = ("table", "json", "csv")


def _check_format(value: str) -> str:
    if value not in FORMATS:
        raise typer.BadParameter(f"{value!r} is not one of {', '.join(FORMATS)}")
    return value


def format_option():
    """``--format table|json|csv``: how the command's tables are printed (the rest of what it says
    goes to stderr with json and csv, so stdout is only the data)."""
    return typer.Option("table", "--format", callback=_check_format,
                        help="How to print the tables: table (aligned text with a legend, for a terminal), "
                        "json or csv (raw values on stdout, everything else on stderr).")


def say(fmt: str):
    """Where a command's other lines go: the console with ``table``, stderr with json or csv."""
    return console if fmt == "table" else err


def print_tables(tables: Sequence[Table], fmt: str = "table") -> None:
    """``tables`` on stdout in ``fmt``: aligned text within the terminal's width (at least 80
    columns' worth of layout, never wrapped), a JSON list of tables, or one CSV."""
    if fmt == "json":
        typer.echo(json.dumps([t.to_dict() for t in tables], indent=2, ensure_ascii=False))
    elif fmt == "csv":
        typer.echo(tables_csv(tables), nl=False)
    elif fmt == "table":
        for i, t in enumerate(tables):
            if i:
                console.print()
            console.print(t.to_text(console.width), highlight=False, soft_wrap=True, crop=False)
    else:
        raise UsageError(f"unknown format {fmt!r} (choose from {', '.join(FORMATS)})")


_CODES = {"assertive": "A", "suggestive": "S", "other": "O", "high": "H", "medium": "M", "low": "L"}
DEMONSTRATION_COLUMNS = (
    Column("id", "id", "what `replay` and `repo` commands take", left=True),
    Column("demonstrator", "by", left=True),
    Column("behavior", "behavior", left=True),
    Column("step", "step", left=True),
    Column("functioning", "functioning", left=True),
    Column("activity_state", "activity", left=True),
    Column("speech_label", "sp.", "speech label (A assertive, S suggestive, O other)", left=True),
    Column("movement_label", "mv.", "movement label (H high, M medium, L low)", left=True),
    Column("usable", "ok", "usable (if not, and no text, why in brackets)", left=True),
    Column("unusable_reason", "why not", left=True),
    Column("text", "text", left=True, wrap=True),
)
_SHOWN = ("id", "demonstrator", "step", "speech_label", "movement_label", "usable", "text")
"""The columns of the text table, one per behavior (the others are in JSON and CSV)."""


def demonstration_tables(demos, by_behavior: bool) -> list[Table]:
    """Demonstrations as one table per behavior with the columns a terminal has room for
    (``by_behavior``), or as one table of every field."""

    def row(d) -> tuple:
        labels = [Shown(x.value, _CODES.get(x.value, x.value)) if x else None for x in (d.speech_label, d.movement_label)]
        return (d.id, d.demonstrator, d.behavior, d.step, d.functioning.value, d.activity_state.value, *labels,
                Shown(d.usable, "yes" if d.usable else "no"), d.unusable_reason,
                Shown(d.text, d.text if d.usable or d.text else f"({d.unusable_reason})"))

    if not by_behavior:
        return [Table("demonstrations", DEMONSTRATION_COLUMNS, tuple(row(d) for d in demos))]
    keep = [i for i, c in enumerate(DEMONSTRATION_COLUMNS) if c.key in _SHOWN]
    columns = tuple(DEMONSTRATION_COLUMNS[i] for i in keep)
    tables = []
    behaviors = list(dict.fromkeys(d.behavior for d in demos))
    for k, behavior in enumerate(behaviors):
        rows = tuple(tuple(r[i] for i in keep) for r in (row(d) for d in demos if d.behavior == behavior))
        tables.append(Table(f"{behavior}: {len(rows)}", columns, rows, quiet=k < len(behaviors) - 1))
    return tables
