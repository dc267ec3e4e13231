"""Words in the messages the user reads."""

from __future__ import annotations


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 utterance"``, ``"2 utterances"``: ``n`` and ``word``, plural unless ``n`` is 1.

    ``many`` is the plural when it is not ``word + "s"`` (``plural(n, "body", "bodies")``).
    """
    return f"{n} {word if n == 1 else (many or word + 's')}"
