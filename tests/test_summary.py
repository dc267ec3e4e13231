"""The summary of a personalization run and its speedups, and the curves' keys: typed records whose
dicts are ``results.json``'s and ``curves.json``'s, read back equal."""

from __future__ import annotations

import json
import re

import pytest
from records_support import make_record, phase

from assistlearn.experiments.records import Curve, CurveKey, PersonalizationRecord, curves_to_dict, read_curves
from assistlearn.experiments.summary import (
    Speedup,
    SummaryRow,
    speedups,
    speedups_from_dict,
    speedups_to_dict,
    summarize,
    summary_rows,
)
from assistlearn.experiments.paper import PAPER_USERS, paper_users
from assistlearn.experiments.tables import behavior_table, cost_table, headline_table, lfd_table, speedup_lines
from assistlearn.lfd import PAPER_TABLE_3


def _record(method: str, user: str, compliance: float, converged_at: int | None) -> PersonalizationRecord:
    return make_record(method=method, user=user, compliance=compliance, convergence_episode=converged_at,
                       policy_convergence_episode=converged_at, undesirable_before_convergence=2.0,
                       undesirable_total=3.0, optimal_return=0.6, phases=(phase(0, 0.6, converged_at),))


RECORDS = [_record("lfd_rl", "u1", 1.0, 2), _record("lfd_rl", "u2", 1.0, 4), _record("rl_only", "u1", 1.0, 30),
           _record("rl_only", "u2", 1.0, None), _record("lfd_rl", "u1", 0.9, None), _record("rl_only", "u1", 0.9, None)]


def test_summary_known_answers():
    rows = summarize(RECORDS)
    assert [(r.method, r.compliance) for r in rows] == [("lfd_rl", 1.0), ("lfd_rl", 0.9), ("rl_only", 1.0),
                                                        ("rl_only", 0.9)]
    lfd, rl = rows[0], rows[2]
    assert (lfd.convergence_mean, lfd.convergence_min, lfd.convergence_max, lfd.all_converged) == (3.0, 2, 4, True)
    assert (rl.convergence_mean, rl.converged_users, rl.all_converged) == (65.0, 1, False)  # never: the 100 run
    assert rl.policy_converged_users == 1 and rl.policy_convergence_mean == 65.0


def test_speedups_known_answers():
    by = speedups(summarize(RECORDS), "lfd_rl")
    assert by[1.0] == Speedup(1.0, 65.0 / 3.0, lower_bound=True, upper_bound=False, converged_users=(2, 1), users=2,
                              convergence_mean=(3.0, 65.0))
    assert by[1.0].known and not by[0.9].known  # neither converged at 90%: no ratio to tell
    assert by[0.9].ratio is None  # not 100 / 100, two lower bounds


def test_both_methods_converged_at_episode_0_have_no_ratio_to_tell():
    # 0 over 1 is no 0.0x; LfD+RL at episode 0 still took the first episode: RL-only's episodes over 1.
    records = [_record("lfd_rl", "u1", 1.0, 0), _record("rl_only", "u1", 1.0, 0),
               _record("lfd_rl", "u1", 0.9, 0), _record("rl_only", "u1", 0.9, None),
               _record("lfd_rl", "u1", 0.8, 0), _record("lfd_rl", "u2", 0.8, 1), _record("rl_only", "u1", 0.8, 30),
               _record("rl_only", "u2", 0.8, 30)]
    by = speedups(summarize(records), "lfd_rl")
    assert by[1.0].ratio is None and not by[1.0].known
    assert by[0.9].ratio == 100.0 and by[0.9].lower_bound  # RL-only never converged: at least 100 / 1
    assert by[0.8].ratio == 30.0  # 30 over a mean of 0.5 episodes, counted as one
    written = json.loads(json.dumps(speedups_to_dict(by)))
    assert written["1"]["ratio"] is None and written["1"]["convergence_mean"] == [0.0, 0.0]
    assert speedups_from_dict(written) == by
    lines = speedup_lines(by)
    assert lines[0] == "at 100% compliance: both methods converged at episode 0 for every user; no ratio"
    assert lines[1] == "LfD+RL converges >= 100.0x faster than RL-only at 90% compliance"
    assert lines[2] == "LfD+RL converges 30.0x faster than RL-only at 80% compliance"
    results = {"summary": [r.to_dict() for r in summarize(records)], "speedup": written, "available_labeled_behaviors": 5,
               "labeled_behaviors": 18}
    ratios = [row["ratio"] for row in headline_table(results).to_dict()["rows"]]
    assert ratios == [None, 100.0, 30.0]
    shown = headline_table(results).to_text(80)
    assert "both at 0" in shown and not re.search(r"\s0\.0x", shown)
    del written["1"]["convergence_mean"]  # a results.json written before it was kept still reads
    assert speedups_from_dict(written)[1.0].ratio is None


def test_summary_and_speedups_read_back_as_results_json_holds_them():
    rows = summarize(RECORDS)
    written = json.loads(json.dumps([r.to_dict() for r in rows]))
    assert summary_rows(written) == rows
    assert set(written[0]) == {
        "method", "compliance", "users", "converged_users", "convergence_mean", "convergence_min", "convergence_max",
        "first_episode_steps", "policy_converged_users", "policy_convergence_mean", "undesirable_before_convergence",
        "undesirable_total", "final_return", "greedy_return", "last_phase_optimal_return", "optimal_return"}
    speed = speedups(rows, "lfd_rl")
    written = json.loads(json.dumps(speedups_to_dict(speed)))
    assert set(written) == {"1", "0.9"}  # by compliance, as results.json had them before the records were typed
    assert written["1"] == {"ratio": 65.0 / 3.0, "lower_bound": True, "upper_bound": False, "converged_users": [2, 1],
                            "users": 2, "convergence_mean": [3.0, 65.0]}
    assert speedups_from_dict(written) == speed
    assert SummaryRow.from_dict({**rows[0].to_dict(), "added_later": 1}) == rows[0]  # newer keys do not break it


@pytest.mark.parametrize("key, text", [
    (CurveKey("lfd_rl", 1.0, "user1"), "lfd_rl/1/user1"),
    (CurveKey("rl_only", 0.9, "profiles/odd.yaml"), "rl_only/0.9/profiles/odd.yaml"),  # a user's name may hold '/'
    (CurveKey("lfd_rl", 0.123456789, "u"), "lfd_rl/0.123457/u"),
])  # fmt: skip
def test_a_curve_key_is_written_as_before_and_read_back_equal(key, text):
    assert str(key) == text and CurveKey.parse(text) == key
    curves = {key: Curve([0.5, 1.0], [10.0, 8.0])}
    written = json.loads(json.dumps(curves_to_dict(curves)))
    assert written == {text: {"returns": [0.5, 1.0], "steps": [10.0, 8.0]}}
    assert read_curves(written) == curves


def test_rl_only_at_episode_0_and_lfd_rl_later_is_a_ratio_not_none():
    # Only both at episode 0 has no ratio; RL-only first is a ratio below 1 (its episode 0 counted as one).
    records = [_record("lfd_rl", "u1", 1.0, 4), _record("rl_only", "u1", 1.0, 0)]
    assert speedups(summarize(records), "lfd_rl")[1.0].ratio == 0.25


def test_two_methods_both_within_the_first_episode_are_equally_fast():
    # Means of 1/3 and 1/3 (one user of three at episode 1), or 0 and 1/2: each counted as one episode, 1x
    # (the floor on the fast method alone made equal methods 0.3x).
    records = [_record(m, u, 1.0, 1 if u == "u1" else 0) for m in ("lfd_rl", "rl_only") for u in ("u1", "u2", "u3")]
    records += [_record("lfd_rl", "u1", 0.9, 0), _record("lfd_rl", "u2", 0.9, 0),
                _record("rl_only", "u1", 0.9, 1), _record("rl_only", "u2", 0.9, 0)]
    by = speedups(summarize(records), "lfd_rl")
    assert by[1.0].convergence_mean == pytest.approx((1 / 3, 1 / 3)) and by[1.0].ratio == 1.0
    assert by[0.9].ratio == 1.0


@pytest.mark.parametrize("activity, users, shown", [
    ("tea-making", list(PAPER_USERS), True),
    ("tea-making", ["user1", "mine.yaml"], False),  # the paper's activity, other users: its LfD numbers only
    ("laundry", list(PAPER_USERS), False),
])
def test_the_paper_columns_hold_the_papers_numbers_only_for_its_activity_and_users(activity, users, shown):
    rows = summarize(RECORDS)
    results = {"activity": activity, "config": {"users": users}, "summary": [r.to_dict() for r in rows],
               "speedup": speedups_to_dict(speedups(rows, "lfd_rl")), "available_labeled_behaviors": 5,
               "labeled_behaviors": 18,
               "lfd": {"n_demonstrations": 40, "n_usable": 38, "n_demonstrators": 3, "cv_accuracy": 0.9,
                       "per_behavior": {"remind": {"tpr": 0.9, "fpr": 0.01}}},
               "labels": {"speech": {"assertive": 20, "suggestive": 18}, "movement": {"low": 38}}}
    headline = headline_table(results)
    papers = [row["paper"] for row in headline.to_dict()["rows"]]
    assert papers == ([[10, 78], [30, 251]] if shown else [None, None])
    assert ("not shown" in headline.note) != shown
    cost = cost_table("pooled", "all", rows, paper=paper_users(results)).to_dict()["rows"]
    assert [r["paper_first_episode_steps"] for r in cost] == ([53, 57, 676, 1203] if shown else [None] * 4)
    lfd = [row["paper"] for row in lfd_table(results).to_dict()["rows"]]
    tpr = [row["paper_tpr"] for row in behavior_table(results).to_dict()["rows"]]
    if activity == "tea-making":  # the paper's demonstrations, labels and Table 3 are of tea-making, whoever the users
        assert lfd[:3] == [255, 233, 15] and tpr == [PAPER_TABLE_3["remind"]["tpr"]]
    else:
        assert lfd == [None] * len(lfd) and tpr == [None]
        assert "not shown" in lfd_table(results).note and "not shown" in behavior_table(results).note
