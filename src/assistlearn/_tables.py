"""Tables as typed records: short headers, a legend, raw values, and their text, CSV, JSON and HTML.

Every table a command prints or a report shows is a :class:`Table`: one question
(its title), columns with a short header and a legend entry, and rows of raw values
(numbers stay numbers for ``--format json|csv``). The text form fits a terminal of a
given width: headers never wrap, ids are never cut; only a column marked ``cut`` (free
text such as an utterance) is shortened, with an ellipsis, to fit, one marked ``wrap``
wrapped at its words, and one marked ``fold`` (an id, which may be 255 characters long)
broken across lines, whole.
"""

from __future__ import annotations

import csv
import html
import io
import math
import textwrap
from dataclasses import dataclass
from typing import Any, Sequence

from rich.cells import cell_len, chop_cells, set_cell_size

from ._text import printable

MISSING = "-"
"""How a missing value (``None``) reads in a text, CSV or HTML table."""


@dataclass(frozen=True)
class Shown:
    """A cell whose text is not its value's plain formatting (``value`` goes to JSON and CSV)."""

    value: Any
    text: str


@dataclass(frozen=True)
class Column:
    """One column: its key (JSON, CSV), its short header (text, HTML), what it means, how it reads."""

    key: str
    """Name of the value in JSON and in the CSV header (snake_case, unique in the table)."""
    header: str
    """Short header of the text and HTML tables (unique in the table)."""
    legend: str = ""
    """What the header means (the legend line); empty when the header says it all."""
    fmt: str = "{}"
    """Format of a value in the text and HTML tables (``"{:.1f}"``, ``"{:.0%}"``)."""
    left: bool = False
    """Aligned to the left (names, ids, text) rather than to the right (numbers)."""
    cut: bool = False
    """May be shortened (with an ellipsis) to fit the width: free text only, never an id."""
    wrap: bool = False
    """May be wrapped onto more lines to fit the width: free text only."""
    fold: bool = False
    """May be broken across lines at any cell to fit the width, kept whole: ids (never cut, where two
    that differ only at their end would read the same)."""

    @property
    def narrows(self) -> bool:
        """Whether the column may be narrower than its widest cell (:attr:`cut`, :attr:`wrap`, :attr:`fold`)."""
        return self.cut or self.wrap or self.fold

    def lines(self, text: str, width: int) -> list[str]:
        """``text`` in lines of at most ``width`` cells, as the column narrows."""
        if self.wrap:
            return wrap(text, width) or [""]
        if self.fold and cell_len(text) > width:
            return chop_cells(text, width)
        return [cut(text, width)]

    def text(self, value: Any) -> str:
        if isinstance(value, Shown):
            return value.text
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return MISSING
        return self.fmt.format(value)


def _raw(value: Any) -> Any:
    return value.value if isinstance(value, Shown) else value


def pad(text: str, width: int, left: bool = True) -> str:
    """``text`` in ``width`` terminal cells, to the left or right (an emoji or a CJK character takes
    two cells: counting characters misaligned the columns and overran 80)."""
    space = " " * max(0, width - cell_len(text))
    return text + space if left else space + text


def cut(text: str, width: int) -> str:
    """``text`` in at most ``width`` cells, ending in an ellipsis if it was longer."""
    return text if cell_len(text) <= width else set_cell_size(text, width - 1) + "…"


def wrap(text: str, width: int) -> list[str]:
    """``text``'s words in lines of at most ``width`` cells (a longer word broken across lines)."""
    lines: list[str] = []
    line = ""
    for word in text.split():
        for piece in chop_cells(word, width) if cell_len(word) > width else [word]:
            if line and cell_len(line) + 1 + cell_len(piece) <= width:
                line += " " + piece
            else:
                if line:
                    lines.append(line)
                line = piece
    return [*lines, line] if line else lines


@dataclass(frozen=True)
class Table:
    """One question answered: a title, columns, rows of raw values and an optional note."""

    title: str
    columns: tuple[Column, ...]
    rows: tuple[tuple[Any, ...], ...]
    note: str = ""
    """A sentence under the legend (what the table leaves out, a bound)."""
    quiet: bool = False
    """Leave the legend out (it is the same as the table's before it)."""

    def __post_init__(self) -> None:
        for attr in ("key", "header"):
            names = [getattr(c, attr) for c in self.columns]
            if len(set(names)) != len(names):
                raise ValueError(f"table {self.title!r}: two columns with the same {attr} in {names}")
        for row in self.rows:
            if len(row) != len(self.columns):
                raise ValueError(f"table {self.title!r}: a row of {len(row)} cells for {len(self.columns)} columns")

    def texts(self) -> list[list[str]]:
        """Every row's cells as text (control characters from data as escapes)."""
        return [[printable(c.text(v)) for c, v in zip(self.columns, row)] for row in self.rows]

    def legend(self) -> str:
        """``header: meaning`` for the columns that need it, then the note."""
        if self.quiet:
            return ""
        entries = [f"{c.header}: {c.legend}" for c in self.columns if c.legend]
        return " ".join(x for x in ("; ".join(entries) + ("." if entries else ""), self.note) if x)

    def to_text(self, width: int = 80) -> str:
        """The title, aligned columns within ``width`` (two spaces apart, one if that is too wide;
        narrowing only ``cut``, ``wrap`` and ``fold`` columns), the legend."""
        cells = self.texts()
        widths = [max([cell_len(c.header), *(cell_len(r[i]) for r in cells)]) for i, c in enumerate(self.columns)]
        # A cut, wrap or fold column narrows to its header, or to 16 cells if that is wider.
        least = [min(w, max(cell_len(c.header), 16)) if c.narrows else w for c, w in zip(self.columns, widths)]
        gap = 2 if sum(least) + 2 * (len(widths) - 1) <= width else 1
        over = sum(widths) + gap * (len(widths) - 1) - width
        for i, c in enumerate(self.columns):
            if over > 0 and c.narrows:
                shrink = max(0, min(over, widths[i] - least[i]))
                widths[i] -= shrink
                over -= shrink
        lines = [self.title]
        for row in ([c.header for c in self.columns], *cells):
            parts = [c.lines(v, w) for c, w, v in zip(self.columns, widths, row)]
            for k in range(max(map(len, parts))):
                out = [pad(p[k] if k < len(p) else "", w, c.left) for c, w, p in zip(self.columns, widths, parts)]
                lines.append((" " * gap).join(out).rstrip())
        legend = self.legend()
        if legend:
            lines.append(textwrap.fill(legend, width))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """``title``, ``columns`` (key, header, legend), ``rows`` (key -> raw value) and ``note``."""
        return {
            "title": self.title,
            "columns": [{"key": c.key, "header": c.header, "legend": c.legend} for c in self.columns],
            "rows": [{c.key: _raw(v) for c, v in zip(self.columns, row)} for row in self.rows],
            "note": self.note,
        }

    def to_html(self) -> str:
        """A ``<table>`` with the title as its caption and the legend under it."""
        head = "".join(f"<th>{html.escape(c.header)}</th>" for c in self.columns)
        body = "".join(
            "<tr>" + "".join(f"<td class='{'l' if c.left else 'r'}'>{html.escape(v)}</td>" for c, v in zip(self.columns, row)) + "</tr>"
            for row in self.texts()
        )
        legend = self.legend()
        return (f"<table><caption>{html.escape(self.title)}</caption><thead><tr>{head}</tr></thead>"
                f"<tbody>{body}</tbody></table>" + (f"<p class='legend'>{html.escape(legend)}</p>" if legend else ""))


def tables_csv(tables: Sequence[Table]) -> str:
    """One CSV of raw values under the column keys; with several tables, a first column ``table``
    (the title) and the union of their keys (a key a table lacks is empty)."""
    keys = list(dict.fromkeys(c.key for t in tables for c in t.columns))
    many = len(tables) > 1
    buf = io.StringIO()
    writer = csv.DictWriter(buf, (["table"] if many else []) + keys, lineterminator="\n")
    writer.writeheader()
    for t in tables:
        for row in t.rows:
            values = {c.key: MISSING if _raw(v) is None else _raw(v) for c, v in zip(t.columns, row)}
            writer.writerow({"table": t.title, **values} if many else values)
    return buf.getvalue()
