"""Tests of assistlearn.experiments.compare_report: summaries per kind of user, the figure, the page."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from records_support import make_record, phase

from assistlearn.experiments.compare_report import (
    COMPARE_LEGEND,
    NO_KIND,
    KindSummary,
    compare_columns,
    compare_table,
    compare_table_header,
    compare_table_rows,
    plot_compare,
    render_compare_html,
    summarize_kinds,
)
from assistlearn._tables import Table
from assistlearn.experiments.convergence import ConvergenceCriterion
from assistlearn.users.schema import KIND_PATTERN

WINDOW = ConvergenceCriterion().window


def record(learner, user, kind, greedy, *, compliance=1.0, conv=None, optimum=1.0, bad=(0.0, 0.0), phases=None,
           n_episodes=200):
    return make_record(learner=learner, compliance=compliance, user=user, kind=kind, convergence_episode=conv,
                       n_episodes=n_episodes, greedy_return_at=greedy, optimal_return=optimum,
                       undesirable_before_convergence=bad[0], undesirable_total=bad[1],
                       phases=phases or (phase(0, optimum, conv),))


def drifting_phases(recovery):
    """A first phase (optimum 1.0) and a change at episode 100 (optimum 0.5) recovered after ``recovery``."""
    return (phase(0, 1.0, 999), phase(100, 0.5, recovery))  # the first is ignored: not a change


@pytest.fixture
def records():
    return [
        # global: one user converges at 12, the other never (counts as 200).
        record("paper", "global-01", "global", {10: 0.5, 30: 0.95, 100: 1.0}, conv=12, bad=(4.0, 10.0)),
        record("paper", "global-02", "global", {10: -4000.0, 30: 0.85, 100: 0.92}, bad=(30.0, 50.0)),
        record("shared", "global-01", "global", {10: 1.0, 30: 1.0, 100: 1.0}, conv=1, bad=(1.0, 2.0)),
        record("shared", "global-02", "global", {10: 0.95, 30: 1.0, 100: 1.0}, conv=3, bad=(3.0, 4.0)),
        # drifting: the greedy return after 100 episodes is judged against the new optimum 0.5.
        record("paper", "drifting-01", "drifting", {10: 0.9, 30: 1.0, 150: 0.45}, conv=20, phases=drifting_phases(30)),
        record("paper", "drifting-02", "drifting", {10: 0.8, 30: 1.0, 150: 0.9}, conv=25, phases=drifting_phases(None)),
        # a user outside the population, and a kind whose name needs escaping.
        record("paper", "user1", None, {10: 1.0, 30: 1.0, 100: 1.0}, conv=0),
        record("paper", "odd-01", "<odd>", {10: 1.0, 30: 1.0, 100: 1.0}, conv=0, compliance=0.9, optimum=0.47),
    ]


def by(summaries, learner, kind, compliance=1.0):
    (s,) = [s for s in summaries if (s.learner, s.kind, s.compliance) == (learner, kind, compliance)]
    return s


def test_summaries_per_learner_compliance_and_kind(records):
    summaries = summarize_kinds(records, WINDOW)
    assert [(s.compliance, s.kind, s.learner) for s in summaries] == [
        (1.0, "global", "paper"), (1.0, "global", "shared"), (1.0, "drifting", "paper"), (1.0, NO_KIND, "paper"),
        (0.9, "<odd>", "paper"),
    ]
    g = by(summaries, "paper", "global")
    assert (g.users, g.converged_users) == (2, 1)
    assert g.convergence_mean == pytest.approx((12 + 200) / 2)  # the non-converged user counts as 200: a lower bound
    assert g.greedy_return == pytest.approx({10: (0.5 - 4000.0) / 2, 30: 0.9, 100: 0.96})
    assert g.within_01 == {10: 0, 30: 1, 100: 2}  # 0.85 is not within 0.1 of 1.0, 0.92 is
    assert (g.undesirable_until_convergence, g.undesirable_total) == (17.0, 30.0)
    assert (g.phases, g.recovered_phases, g.recovery_mean, g.recovery_max) == (0, 0, None, None)
    assert g.optimal_return == 1.0
    assert g.shortfall(30) == pytest.approx(0.1)
    s = by(summaries, "shared", "global")
    assert (s.converged_users, s.convergence_mean, s.within_01) == (2, 2.0, {10: 2, 30: 2, 100: 2})


def test_drifting_users_are_judged_against_the_phase_in_effect(records):
    d = by(summarize_kinds(records, WINDOW), "paper", "drifting")
    assert d.greedy_return == pytest.approx({10: 0.85, 30: 1.0, 150: 0.675})
    assert d.optimal_at == {10: 1.0, 30: 1.0, 150: 0.5}
    assert d.within_01 == {10: 1, 30: 2, 150: 1}  # 0.45 is near the new optimum, 0.9 is not
    assert d.shortfall(150) == pytest.approx(0.5 - 0.675)
    # One change per user; the first phase's 999 is ignored; the unrecovered change counts
    # as its length, 200 - 100 episodes.
    assert (d.phases, d.recovered_phases) == (2, 1)
    assert d.recovery_mean == pytest.approx((30 + 100) / 2)
    assert d.recovery_max == 100


def test_a_change_too_late_to_measure_is_not_counted_as_never_recovered(records):
    # Changes at episodes 31 and 33 of 40: phases of 2 and 7 episodes, shorter than one window.
    late = (phase(0, 1.0, 5), phase(31, 0.5, None), phase(33, 0.8, None))
    short = record("paper", "drifting-03", "drifting", {10: 0.9, 30: 1.0}, conv=5, phases=late, n_episodes=40)
    d = by(summarize_kinds([short], WINDOW), "paper", "drifting")
    assert (d.phases, d.recovered_phases, d.unmeasured_phases, d.recovery_mean) == (0, 0, 2, None)
    (row,) = compare_table_rows([d], 1.0)
    assert row[-1] == "n/a" and "n/a: each change came less than one convergence window" in COMPARE_LEGEND
    # With one change measurable (at 100 of 200) beside them, only it is counted.
    both = by(summarize_kinds([short, records[5]], WINDOW), "paper", "drifting")
    assert (both.phases, both.recovered_phases, both.unmeasured_phases) == (1, 0, 2)


def test_episodes_missing_for_some_users_are_left_out_and_the_record_serializes(records):
    n = by(summarize_kinds(records, WINDOW), "paper", NO_KIND)
    assert n.users == 1 and n.kind == NO_KIND
    both = summarize_kinds([records[0], replace(records[1], greedy_return_at={10: 0.0, 30: 0.0})], WINDOW)
    assert set(both[0].greedy_return) == {10, 30}
    d = both[0].to_dict()
    assert set(d) >= set(KindSummary.__dataclass_fields__) and d["greedy_return"][10] == 0.25
    json.dumps(d)
    assert summarize_kinds([], WINDOW) == []


def test_terminal_table(records):
    summaries = summarize_kinds(records, WINDOW)
    header = compare_table_header(summaries, 1.0)
    assert header == ("kind", "learner", "conv", "G10", "G30", "G100", "G150", "opt", "ok30", "bad", "all", "recov")
    rows = compare_table_rows(summaries, 1.0)
    assert all(len(r) == len(header) for r in rows)
    assert rows[0] == ("global", "paper", ">=106", "-2000", "0.90", "0.96", "-", "1.00", "1/2", "17", "30", "-")
    assert rows[2][0] == "drifting" and rows[2][-1] == ">=65 1/2"
    text = compare_table(summaries, 1.0).to_text(80)
    assert max(map(len, text.splitlines())) <= 80, text
    assert [r[0] for r in compare_table_rows(summaries, 0.9)] == ["<odd>"]
    for h in ("conv", "G<n>", "opt", "ok<n>", "bad", "all", "recov"):
        assert f"{h}:" in COMPARE_LEGEND


LONG_KINDS = ["k" * 40, "by-step." + "x" * 32, "by-step." + "x" * 31 + "y", "A_1.b-" * 6 + "zz", "g" * 17, "a"]
"""Kinds as long as a profile's may be (40), two alike but for their last character, one of each
character a kind may hold, one just over the width the kind column shrinks to (16), one of one."""


def kind_column(text: str) -> list[str]:
    """The kinds of a table per kind as its text shows them, each row's wrapped pieces joined."""
    header, *body = text.splitlines()[1:]
    start = header.index("learner")
    kinds: list[str] = []
    for line in body:
        if line[start:].strip():  # a row's first line: its learner is there
            kinds.append("")
        kinds[-1] += line[:start].strip()
    return kinds


@settings(max_examples=40, deadline=None)
@given(st.lists(st.from_regex(KIND_PATTERN.replace("*$", "{0,39}").replace("^", r"\A") + r"\Z", fullmatch=True),
                min_size=1, max_size=4, unique=True))
def test_a_table_per_kind_fits_80_columns_whatever_the_kinds_and_json_keeps_them_whole(kinds):
    kinds = list(dict.fromkeys([*kinds, *LONG_KINDS]))
    records = [record(learner, f"u{i}", kind, {10: 0.5, 30: 1.0, 100: 1.0, 150: 1.0}, conv=12, bad=(12345.0, 99999.0),
                      phases=drifting_phases(30))
               for i, kind in enumerate(kinds) for learner in ("paper", "shared", "pooled")]
    summaries = summarize_kinds(records, WINDOW)
    table = compare_table(summaries, 1.0, "100% compliance, oracle_rl, 5 runs x 200 episodes", COMPARE_LEGEND)
    text = table.to_text(80)
    assert max(map(len, text.splitlines())) <= 80, text
    assert [r["kind"] for r in table.to_dict()["rows"]] == [k for k in kinds for _ in range(3)]
    assert kind_column(compare_table(summaries, 1.0).to_text(80)) == [k for k in kinds for _ in range(3)]
    ideal_header = ("kind", "ideal", "paper", "shared", "pooled")
    ideal = Table("ideal", compare_columns(ideal_header, left=1), tuple((k, "1/1", "0/1", "1/1", "1/1") for k in kinds))
    assert max(map(len, ideal.to_text(80).splitlines())) <= 80


def test_figure_and_page(records, tmp_path):
    summaries = summarize_kinds(records, WINDOW)
    figure = plot_compare(summaries, tmp_path / "fig" / "compare.png")
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = render_compare_html(summaries, figure, tmp_path / "compare.html", {"users": "5 <of 6>", "seed": 0})
    text = page.read_text(encoding="utf-8")
    assert "data:image/png;base64," in text and "src='compare.png'" not in text
    for name in ("global", "drifting", NO_KIND, "paper", "shared"):
        assert f"<td>{name}</td>" in text
    assert "&lt;odd&gt;" in text and "<odd>" not in text
    assert "5 &lt;of 6&gt;" in text
    assert text.count("<table>") == 2 and "100% compliance" in text and "90% compliance" in text
