"""The report's "Per user" section and Figure 9 show the headline (pooled) learner first, then the
paper's, each named with its labeled behaviors.

They read the study that ``conftest.study`` runs once per session (``study --episodes 30 --runs 1``).
"""

from __future__ import annotations

import html
import re

SHORT = {"lfd_rl": "LfD+RL", "rl_only": "RL-only"}


def _section(page: str, start: str, end: str) -> str:
    return page[page.index(f"<h2 id='{start}'>"):page.index(f"<h2 id='{end}'>")]


def _tables(section: str) -> list[tuple[str, list[tuple[str, ...]]]]:
    """(caption, rows of cell texts) of every table of a section."""
    out = []
    for caption, body in re.findall(r"<caption>(.*?)</caption>.*?<tbody>(.*?)</tbody>", section):
        rows = [tuple(html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row))
                for row in re.findall(r"<tr>(.*?)</tr>", body)]
        out.append((html.unescape(caption), rows))
    return out


def _expected(records: list[dict]) -> list[tuple[str, str, str]]:
    """(method, user, convergence) of each record as the per-user table shows them."""
    return [(SHORT[r["method"]], r["user"], "-" if r["convergence_episode"] is None else str(r["convergence_episode"]))
            for r in records]


def test_per_user_shows_the_headline_learner_first_then_the_papers(study) -> None:
    out, _, results = study
    page = (out / "report.html").read_text(encoding="utf-8")
    name, repo = results["learner"]["name"], f"the repository's {results['available_labeled_behaviors']} labeled behaviors"
    assert name == "pooled"
    tables = _tables(_section(page, "per-user", "files"))
    assert [caption for caption, _ in tables] == [
        f"The pooled learner, {repo}, per user ('-': not converged within the run)",
        f"The paper's learner, {repo}, per user ('-': not converged within the run)",
    ]
    for (_, rows), records in zip(tables, (results["learner"]["personalization"], results["personalization"])):
        assert [(r[0], r[2], r[3]) for r in rows] == _expected(records)
    assert results["learner"]["personalization"] != results["personalization"]  # two learners, two tables


def test_figure9_shows_the_headline_learner_first(study) -> None:
    out, _, results = study
    page = (out / "report.html").read_text(encoding="utf-8")
    repo = f"the repository's {results['available_labeled_behaviors']} labeled behaviors"
    captions = [html.unescape(c) for c in re.findall(r"<figcaption>(.*?)</figcaption>", _section(page, "personalization", "per-user"))]
    nine = [c for c in captions if c.startswith("Figure 9")]
    assert nine == [f"Figure 9, the pooled learner, {repo}: steps per episode (log scale).",
                    f"Figure 9, the paper's learner, {repo}: steps per episode (log scale)."]
    assert results["files"]["figure9_pooled"] == "figures/figure9_pooled.png"
    assert (out / "figures" / "figure9_pooled.png").read_bytes() != (out / "figures" / "figure9_steps.png").read_bytes()
