"""Figures of the experiments, one function per figure; each reads records only.

Figure 8: cumulative reward per episode; Figure 9: steps per episode; both with
panels (a) LfD+RL and (b) RL-only at 100% compliance, (c) and (d) at 90%, one
line per user (mean over runs), the optimum dashed. Table 4 as a bar chart.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._files import save_figure
from .._text import percent
from .records import Curve, CurveKey, PersonalizationRecord

SHORTFALL_FLOOR = -3.0
"""The lowest shortfall shown (the figure says so when a curve goes below it)."""

METHOD_TITLES = {"lfd_rl": "LfD + RL", "rl_only": "RL only", "oracle_rl": "oracle + RL"}


def _save(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    FigureCanvasAgg(fig)
    return save_figure(fig, path, dpi=dpi)


def _title(fig: Figure, text: str) -> None:
    """A title wrapped to the figure's width (a long one would run off both sides)."""
    fig.suptitle(textwrap.fill(text, int(11 * fig.get_figwidth())), fontsize=11)


Curves = Mapping[CurveKey, Curve]


def _panels(records: Sequence[PersonalizationRecord], curves: Curves, metric: str, ylabel: str, path, log_y: bool,
            methods: Sequence[str] | None = None, learner: str | None = None) -> Path:
    methods = list(methods or dict.fromkeys(r.method for r in records))
    compliances = sorted({r.compliance for r in records}, reverse=True)
    users = list(dict.fromkeys(r.user for r in records))
    fig = Figure(figsize=(5.2 * len(methods), 3.6 * len(compliances)), layout="constrained")
    # Each panel its own scale: RL-only's first episodes (hundreds of turns) would flatten LfD+RL's.
    axes = fig.subplots(len(compliances), len(methods), squeeze=False)
    letters = iter("abcdefghijklmnop")
    for i, c in enumerate(compliances):
        for j, m in enumerate(methods):
            ax = axes[i, j]
            rec = [r for r in records if r.method == m and r.compliance == c]
            optima = {r.user: r.optimal_return for r in rec}
            for u in users:
                y = np.asarray(getattr(curves[CurveKey(m, c, u)], metric))
                line, = ax.plot(np.arange(1, len(y) + 1), y, lw=1.0, label=u)
                if metric == "returns" and len(set(optima.values())) > 1 and u in optima:  # each user's own optimum
                    ax.axhline(optima[u], color=line.get_color(), ls="--", lw=0.8)
            if metric == "returns" and len(set(optima.values())) == 1:
                ax.axhline(next(iter(optima.values())), color="k", ls="--", lw=1, label="optimum")
            for r in rec:
                if r.convergence_episode is not None:
                    ax.axvline(r.convergence_episode + 1, color="0.6", lw=0.6, ls=":")
            ax.set_xscale("log")
            if log_y:
                ax.set_yscale("log")
            ax.set_title(f"({next(letters)}) {METHOD_TITLES.get(m, m)}, {percent(c)} compliance", fontsize=10)
            ax.set_xlabel("episode")
            if j == 0:
                ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0, -1].legend(fontsize=7, loc="lower right" if metric == "returns" else "upper right")
    who = f"{learner}: " if learner else ""
    optimum = "; dashed: the optimum" if metric == "returns" else ""
    _title(fig, f"{who}{ylabel} per episode (mean over {records[0].n_runs} runs; dotted: convergence{optimum})")
    return _save(fig, path)


def plot_cumulative_reward(records: Sequence[PersonalizationRecord], curves: Curves, path: str | Path,
                           methods: Sequence[str] | None = None, learner: str | None = None) -> Path:
    """The paper's Figure 8 from a personalization run's records and curves (``learner`` names it in the title)."""
    return _panels(records, curves, "returns", "cumulative reward", path, log_y=False, methods=methods, learner=learner)


def plot_shortfall(records: Sequence[PersonalizationRecord], curves: Curves, path: str | Path, window: int = 20,
                   methods: Sequence[str] | None = None, learner: str | None = None) -> Path:
    """Figure 8 seen near the optimum: cumulative reward minus the user's optimum, smoothed.

    At Figure 8's full scale a learner that still causes a lapse or two per
    episode looks converged next to a first episode of several hundred turns; this
    view (moving average over ``window`` episodes, one line per user, 0 is the
    optimal policy) shows the tail that decides convergence.
    """
    methods = list(methods or dict.fromkeys(r.method for r in records))
    compliances = sorted({r.compliance for r in records}, reverse=True)
    fig = Figure(figsize=(5.2 * len(methods), 3.4 * len(compliances)), layout="constrained")
    axes = fig.subplots(len(compliances), len(methods), squeeze=False, sharey="all")
    kernel = np.ones(window) / window
    for i, c in enumerate(compliances):
        for j, m in enumerate(methods):
            ax = axes[i, j]
            for r in (r for r in records if r.method == m and r.compliance == c):
                y = np.convolve(np.asarray(curves[CurveKey(m, c, r.user)].returns), kernel, mode="valid")
                ax.plot(np.arange(1, len(y) + 1), y - r.optimal_return, lw=1.0, label=r.user)
            ax.axhline(0.0, color="k", ls="--", lw=1)
            ax.axhline(-0.4, color="0.5", ls=":", lw=1)
            ax.set_ylim(SHORTFALL_FLOOR, 0.5)
            ax.set_xscale("log")
            ax.set_title(f"{METHOD_TITLES.get(m, m)}, {percent(c)} compliance", fontsize=10)
            ax.set_xlabel(f"first episode of a {window}-episode window")
            if j == 0:
                ax.set_ylabel("reward minus optimum")
            ax.grid(alpha=0.3)
    axes[0, -1].legend(fontsize=7, loc="lower right")
    lowest = min((float(np.min(line.get_ydata())) for ax in axes.flat for line in ax.get_lines() if len(line.get_ydata())),
                 default=0.0)
    clipped = f"; y clipped at {SHORTFALL_FLOOR:g}, lower values off the plot" if lowest < SHORTFALL_FLOOR else ""
    who = f"{learner}: " if learner else ""
    _title(fig, f"{who}shortfall from the optimal policy (dotted: one undesirable state per episode{clipped})")
    return _save(fig, path)


def plot_steps(records: Sequence[PersonalizationRecord], curves: Curves, path: str | Path,
               methods: Sequence[str] | None = None, learner: str | None = None) -> Path:
    """The paper's Figure 9 from a personalization run's records and curves (``learner`` names it in the title)."""
    return _panels(records, curves, "steps", "steps to complete the activity", path, log_y=True, methods=methods,
                   learner=learner)


def plot_label_distribution(labels: Mapping[str, Mapping[str, int]], path: str | Path, paper: Mapping | None = None) -> Path:
    """Table 4 as bars: share of usable demonstrations per speech and movement label."""
    fig = Figure(figsize=(9, 3.4), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, kind in zip(axes, ("speech", "movement")):
        names = list(labels[kind])
        ours = np.array([labels[kind][n] for n in names], dtype=float)
        x = np.arange(len(names))
        width = 0.38 if paper else 0.7
        ax.bar(x - (width / 2 if paper else 0), 100 * ours / max(ours.sum(), 1), width, label="ours")
        if paper:
            theirs = np.array([paper[kind].get(n, 0) for n in names], dtype=float)
            ax.bar(x + width / 2, 100 * theirs / max(theirs.sum(), 1), width, label="paper (Table 4)")
        ax.set_xticks(x, names)
        ax.set_ylabel("% of usable demonstrations")
        ax.set_title(f"{kind} labels")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, path)
