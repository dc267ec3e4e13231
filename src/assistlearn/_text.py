"""Words in the messages the user reads."""

from __future__ import annotations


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
