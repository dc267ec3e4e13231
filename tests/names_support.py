"""Names and ids for the tests: the characters one may hold (for Hypothesis), and the hostile ones
a file or a form may slip into it (``_text.name_problem`` refuses those)."""

from __future__ import annotations

from hypothesis import strategies as st

NOT_PRINTABLE = ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp", "Zs")
"""The Unicode categories ``str.isprintable`` refuses (all of ``Zs`` but the space)."""

name_characters = st.characters(codec="utf-8", exclude_categories=NOT_PRINTABLE, include_characters=" ")
"""Any character a name or an id may hold."""

BIDI = ["\u202a", "\u202b", "\u202c", "\u202d", "\u202e", "\u2066", "\u2067", "\u2068", "\u2069", "\u200e", "\u200f",
        "\u061c"]
"""Every bidirectional-text control: embeddings, overrides, isolates and marks."""

HOSTILE = {
    "\x00": "a control character", "\n": "a control character", "\r": "a control character",
    "\t": "a control character", "\x1b": "a control character", "\x07": "a control character",
    "\x7f": "a control character", "\x85": "a control character", "\x9b": "a control character",
    **{ch: "a bidirectional-text control" for ch in BIDI},
    "\u200b": "an invisible formatting character", "\u200d": "an invisible formatting character",
    "\ufeff": "an invisible formatting character", "\u00ad": "an invisible formatting character",
    "\u2028": "a line separator", "\u2029": "a paragraph separator", "\u00a0": "a space other than ' '",
    "\u3000": "a space other than ' '", "\ue000": "a private-use character",
}
"""Characters no name may hold, each with how the refusal calls it: C0 and C1 controls (NUL, a
newline, ESC, BEL, DEL, NEL, CSI), the bidirectional controls, invisible ones, separators."""


def hostile_names(base: str) -> list[tuple[str, str, int]]:
    """``base`` with each :data:`HOSTILE` character put in turn at its start, middle and end:
    (name, how the refusal calls the character, its position from 1)."""
    out = []
    for i, (ch, kind) in enumerate(HOSTILE.items()):
        at = (0, len(base) // 2, len(base))[i % 3]
        out.append((base[:at] + ch + base[at:], kind, at + 1))
    return out
