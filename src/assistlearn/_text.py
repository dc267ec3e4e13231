"""Words in the messages the user reads."""

from __future__ import annotations

import re
import textwrap
import unicodedata
from collections.abc import Iterable
from typing import Any


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 utterance"``, ``"2 utterances"``: ``n`` and ``word``, plural unless ``n`` is 1.

    ``many`` is the plural when it is not ``word + "s"`` (``plural(n, "body", "bodies")``).
    """
    return f"{n} {word if n == 1 else (many or word + 's')}"


def printable(text: str, keep: str = "") -> str:
    """``text`` safe for a terminal: control characters (an ANSI escape, a carriage return) and
    lone surrogates written as their escapes (``\\x1b``), the characters in ``keep`` and
    everything else as it is."""
    return "".join(
        ch if ch.isprintable() or ch in keep else ch.encode("unicode_escape", "backslashreplace").decode("ascii")
        for ch in text
    )


BIDI_CONTROLS = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
"""The characters that reorder the text around them (embeddings, overrides, isolates, marks): a
name holding U+202E (right-to-left override) is shown with the rest of it reversed."""

_KINDS = {"Cc": "a control character", "Cf": "an invisible formatting character", "Cs": "a lone surrogate",
          "Co": "a private-use character", "Cn": "an unassigned character", "Zl": "a line separator",
          "Zp": "a paragraph separator", "Zs": "a space other than ' '"}


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot be a name or an id read from a user's file or form, or ``None`` if it can.

    The one rule for every name and id that assistlearn prints, stores in its repository (SQLite or
    PostgreSQL, which cannot store a NUL) or puts in a path (a user's, an activity's, a step's, a
    demonstration's, an account's, a robot's): each character printable as it is, as :func:`printable`
    leaves it. So no control character (NUL, a newline, an escape), no bidirectional control
    (:data:`BIDI_CONTROLS`) or other invisible character, no separator but the space; a name then
    reads on a terminal, a page or a log as what it is.
    """
    for i, ch in enumerate(name):
        if not ch.isprintable():
            kind = "a bidirectional-text control" if ch in BIDI_CONTROLS else _KINDS[unicodedata.category(ch)]
            return f"{excerpt(name)}: character {i + 1} is {kind} (U+{ord(ch):04X}), which no name or id may hold"
    return None


class _Wrapper(textwrap.TextWrapper):
    # Breaks at whitespace, except between a number and the word after it: "2 rad/s",
    # "5.3 s", "162 frames" stay on one line.
    wordsep_simple_re = re.compile(r"((?<!\d)\s+|\s+(?![\sA-Za-z]))")


def hanging(text: str, width: int, indent: int, first: str = "") -> str:
    """``first + text`` wrapped at ``width`` columns, the lines after the first indented
    ``indent`` spaces (under a number, or under the text after a tag ``first``, which never
    stands alone on its line). A word is never split (an id or a path longer than a line
    overflows it whole), nor a number from its unit."""
    return _Wrapper(width, initial_indent=first, subsequent_indent=" " * indent, break_long_words=False,
                    break_on_hyphens=False).fill(text)


def excerpt(value: Any, width: int = 40) -> str:
    """``repr(value)`` cut to ``width`` characters: a bad value may be anything, of any size."""
    shown = repr(value) if not isinstance(value, str) or len(value) <= width * 4 else repr(value[: width * 4])
    return shown if len(shown) <= width else shown[: width - 3] + "..."


def listing(items: Iterable[str], most: int) -> str:
    """``items`` joined by commas for an error line: the first ``most``, then how many more."""
    items = list(items)
    more = f", ... ({len(items) - most} more)" if len(items) > most else ""
    return ", ".join(items[:most]) + more


def percent(share: float) -> str:
    """``share`` as a percentage, whole when it is one (``90%``), else to three digits (``99.9%``,
    ``1e-07%``): two compliances a table tells apart never read alike."""
    p = share * 100
    return f"{round(p)}%" if abs(p - round(p)) < 1e-9 else f"{p:.3g}%"
