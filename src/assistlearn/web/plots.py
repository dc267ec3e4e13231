"""A resident's sessions as a picture: return, turns and undesirable states per session.

Figures read records only (:class:`~assistlearn.web.residents.SessionSummary`), as the
study's figures do; a bare matplotlib ``Figure`` on the Agg canvas, no pyplot state, so
requests served at once never share a figure.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PANELS = (("total_reward", "return"), ("n_turns", "turns"), ("undesirable", "undesirable states"))
"""Field of a session summary, and the panel's title."""


def history_png(sessions: Sequence[Any], name: str) -> bytes:
    """The three panels of :data:`PANELS` over the sessions in order, as PNG bytes."""
    figure = Figure(figsize=(9, 2.8), dpi=90)
    FigureCanvasAgg(figure)
    x = list(range(1, len(sessions) + 1))
    for i, (field, title) in enumerate(PANELS):
        ax = figure.add_subplot(1, len(PANELS), i + 1)
        ax.plot(x, [getattr(s, field) for s in sessions], marker="o", color="#3a6fc4")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("session")
        if x:
            ax.set_xticks(x if len(x) <= 12 else x[:: max(1, len(x) // 10)])
        ax.grid(alpha=0.3)
    figure.suptitle(f"{name}: {len(sessions)} session{'s' if len(sessions) != 1 else ''}", fontsize=11)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()
