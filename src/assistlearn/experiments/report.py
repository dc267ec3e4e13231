"""The study's figures and ``report.html``: one self-contained page, the headline first.

Everything here reads the results dict of :func:`assistlearn.experiments.pipeline.run_pipeline`.
The page embeds its figures (``data:`` URIs), so it can be mailed or moved alone; its
links go to its own sections and to the files the study wrote beside it. Every table
and figure names the learner and the set of labeled behaviors it shows.
"""

from __future__ import annotations

import base64
import html
from functools import partial
from pathlib import Path

from .._files import write_private
from .._outputs import RESULTS
from .._tables import Column, Table
from ..lfd import PAPER_TABLE_3, plot_per_behavior_rates, plot_tree_figure
from .figures import plot_cumulative_reward, plot_label_distribution, plot_shortfall, plot_steps
from .learned import VariantRun
from .paper import PAPER_LABELS, paper_activity, paper_users
from .personalization import PersonalizationResult
from .records import PersonalizationRecord
from .study_files import CART, CURVES, FIGURES, REPORT, figure_files, learner_figure_names
from .summary import speedups_from_dict, summary_rows
from .tables import (SHORT_METHODS, behavior_table, cost_table, headline_table, labels_name, lfd_table, speedup_lines,
                     study_runs, unfinishable_table)


def _repo_labels(results: dict) -> str:
    return labels_name(results, "repo")


def write_all(results: dict, personalization: PersonalizationResult, policy, cv, out: Path,
              learners: dict[str, VariantRun]) -> dict[str, str]:
    """Write every figure and ``report.html`` into the output folder ``out`` (their files named by
    :func:`~.study_files.figure_files`); returns their paths by name.

    ``personalization`` is the paper's learner on the repository's labeled behaviors;
    ``learners`` (a learner's name -> its run on the repository's labeled behaviors:
    :func:`~.study_files.learner_figures`) adds a Figure 8 of each (``figure8_<name>``), and of the
    headline learner (``results["learner"]``) a Figure 9 too (``figure9_<name>``).
    """
    headline = results["learner"]["name"]
    path = {name: Path(out) / file for name, file in figure_files(headline).items()}
    paper = f"paper learner, {_repo_labels(results)}"
    theirs = paper_activity(results)  # the paper's tables are of its activity alone
    main = (personalization.records, personalization.curves)
    files = {
        "figure7_tree": plot_tree_figure(policy, path["figure7_tree"]),
        "table3_rates": plot_per_behavior_rates(cv, path["table3_rates"], paper=PAPER_TABLE_3 if theirs else None),
        "figure8_cumulative_reward": plot_cumulative_reward(*main, path["figure8_cumulative_reward"], learner=paper),
        "figure8_shortfall": plot_shortfall(*main, path["figure8_shortfall"], learner=paper),
        "figure9_steps": plot_steps(*main, path["figure9_steps"], learner=paper),
        "table4_labels": plot_label_distribution(results["labels"], path["table4_labels"], PAPER_LABELS if theirs else None),
    }
    for name, run in learners.items():
        who = f"{name} learner, {_repo_labels(results)}"
        eight, *nine = learner_figure_names(name, headline)
        files[eight] = plot_cumulative_reward(run.personalization, run.curves, path[eight], learner=who)
        for key in nine:
            files[key] = plot_steps(run.personalization, run.curves, path[key], learner=who)
    files["report"] = write_html(results, files, Path(out) / REPORT)
    return {k: str(v) for k, v in files.items()}


STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
    "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}"
    "td.r{text-align:right}td.l,th{text-align:left}th{background:#eee}"
    "caption{text-align:left;font-weight:bold;padding:0.3em 0}.legend{color:#444;font-size:90%;margin-top:-0.6em}"
    "figure{margin:1em 0}figcaption{color:#333;font-size:95%}img{max-width:100%;border:1px solid #ddd}"
    ".zoom{display:none}.zoom:checked+label img{max-width:none;cursor:zoom-out}label img{cursor:zoom-in}"
    ".scroll{overflow:auto}nav a{margin-right:1em}"
    ".note{background:#fff8e0;padding:0.6em 1em;border-left:4px solid #e0b000}pre{background:#f6f6f6;padding:1em;overflow:auto}"
)


def _figure(files: dict[str, Path], key: str, caption: str, zoom: bool = False) -> str:
    """A figure embedded as a ``data:`` URI; ``zoom``: a click shows it at full size (scrolling)."""
    data = base64.b64encode(Path(files[key]).read_bytes()).decode("ascii")
    img = f"<img src='data:image/png;base64,{data}' alt='{html.escape(caption, quote=True)}'>"
    if zoom:
        img = (f"<div class='scroll'><input type='checkbox' class='zoom' id='zoom-{key}'>"
               f"<label for='zoom-{key}'>{img}</label></div>")
    return f"<figure id='{key}'>{img}<figcaption>{html.escape(caption)}</figcaption></figure>"


SECTIONS = (("headline", "Headline"), ("lfd", "Learning from demonstration"), ("personalization", "Personalization"),
            ("per-user", "Per user"), ("files", "Files"))


def write_html(results: dict, files: dict[str, Path], path: Path) -> Path:
    """One self-contained page (figures embedded) with ours beside the paper's, the headline first."""
    conf = results["config"]
    crit = PersonalizationRecord.from_dict(results["personalization"][0])
    repo = _repo_labels(results)
    headline = results.get("learner", {}).get("name", "paper")
    fig = partial(_figure, files)
    # The headline learner's records first (a reader expects the learner the headline names), then the paper's.
    per_user = [(headline, results["learner"]["personalization"])] if "personalization" in results.get("learner", {}) else []
    per_user.append(("paper's", results["personalization"]))
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>assistlearn study report</title>",
        f"<style>{STYLE}</style></head><body>",
        f"<h1>assistlearn study: {html.escape(results['activity'])}</h1>",
        "<nav>" + "".join(f"<a href='#{k}'>{t}</a>" for k, t in SECTIONS) + "</nav>",
        (
            "<p class='note'>The demonstrations are <b>simulated</b>: the paper's recordings are not public, so this "
            "run used assistlearn's seeded simulation of the study's design."
            if conf["demos"] is None and conf["database"] is None
            else f"<p class='note'>Demonstrations from <code>{html.escape(str(conf['demos'] or conf['database']))}</code>."
        )
        + f" Seed {conf['seed']}, {conf['runs']} runs x {conf['episodes']} episodes per user and method. "
        f"assistlearn {html.escape(results['assistlearn_version'])}.</p>",
        "<h2 id='headline'>Headline</h2>",
        f"<p>The product's learner is the <b>{html.escape(headline)}</b> learner (first rows); the paper's learner "
        "(tabular Q-learning with UCB: gamma 0.8, alpha 0.3, lambda 0.1) and the others run beside it on the same "
        "users and seeds. <i>repo</i>: the labeled behaviors the repository has a demonstration of; <i>all</i>: every "
        f"one of the activity's {results['labeled_behaviors']} (the paper's premise).</p>",
        headline_table(results).to_html(),
        "<h2 id='lfd'>Learning from demonstration</h2>",
        lfd_table(results).to_html(),
        behavior_table(results).to_html(),
        fig("table3_rates", "Per-behavior rates of the CART (trained on the repository's usable demonstrations) in "
            "10-fold cross-validation, ours beside the paper's Table 3."),
        f"<p>Tree: depth {results['lfd']['tree_depth']}, {results['lfd']['tree_leaves']} leaves, "
        f"{html.escape(results['lfd']['encoding'])} state encoding. Agreement with the activity's ground truth over all "
        f"states: {results['lfd']['generalization_accuracy']:.1%} "
        "(many states are never demonstrated; the learner's fallback covers the tree's mistakes).</p>",
        fig("figure7_tree", "Figure 7: the CART trained on the repository's usable demonstrations (click to see it "
            "at full size, click again to fit the page).", zoom=True),
        f"<pre>{html.escape(results['lfd']['rules'])}</pre>",
        fig("table4_labels", "Table 4: speech and movement labels of the repository's usable demonstrations, ours "
            "beside the paper's."),
        "<h2 id='personalization'>Personalization: LfD+RL against RL-only</h2>",
        *([left_out.to_html()] if (left_out := unfinishable_table(results)) else []),
        "<p>Convergence: the first episode from which every window of "
        f"{20} episodes of the mean-over-runs cumulative reward stays within the tolerance of the optimal "
        "policy's expected cumulative reward (computed exactly from the user model); tolerance = "
        "max(0.05, 4 sigma / sqrt(runs x window)), sigma the optimal policy's own spread "
        f"(here {crit.tolerance:.3f} at {crit.compliance:.0%} compliance). "
        "A '>=' mean counts a user who never converged as the number of episodes run.</p>",
    ]
    for learner, labels, run in study_runs(results):
        parts.append(cost_table(learner, labels_name(results, labels), summary_rows(run["summary"]),
                                paper=paper_users(results)).to_html())
        lines = speedup_lines(speedups_from_dict(run["speedup"]))
        parts.append("<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in lines) + "</ul>")
    parts += [
        "<p>Preferred labeled behaviors the repository lacks, per user (the robot cannot show them; "
        "the optimum then goes through a lapse and its repair):</p>",
        Table(f"Preferred labeled behaviors missing from {repo}",
              (Column("user", "user", left=True), Column("missing", "missing", left=True)),
              tuple((u, ", ".join(m) or "none") for u, m in results["missing_preferred"].items())).to_html(),
        *[fig(k, f"Figure 8, the {k[len('figure8_'):].replace('_', ' ')} learner, {repo}: cumulative reward per "
                 "episode, one line per user (mean over runs); each panel has its own scale.")
          for k in files if k.startswith("figure8_") and k not in ("figure8_cumulative_reward", "figure8_shortfall")],
        fig("figure8_cumulative_reward", f"Figure 8, the paper's learner, {repo}: cumulative reward per episode; each "
            "panel has its own scale."),
        "<p>The same seen near the optimum (reward minus the user's optimum, 20-episode moving average): at the "
        "full scale a learner that still causes a lapse or two per episode looks converged next to a first episode "
        "of several hundred turns, so an eye reading Figure 8 sees convergence much earlier than the criterion does.</p>",
        fig("figure8_shortfall", f"The paper's learner, {repo}: shortfall from the optimum (the y axis stops at -3; "
            "the title says when a curve goes below)."),
        *[fig(k, f"Figure 9, the {k[len('figure9_'):].replace('_', ' ')} learner, {repo}: steps per episode "
                 "(log scale).") for k in files if k.startswith("figure9_") and k != "figure9_steps"],
        fig("figure9_steps", f"Figure 9, the paper's learner, {repo}: steps per episode (log scale)."),
        "<h2 id='per-user'>Per user</h2>",
        *[_per_user(records, f"The {name} learner", repo).to_html() for name, records in per_user],
        "<h2 id='files'>Files</h2>",
        "<p>Written beside this page by the same run (the links work where the study's folder is):</p><ul>",
        *[f"<li><a href='{name}'>{name}</a>: {what}</li>" for name, what in (
            (RESULTS, "every number on this page, and the per-user records"),
            (CURVES, "the learning curves of every run"),
            (f"{FIGURES}/", "the figures as PNG files"),
            (CART, "the CART (read it with <code>assistlearn explain</code>)"))],
        "</ul><p>How the learners work and why ours differ from the paper's: docs/personalization.md and docs/lfd.md "
        "in the assistlearn source.</p>",
        "</body></html>",
    ]
    return write_private(path, "\n".join(parts))


def _per_user(records: list[dict], learner: str, repo: str) -> Table:
    """One learner's records (``results.json``'s dicts) per method, compliance and user; ``learner`` opens the title."""
    columns = (Column("method", "method", left=True), Column("compliance", "compl.", fmt="{:.0%}"),
               Column("user", "user", left=True), Column("convergence_episode", "conv."),
               Column("first_episode_steps", "steps", "turns of the first episode", fmt="{:.0f}"),
               Column("optimal_return", "optimum", fmt="{:.3f}"), Column("final_return", "last-20", fmt="{:.3f}"),
               Column("undesirable_before_convergence", "undes.", "undesirable user states until converged", fmt="{:.0f}"))
    records = [PersonalizationRecord.from_dict(r) for r in records]
    rows = tuple((SHORT_METHODS.get(r.method, r.method), r.compliance, r.user, r.convergence_episode,
                  r.first_episode_steps, r.optimal_return, r.final_return, r.undesirable_before_convergence)
                 for r in records)
    return Table(f"{learner}, {repo}, per user ('-': not converged within the run)", columns, rows)
