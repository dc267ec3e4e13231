"""The experiments' tables (ours beside the paper's): one :class:`~assistlearn._tables.Table` per question.

The same tables are printed by the commands (``study``, ``personalize``) and shown in
``report.html``; each title names the learner and the set of labeled behaviors it shows.
They read the results dict of :func:`~assistlearn.experiments.pipeline.run_pipeline` (its
``summary`` and ``speedup`` read back as :class:`~.summary.SummaryRow` and
:class:`~.summary.Speedup`) or the rows of :func:`~assistlearn.experiments.summary.summarize`.
"""

from __future__ import annotations

from .._tables import Column, Shown, Table
from ..lfd import PAPER_TABLE_3
from .paper import PAPER_ACTIVITY, PAPER_LABELS, PAPER_LFD, PAPER_PERSONALIZATION, paper_activity, paper_users
from .summary import Speedup, SummaryRow, speedups_from_dict, summary_rows

PCT = "{:.1%}"

# -- the columns the tables share ---------------------------------------------------------

METHOD = Column("method", "method", left=True)
COMPLIANCE = Column("compliance", "compl.", "the user's compliance", fmt="{:.0%}")
CONVERGED = Column("convergence_mean", "conv.", "episode of convergence, mean over users ('>=': some "
                   "never converged and count as the episodes run)")
RANGE = Column("convergence_range", "range", "fastest-slowest user", left=True)
USERS = Column("converged_users", "users", "users converged / all", left=True)
STEPS = Column("first_episode_steps", "steps", "turns of the first episode", fmt="{:.0f}")
UNDESIRABLE = Column("undesirable_before_convergence", "undes.", "undesirable user states until converged "
                     "(mean per run)", fmt="{:.0f}")
OPTIMUM = Column("optimal_return", "optimum", "the user's exact optimal return", fmt="{:.2f}")


def _convergence(s: SummaryRow) -> Shown:
    return Shown(s.convergence_mean, f"{'' if s.all_converged else '>='}{s.convergence_mean:.0f}")


SHORT_METHODS = {"lfd_rl": "LfD+RL", "rl_only": "RL-only", "oracle_rl": "oracle+RL"}


def _common(s: SummaryRow) -> tuple:
    """method, compliance, convergence and its range (the users converged are the headline's)."""
    return (SHORT_METHODS.get(s.method, s.method), s.compliance, _convergence(s), f"{s.convergence_min}-{s.convergence_max}")


# -- learning from demonstration ----------------------------------------------------------


def _share(counts: dict[str, int], key: str) -> Shown:
    total = sum(counts.values())
    n = counts.get(key, 0)
    return Shown(n, f"{n} ({n / total:.1%})" if total else "0")


def lfd_table(results: dict) -> Table:
    """Demonstrations, CV accuracy and label counts, ours and the paper's."""
    lfd = results["lfd"]
    paper = paper_activity(results)

    def theirs(value):
        return value if paper else None

    rows = [
        ("demonstrations", lfd["n_demonstrations"], theirs(PAPER_LFD["n_demonstrations"])),
        ("usable demonstrations", lfd["n_usable"], theirs(PAPER_LFD["n_usable"])),
        ("demonstrators", lfd["n_demonstrators"], theirs(PAPER_LFD["n_demonstrators"])),
        (f"CART {lfd.get('folds', 10)}-fold CV accuracy", Shown(lfd["cv_accuracy"], PCT.format(lfd["cv_accuracy"])),
         theirs(Shown(PAPER_LFD["cv_accuracy"], PCT.format(PAPER_LFD["cv_accuracy"])))),
    ]
    for kind in ("speech", "movement"):
        for name in results["labels"][kind]:
            rows.append((f"{kind}: {name}", _share(results["labels"][kind], name), theirs(_share(PAPER_LABELS[kind], name))))
    columns = (Column("quantity", "quantity", left=True), Column("ours", "ours"), Column("paper", "paper", "the paper's Tables 1, 2 and 4"))
    return Table("Learning from demonstration: ours and the paper's", columns, tuple(rows),
                 note="Label counts are of the usable demonstrations." + ("" if paper else " " + _not_the_paper(results)))


def _not_the_paper(results: dict, users: bool = False) -> str:
    """Why a table's paper column is empty: the study is not of the paper's activity (and users)."""
    of = f"{PAPER_ACTIVITY} with its six users" if users else PAPER_ACTIVITY
    return f"The paper's numbers are of {of}, not of this study, so they are not shown."


def behavior_table(results: dict) -> Table:
    """Per-behavior true and false positive rates of the CART in 10-fold CV, ours and the paper's (Table 3)."""
    columns = (Column("behavior", "behavior", left=True), Column("tpr", "TPR", "true positive rate", fmt=PCT),
               Column("fpr", "FPR", "false positive rate", fmt=PCT), Column("paper_tpr", "paper TPR", "the paper's Table 3", fmt=PCT),
               Column("paper_fpr", "paper FPR", fmt=PCT))
    theirs = PAPER_TABLE_3 if paper_activity(results) else {}
    rows = tuple((b, r["tpr"], r["fpr"], theirs.get(b, {}).get("tpr"), theirs.get(b, {}).get("fpr"))
                 for b, r in results["lfd"]["per_behavior"].items())
    return Table(f"CART per behavior, {results['lfd'].get('folds', 10)}-fold cross-validation (Table 3)", columns, rows,
                 note="" if theirs else _not_the_paper(results))


# -- personalization ----------------------------------------------------------------------

def labels_name(results: dict, labels: str) -> str:
    """The set of labeled behaviors ``labels`` ("repo" or "all") of the study's ``results``, with its size.

    "all" is every labeled variant of every one of the activity's behaviors (81 for tea-making),
    the paper's premise; "repo" those the repository has a demonstration of.
    """
    if labels == "all":
        return f"all {results['labeled_behaviors']} labeled behaviors"
    return f"the repository's {results['available_labeled_behaviors']} labeled behaviors"


def _labels_note(results: dict) -> str:
    return (f"repo: the repository's labeled behaviors ({results['available_labeled_behaviors']}); "
            f"all: all {results['labeled_behaviors']} (the paper's premise)")


RUNS = (
    ("learner", None, "repo"),
    ("learner_all_labels", None, "all"),
    (None, "paper", "repo"),
    ("all_labels", "paper", "all"),
    ("ablation_lambda0_all_labels", "paper λ=0", "all"),
    ("shared_labels", "shared", "repo"),
    ("shared_labels_all_labels", "shared", "all"),
)
"""The study's learning runs: ``results`` key (``None``: its top level), learner (``None``: the
headline's, named in the results) and the set of labeled behaviors."""


def study_runs(results: dict) -> list[tuple[str, str, dict]]:
    """``(learner, labels, run)`` of every learning run in the study's results, the headline first."""
    runs = []
    for key, learner, labels in RUNS:
        if key is None:
            runs.append((learner, labels, results))
        elif key in results:
            runs.append((learner or results[key]["name"], labels, results[key]))
    return runs


def _bound(v: Speedup) -> str:
    return ">=" if v.lower_bound else ("<=" if v.upper_bound else "")


def _both_at_0(v: Speedup) -> bool:
    """Both methods converged at episode 0 for every user: no ratio (0 over 1)."""
    return v.ratio is None and tuple(v.convergence_mean) == (0.0, 0.0)


def _ratio(v: Speedup | None) -> Shown:
    if v is not None and _both_at_0(v):
        return Shown(None, "both at 0")
    if v is None or not v.known:
        return Shown(None, "n/a")
    return Shown(v.ratio, f"{_bound(v)}{v.ratio:.1f}x")


def headline_table(results: dict) -> Table:
    """Episodes to converge, LfD+RL against RL-only, for every learner and set of labels, beside the paper's."""
    rows = []
    paper_rows = paper_users(results)
    for learner, labels, run in study_runs(results):
        summary, speedup = summary_rows(run["summary"]), speedups_from_dict(run["speedup"])
        by = {(s.method, s.compliance): s for s in summary}
        for c in sorted({s.compliance for s in summary}, reverse=True):
            fast, slow = by.get(("lfd_rl", c)), by.get(("rl_only", c))
            if fast is None or slow is None:
                continue
            p_fast, p_slow = PAPER_PERSONALIZATION.get(("lfd_rl", c)), PAPER_PERSONALIZATION.get(("rl_only", c))
            paper = Shown(None, "-") if not (paper_rows and p_fast and p_slow) else Shown(
                [p_fast["convergence_episode"], p_slow["convergence_episode"]],
                f"{p_fast['convergence_episode']} vs {p_slow['convergence_episode']}")
            rows.append((learner, labels, c, _convergence(fast), _convergence(slow), _ratio(speedup.get(c)),
                         f"{fast.converged_users}/{fast.users}, {slow.converged_users}/{slow.users}", paper))
    columns = (
        Column("learner", "learner", "pooled: the product's default; paper: the paper's Q-learning with UCB "
               "(λ=0: no exploration bonus); shared: session 2's shared labels", left=True),
        Column("labels", "labels", _labels_note(results), left=True), COMPLIANCE,
        Column("lfd_rl", "LfD+RL", "episode of convergence, mean over users ('>=': some never converged)"),
        Column("rl_only", "RL-only"),
        Column("ratio", "ratio", "how many times faster LfD+RL converges (n/a: neither converged for every "
               "user; 'both at 0': both at episode 0; LfD+RL counts as at least one episode)"),
        Column("converged_users", "users", "users converged, LfD+RL, RL-only", left=True),
        Column("paper", "paper", "the paper's LfD+RL vs RL-only (its learner, all labels)", left=True),
    )
    return Table("Headline: episodes until LfD+RL and RL-only converge, ours and the paper's", columns, tuple(rows),
                 note="" if paper_rows else _not_the_paper(results, users=True))


def cost_table(learner: str, labels: str, summary: list[SummaryRow], legend: bool = True, paper: bool = True) -> Table:
    """What learning costs one learner with one set of labeled behaviors: convergence, first episode, lapses, returns.

    ``labels`` names the set in the title (:func:`labels_name`); ``paper``: whether the study is
    of the paper's activity and users (:func:`~.paper.paper_users`), so its numbers are shown.
    """
    rows = []
    for s in summary:
        theirs = PAPER_PERSONALIZATION.get((s.method, s.compliance), {}) if paper else {}
        greedy = s.policy_convergence_mean
        rows.append((*_common(s), s.first_episode_steps, theirs.get("first_episode_steps"), s.undesirable_before_convergence,
                     s.final_return, s.optimal_return,
                     Shown(greedy, f"{'' if s.policy_converged_users == s.users else '>='}{greedy:.0f}")))
    columns = (METHOD, COMPLIANCE, CONVERGED, RANGE, STEPS,
               Column("paper_first_episode_steps", "paper", "the paper's first-episode steps"), UNDESIRABLE,
               Column("final_return", "last-20", "mean return of the last 20 episodes", fmt="{:.2f}"), OPTIMUM,
               Column("policy_convergence_mean", "greedy", "episode from which the greedy policy is optimal"))
    return Table(f"The {learner} learner, {labels}: what learning costs", columns, tuple(rows), quiet=not legend)


def unfinishable_table(results: dict) -> Table | None:
    """The users a study could not finish with, left out of its learning runs (``None``: there were none)."""
    cases = results.get("unfinishable_users") or []
    if not cases:
        return None
    columns = (Column("user", "user", left=True), COMPLIANCE,
               Column("step", "step", "where the user gets stuck", left=True),
               Column("functioning", "functioning", "the user's functioning state there", left=True),
               Column("behavior", "behavior", "the behavior that would help there", left=True),
               Column("labels", "labels", "its labels that help this user: no usable demonstration has them",
                      left=True))
    rows = tuple((c["user"], c["compliance"], c.get("step"), c.get("functioning"), c.get("behavior"),
                  f"{c['speech']}, {c['movement']}" if "speech" in c else c["message"]) for c in cases)
    ran = ", ".join(dict.fromkeys(r["user"] for r in results["personalization"]))
    return Table("Users the study cannot finish with: left out, the others ran", columns, rows,
                 note="With the repository's labeled behaviors these users can get stuck where no behavior the robot "
                 f"can show helps, so they have no optimum to learn towards. The study ran {ran}. Demonstrate the "
                 "behavior with those labels, or use more demonstrations.")


def study_tables(results: dict) -> list[Table]:
    """Every table of ``assistlearn study``, the headline first (then the users it could not finish with)."""
    left_out = unfinishable_table(results)
    return [headline_table(results), *([left_out] if left_out else []), lfd_table(results), behavior_table(results),
            *(cost_table(learner, labels_name(results, labels), summary_rows(run["summary"]), legend=i == 0,
                         paper=paper_users(results))
              for i, (learner, labels, run) in enumerate(study_runs(results)))]


def personalize_table(summary: list[SummaryRow], title: str) -> Table:
    """The table of ``assistlearn personalize``: convergence, lapses and the final greedy policy's return."""
    columns = (METHOD, COMPLIANCE, CONVERGED, RANGE, USERS, STEPS, UNDESIRABLE,
               Column("undesirable_total", "total", "undesirable user states in the whole run", fmt="{:.0f}"),
               Column("greedy_return", "greedy", "exact return of the final greedy policy, mean over users", fmt="{:.2f}"),
               Column("last_phase_optimal_return", "optimum", "the optimum (of the last phase, for a drifting user)",
                      fmt="{:.2f}"))
    rows = tuple((*_common(s), f"{s.converged_users}/{s.users}", s.first_episode_steps, s.undesirable_before_convergence,
                  s.undesirable_total, s.greedy_return, s.last_phase_optimal_return) for s in summary)
    return Table(title, columns, rows)


def speedup_lines(speedup: dict[float, Speedup]) -> list[str]:
    """One sentence per compliance; bounds where a method did not converge for every user."""
    lines = []
    for c, v in speedup.items():
        where = f"at {c:.0%} compliance"
        if _both_at_0(v):
            lines.append(f"{where}: both methods converged at episode 0 for every user; no ratio")
        elif not v.known:
            fast, slow = v.converged_users
            lines.append(f"{where}: neither method converged for every user within the episodes run "
                         f"(LfD+RL {fast}/{v.users}, RL-only {slow}/{v.users}); no ratio")
        else:
            mark = _bound(v)
            lines.append(f"LfD+RL converges {mark}{' ' if mark else ''}{v.ratio:.1f}x faster than RL-only {where}")
    return lines
