"""Tests of the idealised searcher (``compare-learners --ideal``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from assistlearn.experiments.cases import build_cases, solve_case
from assistlearn.experiments.compare_report import NO_KIND
from assistlearn.experiments.ideal import ideal_search, ideal_table
from assistlearn.users import bundled_population, load_profile
from cli_support import assert_ok, run

POPULATION = bundled_population()
HORIZON = 10_000


def _solved(tea, profile, compliance, n_episodes=40, groups=True):
    case = build_cases(tea, [profile], [compliance], n_episodes)[0]
    mask = np.ones((tea.n_states, tea.n_actions), dtype=bool)
    return solve_case(case, 0.8, mask, with_groups=groups)


def _profile(tmp_path, text):
    path = tmp_path / "user.yaml"
    path.write_text(text, encoding="utf-8")
    return load_profile(path)


def test_a_compliant_user_is_found_within_the_first_episodes(tea):
    # At full compliance the preferred labels help at their first showing: each group
    # needs at most nine tries, so after ten episodes the searcher is at the optimum.
    for name in ("global-01", "by-step-01", "mixed-01"):
        solved = _solved(tea, load_profile(POPULATION / f"{name}.yaml"), 1.0)
        record = ideal_search(solved, 3, 0, (10, 30), HORIZON)
        assert record.optimal_at[10] == pytest.approx(1.0)
        assert record.greedy_return_at[10] == pytest.approx(1.0), name
        assert record.kind == name.split("-0")[0] and record.compliance == 1.0
        assert 0 < record.undesirable_at[10] == record.undesirable_at[30]  # no lapse once found


def test_a_half_matching_label_does_not_mislead_it(tea, tmp_path):
    profile = _profile(tmp_path, "name: half\npreferred: {speech: assertive, movement: high}\n"
                                 "partial_success: {speech_only: 0.9, movement_only: 0.9}\nseed: 3\n")
    record = ideal_search(_solved(tea, profile, 1.0), 3, 1, (10,), HORIZON)
    assert record.greedy_return_at[10] == pytest.approx(record.optimal_at[10])


def test_after_a_change_it_searches_afresh(tea, tmp_path):
    # Measured in a phase it has not met yet (the change comes at episode 10), it knows
    # nothing of the new labels; 20 episodes later it has found them.
    profile = _profile(tmp_path, "name: d\nkind: drifting\npreferred: {speech: assertive, movement: high}\n"
                                 "drift:\n  - {from_episode: 10, preferred: {speech: suggestive, movement: low}}\nseed: 5\n")
    solved = _solved(tea, profile, 1.0)
    record = ideal_search(solved, 4, 2, (10, 30), HORIZON)
    assert record.optimal_at[10] == record.optimal_at[30] == pytest.approx(1.0)
    assert record.greedy_return_at[10] < 0.99
    assert record.greedy_return_at[30] == pytest.approx(1.0)


def test_runs_are_seeded_and_need_the_groups(tea):
    profile = load_profile(POPULATION / "by-functioning-02.yaml")
    first = ideal_search(_solved(tea, profile, 0.9), 2, 7, (10,), HORIZON)
    assert ideal_search(_solved(tea, profile, 0.9), 2, 7, (10,), HORIZON) == first
    assert ideal_search(_solved(tea, profile, 0.9), 2, 7, (), HORIZON).greedy_return_at == {}
    with pytest.raises(ValueError, match="preference groups"):
        ideal_search(_solved(tea, profile, 0.9, groups=False), 1, 0, (10,), HORIZON)


def test_compare_learners_ideal_prints_and_writes_it(tmp_path):
    users = ",".join(str(POPULATION / f) for f in ("global-01.yaml", "graded-01.yaml"))
    out = tmp_path / "compare"
    result = run("compare-learners", "--population", users, "--learners", "pooled", "--compliance", "1.0",
                 "--episodes", 40, "--runs", 1, "--ideal", "--out", out)
    assert_ok(result)
    data = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    assert data["config"]["ideal"] is True
    assert [(r["user"], r["compliance"], sorted(r["greedy_return_at"])) for r in data["ideal"]] == [
        ("global-01", 1.0, ["10", "30"]), ("graded-01", 1.0, ["10", "30"])]
    assert "users within 0.1 after 10 episodes" in result.stdout and "ideal" in result.stdout
    page = (out / "compare.html").read_text(encoding="utf-8")
    assert "users within 0.1 after 30 episodes" in page and "idealised searcher" in page
    assert max(len(line) for line in result.stdout.splitlines()) <= 80, result.stdout
    without = run("compare-learners", "--population", users, "--learners", "pooled", "--compliance", "1.0",
                  "--episodes", 20, "--runs", 1, "--out", tmp_path / "plain")
    assert_ok(without)
    assert "ideal" not in json.loads((tmp_path / "plain" / "compare.json").read_text(encoding="utf-8"))


def test_table_counts_users_within_the_tolerance(tea):
    from assistlearn.experiments.compare_report import KindSummary
    from assistlearn.experiments.ideal import IdealRecord

    records = [IdealRecord(user, kind, c, {10: g}, {10: o}, {10: 0.0}) for user, kind, c, g, o in (
        ("a", "global", 0.9, 0.40, 0.47), ("b", "global", 0.9, 0.2, 0.47), ("c", None, 0.9, 0.47, 0.47),
        ("d", "global", 1.0, 1.0, 1.0))]
    summary = KindSummary("pooled", 0.9, "global", 2, 2, 1.0, {10: 0.3}, 0.47, {10: 1}, 0.0, 0.0, None, None, 0, 0)
    header, rows = ideal_table(records, [summary], 0.9, 10)
    assert header == ("kind", "ideal", "pooled")
    assert rows == [("global", "1/2", "1/2"), (NO_KIND, "1/1", "-")]
