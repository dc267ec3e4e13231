"""Figures of the LfD stage: the tree (the paper's Figure 7) and per-behavior rates (Table 3).

Each function reads a fitted policy or a CV record, writes one PNG and returns its
path. They draw on a bare :class:`matplotlib.figure.Figure` rendered by Agg, never on
pyplot's global state, so they work headless and in threads.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from sklearn.tree import plot_tree
from sklearn.utils.validation import check_is_fitted

from .._files import save_figure
from .cart import CARTPolicy
from .evaluation import CVReport


def plot_tree_figure(
    policy: CARTPolicy,
    path: str | Path,
    *,
    class_names: Mapping[str, str] | None = None,
    fontsize: int = 9,
    dpi: int = 150,
) -> Path:
    """Draw the fitted tree as in the paper's Figure 7 and write it as a PNG.

    Split nodes show their test in words (``step is not ask_sugar``; the left arrow is
    the test being true) and their Gini impurity; nodes are filled with the color of
    their majority behavior, shaded by purity.

    Parameters
    ----------
    policy
        A fitted :class:`CARTPolicy`.
    path
        Where to write the PNG (parent folders are created).
    class_names
        Optional display name per behavior id (e.g. ``{b.id: b.name for b in activity.behaviors}``).
    fontsize, dpi
        Text size in points and resolution. The canvas grows with the number of leaves
        and the depth so the text never has to shrink below ``fontsize``.
    """
    check_is_fitted(policy)
    tree = policy.estimator_
    n_leaves, depth = tree.get_n_leaves(), tree.get_depth()
    # About 1.8 in per leaf and 1.4 in per level hold a 4-line node box at 9 pt.
    scale = fontsize / 9.0
    fig = Figure(figsize=(max(8.0, 1.8 * n_leaves * scale), max(4.0, 1.4 * (depth + 1) * scale)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    names = [str(c) for c in policy.classes_]
    if class_names is not None:
        names = [class_names.get(c, c) for c in names]
    boxes = plot_tree(
        tree,
        feature_names=list(policy.feature_names_),
        class_names=names,
        filled=True,
        impurity=True,
        rounded=True,
        precision=3,
        ax=ax,
        fontsize=fontsize,
    )
    for box in boxes:
        box.set_text(policy.readable_splits(box.get_text()))
    ax.set_axis_off()
    # plot_tree's "value" lists counts without saying of what; name the order once.
    fig.text(
        0.01, 0.005, "value = demonstrations per behavior: " + ", ".join(names), fontsize=fontsize, va="bottom"
    )
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return save_figure(fig, path, dpi=dpi)


def plot_per_behavior_rates(
    report: CVReport | Mapping[str, Any],
    path: str | Path,
    paper: Mapping[str, Mapping[str, float]] | None = None,
    *,
    names: Mapping[str, str] | None = None,
    dpi: int = 150,
) -> Path:
    """Bar charts of TPR and FPR per behavior, ours beside the paper's Table 3 when given.

    Parameters
    ----------
    report
        A :class:`CVReport` or its :meth:`CVReport.to_dict` record (e.g. read back from JSON).
    path
        Where to write the PNG.
    paper
        ``{behavior id: {"tpr": ..., "fpr": ...}}``, e.g.
        :data:`assistlearn.lfd.evaluation.PAPER_TABLE_3`; behaviors it lacks get no paper bar.
    names
        Optional display name per behavior id.
    """
    record = report.to_dict() if isinstance(report, CVReport) else report
    rates = record["per_behavior"]
    behaviors = list(rates)
    x = np.arange(len(behaviors))
    width = 0.4 if paper is not None else 0.7
    fig = Figure(figsize=(max(7.0, 0.9 * len(behaviors) + 2.0), 6.5))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, key, title in zip(axes, ("tpr", "fpr"), ("True-positive rate (Eq 13)", "False-positive rate (Eq 15)")):
        ours = [rates[b][key] for b in behaviors]
        offset = -width / 2 if paper is not None else 0.0
        bars = ax.bar(x + offset, _nan(ours), width, label=f"ours (accuracy {_percent(record.get('accuracy'))})", color="tab:blue")
        # Labels tell a 0% bar from a missing one.
        ax.bar_label(bars, [_percent(v, 0) for v in ours], fontsize=6, padding=1)
        if paper is not None:
            theirs = [paper.get(b, {}).get(key) for b in behaviors]
            bars = ax.bar(x + width / 2, _nan(theirs), width, label="paper (Table 3)", color="tab:orange")
            ax.bar_label(bars, [_percent(v, 0) for v in theirs], fontsize=6, padding=1)
        ax.set_ylim(0.0, 1.3)
        ax.set_yticks(np.linspace(0.0, 1.0, 6))
        ax.set_ylabel(key.upper())
        ax.set_title(title, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(loc="upper center", ncol=2, fontsize=8, frameon=False)
    labels = [names.get(b, b) if names else b for b in behaviors]
    axes[1].set_xticks(x, labels, rotation=35, ha="right", fontsize=8)
    fig.suptitle(f"Per-behavior rates, {record.get('n_splits', '?')}-fold cross-validation", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)


def _nan(values: list[float | None]) -> np.ndarray:
    # Undefined rates (no support) are drawn as missing bars, not as zeros.
    return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)


def _percent(value: float | None, decimals: int = 1) -> str:
    if value is None or np.isnan(value):
        return "n/a"
    return f"{100 * value:.{decimals}f}%"
