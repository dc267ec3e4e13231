"""Tables (ours beside the paper's), the figures, and ``report.html``.

Everything here reads the results dict of :func:`assistlearn.experiments.pipeline.run_pipeline`.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

from .._files import write_private
from ..lfd import PAPER_TABLE_3, plot_per_behavior_rates, plot_tree_figure
from .figures import METHOD_TITLES, plot_cumulative_reward, plot_shortfall, plot_label_distribution, plot_steps
from .paper import PAPER_LABELS, PAPER_LFD, PAPER_PERSONALIZATION


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def _share(counts: dict[str, int], key: str) -> str:
    total = sum(counts.values())
    return f"{counts.get(key, 0)} ({100 * counts.get(key, 0) / total:.1f}%)" if total else "0"


def lfd_rows(results: dict) -> list[tuple[str, str, str]]:
    """(quantity, ours, paper) for demonstrations, CV accuracy and labels."""
    lfd = results["lfd"]
    rows = [
        ("demonstrations", str(lfd["n_demonstrations"]), str(PAPER_LFD["n_demonstrations"])),
        ("usable demonstrations", str(lfd["n_usable"]), str(PAPER_LFD["n_usable"])),
        ("demonstrators", str(lfd["n_demonstrators"]), str(PAPER_LFD["n_demonstrators"])),
        ("CART 10-fold CV accuracy", _pct(lfd["cv_accuracy"]), _pct(PAPER_LFD["cv_accuracy"])),
    ]
    for kind in ("speech", "movement"):
        for name, n in results["labels"][kind].items():
            rows.append((f"{kind}: {name}", _share(results["labels"][kind], name), _share(PAPER_LABELS[kind], name)))
    return rows


def behavior_rows(results: dict) -> list[tuple[str, str, str, str, str]]:
    """(behavior, our TPR, our FPR, paper TPR, paper FPR)."""
    rows = []
    for b, r in results["lfd"]["per_behavior"].items():
        p = PAPER_TABLE_3.get(b, {})
        rows.append((b, _pct(r["tpr"]), _pct(r["fpr"]), _pct(p.get("tpr")), _pct(p.get("fpr"))))
    return rows


def personalization_rows(summary: list[dict], episodes: int) -> list[tuple[str, ...]]:
    """Per (method, compliance): convergence ours and the paper's, first-episode steps, costs."""
    rows = []
    for s in summary:
        paper = PAPER_PERSONALIZATION.get((s["method"], s["compliance"]), {})
        ours = _convergence(s)
        if s["converged_users"] < s["users"]:
            ours += f", {s['users'] - s['converged_users']}/{s['users']} users not within {episodes}"
        theirs = f"{paper['convergence_episode']} ({paper['min']}-{paper['max']})" if paper else "n/a"
        rows.append(
            (
                METHOD_TITLES.get(s["method"], s["method"]),
                f"{s['compliance']:.0%}",
                ours,
                theirs,
                f"{s['first_episode_steps']:.0f}",
                str(paper.get("first_episode_steps", "n/a")),
                f"{s['undesirable_before_convergence']:.0f}",
                f"{s['final_return']:.2f} / {s['optimal_return']:.2f}",
                f"{s['policy_convergence_mean']:.0f}" + ("" if s["policy_converged_users"] == s["users"] else f" ({s['users'] - s['policy_converged_users']}/{s['users']} not within)"),
            )
        )
    return rows


def _convergence(s: dict) -> str:
    bound = "" if s["converged_users"] == s["users"] else ">="
    return f"{bound}{s['convergence_mean']:.0f} ({s['convergence_min']}-{s['convergence_max']})"


def personalize_rows(summary: list[dict]) -> list[tuple[str, ...]]:
    """The short table of ``assistlearn personalize`` (fits 80 columns; :data:`PERSONALIZE_LEGEND`)."""
    return [
        (
            METHOD_TITLES.get(s["method"], s["method"]),
            f"{s['compliance']:.0%}",
            _convergence(s),
            f"{s['converged_users']}/{s['users']}",
            f"{s['first_episode_steps']:.0f}",
            f"{s['undesirable_before_convergence']:.0f} / {s['undesirable_total']:.0f}",
            f"{s['greedy_return']:.2f} / {s['last_phase_optimal_return']:.2f}",
        )
        for s in summary
    ]


PERSONALIZE_HEADER = ("method", "compl.", "converged at", "users", "1st steps", "undesirable", "greedy / opt.")
PERSONALIZE_LEGEND = (
    "converged at: mean episode over users (min-max); '>=': some users never converged, counted as the episodes "
    "run. users: converged / all. 1st steps: turns of the first episode. undesirable: user states until "
    "converged / in the whole run (mean per run). greedy / opt.: exact return of the final greedy policy / "
    "the optimum (of the last phase, for a drifting user), means over users."
)


PERSONALIZATION_HEADER = (
    "method", "compl.", "converged at (min-max)", "paper", "1st-episode steps", "paper",
    "undesirable states until converged", "last-20 return / optimum", "greedy policy optimal from",
)


def speedup_lines(speedup: dict) -> list[str]:
    """One sentence per compliance; bounds where a method did not converge for every user."""
    lines = []
    for c, v in speedup.items():
        where = f"at {float(c):.0%} compliance"
        if v["lower_bound"] and v["upper_bound"]:
            fast, slow = v.get("converged_users", ["?", "?"])
            lines.append(
                f"{where}: neither method converged for every user within the episodes run "
                f"(LfD+RL {fast}/{v.get('users', '?')}, RL-only {slow}/{v.get('users', '?')}); no ratio"
            )
            continue
        mark = ">= " if v["lower_bound"] else ("<= " if v["upper_bound"] else "")
        lines.append(f"LfD+RL converges {mark}{v['ratio']:.1f}x faster than RL-only {where}")
    return lines


VARIANTS = (
    ("all_labels", "The paper's premise: all nine labeled variants of every behavior available"),
    ("ablation_lambda0_all_labels", "Ablation: lambda = 0 (every candidate once, then greedy), all labeled behaviors"),
    ("shared_labels", "Shared labels (our learner), the repository's labeled behaviors"),
    ("shared_labels_all_labels", "Shared labels (our learner), all labeled behaviors"),
)
"""The study's other learning runs: ``results[key]`` and a title."""


def variant_blocks(results: dict) -> list[tuple[str, list[dict], dict]]:
    """``(title, summary, speedup)``: the headline learner's first, then the paper's and each variant."""
    n = results["available_labeled_behaviors"]
    blocks = []
    for key, labels in (("learner", f"the repository's {n} labeled behaviors"), ("learner_all_labels", "all labeled behaviors")):
        if key in results:
            v = results[key]
            blocks.append((f"Headline: the {v['name']} learner, {labels}", v["summary"], v["speedup"]))
    blocks.append((f"The paper's learner, the repository's {n} labeled behaviors", results["summary"], results["speedup"]))
    return blocks + [(title, results[key]["summary"], results[key]["speedup"]) for key, title in VARIANTS if key in results]


def write_all(results: dict, personalization: dict, policy, cv, out: Path, learners: dict[str, dict] | None = None) -> dict[str, str]:
    """Write every figure and ``report.html``; returns their paths by name.

    ``learners`` (a learner's name -> its records and curves, the repository's labeled
    behaviors) adds a Figure 8 of each (``figure8_<name>``).
    """
    fig = Path(out) / "figures"
    files = {
        "figure7_tree": plot_tree_figure(policy, fig / "figure7_tree.png"),
        "table3_rates": plot_per_behavior_rates(cv, fig / "table3_rates.png", paper=PAPER_TABLE_3),
        "figure8_cumulative_reward": plot_cumulative_reward(personalization, fig / "figure8_cumulative_reward.png"),
        "figure8_shortfall": plot_shortfall(personalization, fig / "figure8_shortfall.png"),
        "figure9_steps": plot_steps(personalization, fig / "figure9_steps.png"),
        "table4_labels": plot_label_distribution(results["labels"], fig / "table4_labels.png", PAPER_LABELS),
    }
    for name, data in (learners or {}).items():
        key = "figure8_" + name.replace(" ", "_")
        files[key] = plot_cumulative_reward(data, fig / f"{key}.png", learner=f"{name} learner")
    files["report"] = write_html(results, files, Path(out) / "report.html")
    return {k: str(v) for k, v in files.items()}


def _table(header: tuple[str, ...], rows: list[tuple[Any, ...]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def write_html(results: dict, files: dict[str, Path], path: Path) -> Path:
    """A self-contained page (figures by relative path) with ours beside the paper's."""
    rel = {k: Path(v).relative_to(path.parent).as_posix() for k, v in files.items()}
    conf = results["config"]
    crit = results["personalization"][0]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>assistlearn study report</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:left}"
        "th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}"
        ".note{background:#fff8e0;padding:0.6em 1em;border-left:4px solid #e0b000}pre{background:#f6f6f6;padding:1em;overflow:auto}</style>",
        "</head><body>",
        f"<h1>assistlearn study: {html.escape(results['activity'])}</h1>",
        (
            "<p class='note'>The demonstrations are <b>simulated</b>: the paper's recordings are not public, so this "
            "run used assistlearn's seeded simulation of the study's design."
            if conf["demos"] is None and conf["database"] is None
            else f"<p class='note'>Demonstrations from <code>{html.escape(str(conf['demos'] or conf['database']))}</code>."
        )
        + f" Seed {conf['seed']}, {conf['runs']} runs x {conf['episodes']} episodes per user and method. "
        f"assistlearn {html.escape(results['assistlearn_version'])}.</p>",
        "<h2>Learning from demonstration</h2>",
        _table(("quantity", "ours", "paper"), lfd_rows(results)),
        "<h3>Per-behavior rates in 10-fold cross-validation (Table 3)</h3>",
        _table(("behavior", "TPR", "FPR", "paper TPR", "paper FPR"), behavior_rows(results)),
        f"<img src='{rel['table3_rates']}' alt='per-behavior rates'>",
        f"<p>Tree: depth {results['lfd']['tree_depth']}, {results['lfd']['tree_leaves']} leaves, "
        f"{html.escape(results['lfd']['encoding'])} state encoding. Agreement with the activity's ground truth over all "
        f"states: {_pct(results['lfd']['generalization_accuracy'])} "
        "(many states are never demonstrated; the learner's fallback covers the tree's mistakes).</p>",
        f"<h3>The tree (Figure 7)</h3><img src='{rel['figure7_tree']}' alt='CART tree'>",
        f"<pre>{html.escape(results['lfd']['rules'])}</pre>",
        f"<h3>Labels (Table 4)</h3><img src='{rel['table4_labels']}' alt='label distribution'>",
        "<h2>Personalization: LfD+RL against RL-only</h2>",
        "<p>The paper's learner is tabular Q-learning with UCB (gamma 0.8, alpha 0.3, lambda 0.1). Our learner "
        "also shares, across states, which labels have helped this user (docs/personalization.md).</p>",
        *[
            f"<h3>{html.escape(title)}</h3>" + _table(PERSONALIZATION_HEADER, personalization_rows(summary, conf["episodes"]))
            + "<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in speedup_lines(speedup)) + "</ul>"
            for title, summary, speedup in variant_blocks(results)
        ],
        "<p>Preferred labeled behaviors the repository lacks, per user (the robot cannot show them; "
        "the optimum then goes through a lapse and its repair):</p>",
        _table(("user", "missing"), [(u, ", ".join(m) or "none") for u, m in results["missing_preferred"].items()]),
        "<p>Convergence: the first episode from which every window of "
        f"{20} episodes of the mean-over-runs cumulative reward stays within the tolerance of the optimal "
        "policy's expected cumulative reward (computed exactly from the user model); tolerance = "
        "max(0.05, 4 sigma / sqrt(runs x window)), sigma the optimal policy's own spread "
        f"(here {crit['tolerance']:.3f} at {crit['compliance']:.0%} compliance). "
        "A '>=' mean counts a user who never converged as the number of episodes run.</p>",
        f"<h3>Cumulative reward per episode (Figure 8)</h3><img src='{rel['figure8_cumulative_reward']}' alt='Figure 8'>",
        "<p>The same seen near the optimum (reward minus the user's optimum, 20-episode moving average): at the "
        "full scale a learner that still causes a lapse or two per episode looks converged next to a first episode "
        "of several hundred turns, so an eye reading Figure 8 sees convergence much earlier than the criterion does.</p>",
        f"<img src='{rel['figure8_shortfall']}' alt='shortfall from the optimum'>",
        f"<h3>Steps per episode (Figure 9)</h3><img src='{rel['figure9_steps']}' alt='Figure 9'>",
        *[f"<h3>Cumulative reward per episode, the {html.escape(k[len('figure8_'):].replace('_', ' '))} learner, "
          f"the repository's labeled behaviors</h3><img src='{rel[k]}' alt='Figure 8, {html.escape(k)}'>"
          for k in rel if k.startswith("figure8_") and k not in ("figure8_cumulative_reward", "figure8_shortfall")],
        "<h3>Per user</h3>",
        _table(
            ("method", "compliance", "user", "convergence", "first-episode steps", "optimal return", "final return", "undesirable before convergence"),
            [
                (r["method"], f"{r['compliance']:.0%}", r["user"], "not within run" if r["convergence_episode"] is None else r["convergence_episode"],
                 f"{r['first_episode_steps']:.0f}", f"{r['optimal_return']:.3f}", f"{r['final_return']:.3f}",
                 f"{r['undesirable_before_convergence']:.0f}")
                for r in results["personalization"]
            ],
        ),
        "</body></html>",
    ]
    return write_private(path, "\n".join(parts))
