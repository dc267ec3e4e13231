"""Comparing learners over a population of users: summaries per kind of user, a figure, a page.

``assistlearn compare-learners`` runs several learners over users grouped by
kind (how their preferences are structured: ``global``, ``by-step``, ``drifting``
...) and writes one plain record per (learner, compliance, user). Here those
records become one :class:`KindSummary` per (learner, compliance, kind); the
figure, the HTML page and the terminal table read only the summaries.

A record (:class:`~.records.PersonalizationRecord`) is read for

``learner, compliance, user, kind``
    ``kind`` may be ``None`` (a user outside the population); it is summarized
    as :data:`NO_KIND`.
``converged, convergence_episode, n_episodes``
    The convergence criterion's verdict (:mod:`.convergence`) and the episodes run.
``greedy_return_at``
    Episodes learned -> the exact expected return of the greedy policy after them
    (:func:`assistlearn.users.mdp.policy_return`).
``optimal_return``
    The user's optimal expected return.
``undesirable_before_convergence, undesirable_total``
    Undesirable user states until convergence and over the whole run (mean over runs).
``phases``
    The user's phases (one for a user who does not drift). The first phase's
    recovery is ignored (it is not a change); a greedy return after ``e`` episodes
    is judged against the optimum of the phase in effect at episode ``e``.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .._files import save_figure, write_private
from .._tables import Column, Shown, Table
from .._text import percent
from .records import PersonalizationRecord

NO_KIND = "(none)"
"""The kind of a user whose record has ``kind: None``; no profile's ``kind`` can be it (parentheses are not
allowed there), so users without one are never grouped with users of a kind named ``none``."""

WITHIN = 0.1
"""A greedy policy is as good as the optimum when its return is this close to it (``within_01``)."""


def within(greedy_return: float, optimum: float) -> bool:
    """Whether a greedy return is within :data:`WITHIN` of the optimum (as good as it, for ``ok<n>``)."""
    return abs(greedy_return - optimum) <= WITHIN + 1e-12


def kind_name(kind: str | None) -> str:
    """How reports name a user's kind (:data:`NO_KIND` for a user without one)."""
    return NO_KIND if kind is None else str(kind)


COMPARE_LEGEND = (
    "conv: episodes until converged, mean over users ('>=': some never did, counted as the episodes run); "
    "G<n>: mean exact return of the greedy policy after n episodes; "
    "ok<n>: users whose greedy return after n episodes is within 0.1 of their optimum then; opt: the mean "
    "of those optima (a drifting user's is the phase's in force then); "
    "bad: undesirable user states until converged (mean per user); all: the same over the whole run; "
    "recov: episodes to recover after a change of a drifting user ('>=': some never did, counted as "
    "the phase's length), recovered/changes (n/a: each change came less than one convergence window before "
    "the next or the run's end, too late to measure)."
)
"""What the short column headers of :func:`compare_table_header` mean."""


@dataclass(frozen=True)
class KindSummary:
    """One learner on the users of one kind at one compliance (means are over users)."""

    learner: str
    compliance: float
    kind: str
    users: int
    converged_users: int
    """Users for whom the learner met the convergence criterion."""
    convergence_mean: float
    """Mean convergence episode; a user who did not converge counts as ``n_episodes`` (a lower bound)."""
    greedy_return: dict[int, float]
    """Episodes learned -> mean exact return of the greedy policy (episodes every user has)."""
    optimal_return: float
    within_01: dict[int, int]
    """Episodes learned -> users whose greedy return is within :data:`WITHIN` of their optimum."""
    undesirable_until_convergence: float
    undesirable_total: float
    recovery_mean: float | None
    """Mean episodes to recover after a change; a phase never recovered counts as its length
    (a lower bound when ``recovered_phases < phases``); ``None`` without changes."""
    recovery_max: int | None
    recovered_phases: int
    phases: int
    """Changes (phases after the first) of the kind's users whose recovery can be measured."""
    optimal_at: dict[int, float] = field(default_factory=dict)
    """Episodes learned -> mean optimum in effect then (differs from ``optimal_return`` for drifting users)."""
    unmeasured_phases: int = 0
    """Changes whose phase is shorter than one convergence window (the next change, or the run's end,
    comes too soon): no recovery can be told, so they are left out of the recovery figures."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def shortfall(self, episodes: int) -> float:
        """Mean optimum minus mean greedy return after ``episodes`` (``nan`` if not recorded)."""
        if episodes not in self.greedy_return:
            return float("nan")
        return self.optimal_at.get(episodes, self.optimal_return) - self.greedy_return[episodes]


def _optimum_at(record: PersonalizationRecord, episodes: int) -> float:
    """The optimum of the phase in effect at episode ``episodes`` (the record's without phases)."""
    best = record.optimal_return
    for phase in sorted(record.phases, key=lambda p: p.from_episode):
        if phase.from_episode <= episodes:
            best = phase.optimal_return
    return float(best)


def _changes(record: PersonalizationRecord) -> list[tuple[int | None, int]]:
    """``(recovery_episodes, phase length)`` of each phase after the first."""
    phases = sorted(record.phases, key=lambda p: p.from_episode)
    ends = [p.from_episode for p in phases[1:]] + [record.n_episodes]
    return [(p.recovery_episodes, end - p.from_episode) for p, end in zip(phases, ends)][1:]


def summarize_kinds(records: list[PersonalizationRecord], window: int) -> list[KindSummary]:
    """One :class:`KindSummary` per (learner, compliance, kind) of ``records`` (module docstring);
    ``window`` is the convergence criterion's, the shortest phase whose recovery can be told.

    Ordered by compliance (highest first), then kinds and learners as they first
    appear in ``records`` (users without a kind last).
    """
    learners = list(dict.fromkeys(r.learner for r in records))
    kinds = list(dict.fromkeys([kind_name(r.kind) for r in records if r.kind is not None] + [kind_name(r.kind) for r in records]))
    compliances = sorted({float(r.compliance) for r in records}, reverse=True)
    out = []
    for c in compliances:
        for kind in kinds:
            for learner in learners:
                group = [r for r in records if r.learner == learner and float(r.compliance) == c and kind_name(r.kind) == kind]
                if group:
                    out.append(_summary(learner, c, kind, group, window))
    return out


def _summary(learner: str, compliance: float, kind: str, group: list[PersonalizationRecord], window: int) -> KindSummary:
    greedy = [{e: float(v) for e, v in r.greedy_return_at.items()} for r in group]
    episodes = sorted(set.intersection(*(set(g) for g in greedy)))
    optimum = {e: [_optimum_at(r, e) for r in group] for e in episodes}
    conv = [r.convergence_episode if r.converged else r.n_episodes for r in group]
    every = [c for r in group for c in _changes(r)]
    changes = [(rec, length) for rec, length in every if length >= window]
    recovery = [length if rec is None else rec for rec, length in changes]
    return KindSummary(
        learner=learner,
        compliance=compliance,
        kind=kind,
        users=len(group),
        converged_users=sum(bool(r.converged) for r in group),
        convergence_mean=float(np.mean(conv)),
        greedy_return={e: float(np.mean([g[e] for g in greedy])) for e in episodes},
        optimal_return=float(np.mean([r.optimal_return for r in group])),
        within_01={e: sum(within(g[e], o) for g, o in zip(greedy, optimum[e])) for e in episodes},
        undesirable_until_convergence=float(np.mean([r.undesirable_before_convergence for r in group])),
        undesirable_total=float(np.mean([r.undesirable_total for r in group])),
        recovery_mean=float(np.mean(recovery)) if recovery else None,
        recovery_max=int(max(recovery)) if recovery else None,
        recovered_phases=sum(rec is not None for rec, _ in changes),
        phases=len(changes),
        optimal_at={e: float(np.mean(o)) for e, o in optimum.items()},
        unmeasured_phases=len(every) - len(changes),
    )


# -- the figure -----------------------------------------------------------------------


def _episodes(summaries: list[KindSummary]) -> list[int]:
    return sorted({e for s in summaries for e in s.greedy_return})


def _tex_safe(text: str) -> str:
    # Matplotlib reads text between dollar signs as mathematics.
    return text.replace("$", r"\$")


def plot_compare(summaries: list[KindSummary], path: str | Path) -> Path:
    """Shortfall of each learner's greedy policy from the optimum, per kind of user.

    A panel per compliance; on each, per kind, a group of bars per learner (one
    colour each), one bar per number of episodes learned (lighter: fewer). The
    axis is linear below 0.01 and logarithmic above, since a greedy policy that
    never finishes falls short by thousands; dotted: the 0.1 of ``within_01``.
    """
    compliances = sorted({s.compliance for s in summaries}, reverse=True)
    learners = list(dict.fromkeys(s.learner for s in summaries))
    kinds = list(dict.fromkeys(s.kind for s in summaries))
    episodes = _episodes(summaries)
    colors = [f"C{i % 10}" for i in range(len(learners))]
    shades = np.linspace(0.35, 1.0, max(len(episodes), 1))
    n_bars = len(kinds) * len(learners) * len(episodes)
    fig = Figure(figsize=(min(max(9.5, 0.13 * n_bars + 2.0), 22.0), 3.6 * max(len(compliances), 1) + 0.6), layout="constrained")
    axes = fig.subplots(max(len(compliances), 1), 1, squeeze=False)[:, 0]
    group = 0.8 / max(len(learners), 1)
    width = group / max(len(episodes), 1)
    x = np.arange(len(kinds))
    for ax, c in zip(axes, compliances):
        by = {(s.kind, s.learner): s for s in summaries if s.compliance == c}
        for li, learner in enumerate(learners):
            for ei, e in enumerate(episodes):
                y = [by[k, learner].shortfall(e) if (k, learner) in by else np.nan for k in kinds]
                offset = -0.4 + li * group + (ei + 0.5) * width
                ax.bar(x + offset, np.maximum(y, 0.0), width, color=colors[li], alpha=float(shades[ei]),
                       edgecolor="white", linewidth=0.3)
        ax.set_yscale("symlog", linthresh=0.01)
        ax.axhline(WITHIN, color="0.3", ls=":", lw=1)
        ax.set_xticks(x, [_tex_safe(k) for k in kinds], fontsize=9)
        ax.set_ylabel("optimum minus greedy return")
        ax.grid(axis="y", alpha=0.3)
        ax.set_title(f"{percent(c)} compliance: shortfall of the greedy policy after "
                     f"{', '.join(map(str, episodes))} episodes", fontsize=10)
    handles = [Patch(color=col, label=_tex_safe(name)) for col, name in zip(colors, learners)]
    handles += [Patch(color="0.2", alpha=float(a), label=f"after {e} episodes") for a, e in zip(shades, episodes)]
    handles.append(Line2D([], [], color="0.3", ls=":", lw=1, label=f"{WITHIN:g}: as good as the optimum"))
    fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncol=min(len(handles), 6))
    FigureCanvasAgg(fig)
    return save_figure(fig, path, dpi=100)


# -- the tables and the page --------------------------------------------------------------


def _ok_episode(episodes: list[int]) -> int | None:
    if not episodes:
        return None
    return 30 if 30 in episodes else episodes[len(episodes) // 2]


def _number(x: float) -> str:
    if abs(x) >= 100:
        return f"{x:.0f}"
    return f"{x:.1f}" if abs(x) >= 10 else f"{x:.2f}"


def _count(x: float) -> str:
    return f"{x:.0f}" if x < 9999.5 else f"{x / 1000:.0f}k"


def compare_table_header(summaries: list[KindSummary], compliance: float) -> tuple[str, ...]:
    """Short column headers of :func:`compare_table_rows` (explained by :data:`COMPARE_LEGEND`)."""
    episodes = _episodes([s for s in summaries if s.compliance == compliance])
    ok = _ok_episode(episodes)
    return ("kind", "learner", "conv", *(f"G{e}" for e in episodes), "opt", *((f"ok{ok}",) if ok is not None else ()),
            "bad", "all", "recov")


def compare_table_rows(summaries: list[KindSummary], compliance: float) -> list[tuple[str, ...]]:
    """One row of short strings per (kind, learner) at ``compliance``, for an 80-column terminal."""
    return [tuple(text for _, text in row) for row in compare_table_cells(summaries, compliance)]


def compare_table_cells(summaries: list[KindSummary], compliance: float) -> list[tuple[tuple[Any, str], ...]]:
    """The cells of :func:`compare_table_rows` as ``(value, text)``: the value for JSON and CSV (a number,
    ``None`` where the text is ``-``), the text as the terminal shows it."""
    chosen = [s for s in summaries if s.compliance == compliance]
    episodes = _episodes(chosen)
    ok = _ok_episode(episodes)
    rows = []
    for s in chosen:
        conv = (s.convergence_mean, ("" if s.converged_users == s.users else ">=") + f"{s.convergence_mean:.0f}")
        greedy = tuple((s.greedy_return[e], _number(s.greedy_return[e])) if e in s.greedy_return else (None, "-")
                       for e in episodes)
        within = () if ok is None else ((s.within_01[ok], f"{s.within_01[ok]}/{s.users}") if ok in s.within_01
                                        else (None, "-"),)
        if s.phases == 0:
            recov = (None, "n/a" if s.unmeasured_phases else "-")
        else:
            recov = (s.recovery_mean, ("" if s.recovered_phases == s.phases else ">=")
                     + f"{s.recovery_mean:.{0 if s.recovery_mean >= 10 else 1}f} {s.recovered_phases}/{s.phases}")
        optimum = s.optimal_return if ok is None else s.optimal_at.get(ok, s.optimal_return)
        rows.append(((s.kind, s.kind), (s.learner, s.learner), conv, *greedy, (optimum, f"{optimum:.2f}"), *within,
                     (s.undesirable_until_convergence, _count(s.undesirable_until_convergence)),
                     (s.undesirable_total, _count(s.undesirable_total)), recov))
    return rows


def compare_columns(header: Sequence[str], left: int = 2) -> tuple[Column, ...]:
    """The columns of a table per kind of user under ``header``, the first ``left`` to the left. The
    kind is a free label (up to 40 characters, :data:`~assistlearn.users.schema.KIND_PATTERN`), so it
    wraps to keep the table within the terminal's width; JSON and CSV keep it whole."""
    return tuple(Column(h, h, left=i < left, wrap=h == "kind") for i, h in enumerate(header))


def compare_table(summaries: list[KindSummary], compliance: float, title: str = "", note: str = "") -> Table:
    """The table of :func:`compare_table_cells` under :func:`compare_table_header`, as ``compare-learners``
    prints it."""
    return Table(title, compare_columns(compare_table_header(summaries, compliance)),
                 tuple(tuple(Shown(v, t) for v, t in row) for row in compare_table_cells(summaries, compliance)),
                 note=note)


def _html_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def render_compare_html(summaries: list[KindSummary], figure_path: str | Path, out_path: str | Path,
                        meta: dict[str, Any], extra: Sequence[tuple[str, tuple[str, ...], list[tuple[str, ...]]]] = (),
                        extra_legend: str = "") -> Path:
    """One self-contained HTML page: ``meta``, the figure (embedded), a table per compliance, and
    the ``extra`` tables (title, header, rows; the idealised searcher's) with their legend."""
    image = base64.b64encode(Path(figure_path).read_bytes()).decode("ascii")
    learners = list(dict.fromkeys(s.learner for s in summaries))
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>assistlearn: learners compared</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
        "td:nth-child(-n+2),th:nth-child(-n+2){text-align:left}th{background:#eee}img{max-width:100%}"
        ".legend{color:#444;font-size:90%}</style></head><body>",
        f"<h1>Learners compared: {html.escape(', '.join(learners))}</h1>",
        "<ul>" + "".join(f"<li>{html.escape(str(k))}: {html.escape(str(v))}</li>" for k, v in meta.items()) + "</ul>",
        f"<img src='data:image/png;base64,{image}' alt='shortfall of the greedy policy from the optimum per kind of user'>",
    ]
    for c in sorted({s.compliance for s in summaries}, reverse=True):
        parts.append(f"<h2>{html.escape(percent(c))} compliance</h2>")
        parts.append(_html_table(compare_table_header(summaries, c), compare_table_rows(summaries, c)))
    parts.append(f"<p class='legend'>{html.escape(COMPARE_LEGEND)}</p>")
    for title, header, rows in extra:
        parts += [f"<h2>{html.escape(title)}</h2>", _html_table(header, rows)]
    if extra:
        parts.append(f"<p class='legend'>{html.escape(extra_legend)}</p>")
    parts.append("</body></html>")
    return write_private(out_path, "\n".join(parts))
