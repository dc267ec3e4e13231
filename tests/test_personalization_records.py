"""Tests of the personalization records: learner, kind, greedy returns, undesirable states, a drifting user's phases."""

from __future__ import annotations

import json

import numpy as np
import pytest

from assistlearn.agents.candidates import GroundTruthProposer
from assistlearn.agents.learners import learner_config
from assistlearn.errors import TooLargeError
from assistlearn.experiments.cases import TABLE_MEMORY, UserCase, chunks, phase_budget
from assistlearn.experiments.personalization import PersonalizationConfig, run_learners
from assistlearn.experiments.records import GREEDY_EPISODES, UNDESIRABLE_EPISODES, PersonalizationRecord
from assistlearn.users import bundled_population, build_phases, load_profile
from assistlearn.users.mdp import table_bytes
from assistlearn.users.optimum import solve

EPISODES = 50
DRIFTER = """\
name: drifter
kind: drifting
preferred: {speech: assertive, movement: high}
drift:
  - from_episode: 25
    preferred: {speech: suggestive, movement: low}
    compliance: 0.9
  - from_episode: 400
    preferred: {speech: other, movement: low}
seed: 7
"""
"""Changes its labels and its compliance at episode 25 (the optimum drops), and again after the runs end."""

OLD_KEYS = {
    "method", "compliance", "user", "convergence_episode", "converged", "policy_convergence_episode",
    "policy_convergence_per_run", "first_episode_steps", "optimal_return", "optimal_return_std",
    "optimal_discounted_value", "tolerance", "undesirable_before_convergence", "steps_before_convergence",
    "final_return", "truncated_episodes", "n_runs", "n_episodes",
}
NEW_KEYS = {"learner", "kind", "greedy_return", "greedy_return_at", "optimal_at", "undesirable_total", "phases",
            "undesirable_at"}


@pytest.fixture(scope="module")
def drifter(tmp_path_factory):
    path = tmp_path_factory.mktemp("users") / "drifter.yaml"
    path.write_text(DRIFTER, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def results(tea, drifter):
    """The paper's learner and the limit on a global user, a paper user and the drifter, at full compliance."""
    users = (str(bundled_population() / "global-01.yaml"), "user1", str(drifter))
    config = PersonalizationConfig(users=users, compliances=(1.0,), n_runs=2, n_episodes=EPISODES, seed=4)
    learners = {name: learner_config(name) for name in ("paper", "limit")}
    return run_learners(tea, {"oracle_rl": GroundTruthProposer()}, learners, config)


def by_user(results, learner):
    return {r.user: r for r in results[learner].records}


def test_records_keep_todays_keys_and_add_the_new_ones(results):
    for learner, result in results.items():
        assert [r.user for r in result.records] == ["global-01", "user1", "drifter"]
        for r in result.records:
            d = r.to_dict()
            assert set(d) == OLD_KEYS | NEW_KEYS
            assert r.learner == learner and r.method == "oracle_rl"
            assert json.loads(json.dumps(d)) == d  # plain JSON, episode keys as strings
        assert {str(k) for k in result.curves} == {f"oracle_rl/1/{u}" for u in ("global-01", "user1", "drifter")}
        assert result.config["learner_name"] == learner
    kinds = {u: r.kind for u, r in by_user(results, "paper").items()}
    assert kinds == {"global-01": "global", "user1": None, "drifter": "drifting"}


def test_greedy_returns_never_beat_the_optimum(results):
    for result in results.values():
        for r in result.records:
            assert set(r.greedy_return_at) == set(r.optimal_at) == {e for e in GREEDY_EPISODES if e < EPISODES}
            for e, value in r.greedy_return_at.items():
                assert value <= r.optimal_at[e] + 1e-9, (r.learner, r.user, e)
            assert r.greedy_return <= r.phases[-1].optimal_return + 1e-9
            assert r.undesirable_total >= r.undesirable_before_convergence >= 0
            assert set(r.undesirable_at) == {e for e in UNDESIRABLE_EPISODES if e <= EPISODES}
            counts = [r.undesirable_at[e] for e in sorted(r.undesirable_at)]
            assert counts == sorted(counts) and counts[-1] <= r.undesirable_total  # the first e of all of them


def test_the_limit_learns_a_global_user_within_30_episodes(results):
    limit, paper = by_user(results, "limit"), by_user(results, "paper")
    assert limit["global-01"].greedy_return_at[30] >= 0.3
    assert limit["global-01"].undesirable_total < paper["global-01"].undesirable_total


def test_a_drifting_user_has_each_phase_with_its_optimum_and_recovery(results, tea, drifter):
    phases = build_phases(tea, load_profile(drifter), 1.0)
    optima = [solve(p.model) for p in phases[:2]]  # the third starts after the runs end
    for learner in results:
        r = by_user(results, learner)["drifter"]
        assert [p.from_episode for p in r.phases] == [0, 25]
        for got, want in zip(r.phases, optima):
            assert got.optimal_return == pytest.approx(want.expected_return, abs=1e-12)
            assert got.optimal_return_std == pytest.approx(want.return_std, abs=1e-12)
            assert got.recovery_episodes is None or 0 <= got.recovery_episodes < 25
        # The first phase is the convergence; the optimum after 30 episodes is the second phase's.
        assert r.phases[0].recovery_episodes == r.convergence_episode
        assert r.optimal_return == pytest.approx(1.0) and r.optimal_at == {10: 1.0, 30: optima[1].expected_return}
        assert optima[1].expected_return < 0.9
    # The limit is told the change: it recovers.
    assert by_user(results, "limit")["drifter"].phases[1].recovery_episodes is not None
    plain = by_user(results, "paper")["user1"]
    assert len(plain.phases) == 1 and plain.phases[0].recovery_episodes == plain.convergence_episode


def test_the_same_runs_for_every_learner_and_in_chunks(tea, drifter, results, monkeypatch):
    """Paired seeds: a learner alone, with the users met one at a time, gives the same records."""
    import assistlearn.experiments.personalization as personalization

    monkeypatch.setattr(personalization, "chunks", lambda cases: chunks(cases, budget=1))
    config = PersonalizationConfig(users=(str(bundled_population() / "global-01.yaml"), "user1", str(drifter)),
                                   compliances=(1.0,), n_runs=2, n_episodes=EPISODES, seed=4)
    alone = run_learners(tea, {"oracle_rl": GroundTruthProposer()}, {"limit": learner_config("limit")}, config)
    assert alone["limit"].records == results["limit"].records
    assert alone["limit"].curves == results["limit"].curves


def test_chunks_hold_at_most_a_budget_of_phases_the_first_fewer(tea, drifter):
    one = UserCase.build(tea, load_profile("user1"), 0, 0, 1.0, EPISODES)
    two = UserCase.build(tea, load_profile(drifter), 1, 0, 1.0, EPISODES)
    sizes = [[len(c.phases) for c in chunk] for chunk in chunks([one, two, one, one, two, one], budget=4, first=2)]
    assert sizes == [[1], [2, 1, 1], [2, 1]]
    assert [len(chunk) for chunk in chunks([one] * 3, budget=1)] == [1, 1, 1]


def _long_activity(tmp_path, n_steps: int, n_behaviors: int):
    from assistlearn.activities import load_activity

    behaviors = "".join(f"  - {{id: b{i}, name: B{i}}}\n" for i in range(n_behaviors))
    steps = "".join(f"  - {{id: s{k}, behavior: b{k % n_behaviors}, action: do {k}}}\n" for k in range(n_steps))
    path = tmp_path / f"long-{n_steps}.yaml"
    path.write_text(f"name: long\nbehaviors:\n{behaviors}steps:\n{steps}assistance:\n  - when: {{}}\n"
                    "    behavior: step\nstart: {step: s0, functioning: focused, activity: idle}\n", encoding="utf-8")
    return load_activity(path)


def test_chunks_of_a_longer_activity_hold_fewer_phases(tea, tmp_path):
    # Tables grow with the square of the steps: 16 phases of 40 steps x 12 behaviors would take 14 GB.
    assert phase_budget(tea) == 16
    long = _long_activity(tmp_path, 40, 12)
    assert phase_budget(long) * table_bytes(long) <= TABLE_MEMORY < 2 * phase_budget(long) * table_bytes(long)
    cases = [UserCase.build(long, load_profile("user1"), i, 0, 1.0, EPISODES) for i in range(3)]
    assert [len(chunk) for chunk in chunks(cases)] == [1, 1, 1]


def test_an_activity_whose_tables_cannot_fit_is_refused_before_it_runs(tmp_path):
    huge = _long_activity(tmp_path, 2000, 9)  # 1.6 TB of tables for one user
    with pytest.raises(TooLargeError, match="fewer steps or behaviors"):
        PersonalizationConfig(users=("user1",), n_runs=1, n_episodes=20).check_memory(2, "this run", huge)


def test_a_case_keeps_only_the_phases_the_runs_meet(tea, drifter):
    profile = load_profile(drifter)
    assert [p.from_episode for p in UserCase.build(tea, profile, 0, 0, 1.0, 500).phases] == [0, 25, 400]
    assert [p.from_episode for p in UserCase.build(tea, profile, 0, 0, 1.0, 25).phases] == [0]
    case = UserCase.build(tea, profile, 0, 0, 1.0, 100)
    assert case.phase_ends(100) == [25, 100] and [case.phase_at(e) for e in (0, 24, 25, 100)] == [0, 0, 1, 1]


def test_record_to_dict_writes_episode_keys_as_strings():
    record = PersonalizationRecord(
        method="lfd_rl", learner="pooled", compliance=1.0, user="u", kind=None, convergence_episode=None,
        converged=False, policy_convergence_episode=None, policy_convergence_per_run=[None], first_episode_steps=1.0,
        optimal_return=1.0, optimal_return_std=0.0, optimal_discounted_value=0.5, tolerance=0.05,
        undesirable_before_convergence=1.0, undesirable_total=2.0, steps_before_convergence=3.0, final_return=0.5,
        greedy_return=np.float64(0.25), greedy_return_at={10: 0.5}, optimal_at={10: 1.0}, undesirable_at={1: 2.0},
        phases=(), truncated_episodes=0, n_runs=1, n_episodes=20,
    )
    d = record.to_dict()
    assert d["greedy_return_at"] == {"10": 0.5} and d["optimal_at"] == {"10": 1.0} and d["phases"] == []
    assert d["undesirable_at"] == {"1": 2.0} and PersonalizationRecord.from_dict(d) == record
    old = {k: v for k, v in d.items() if k != "undesirable_at"}  # a record written before session 17
    assert PersonalizationRecord.from_dict(old).undesirable_at == {}
    assert set(d) == OLD_KEYS | NEW_KEYS
    assert PersonalizationRecord.from_dict(d) == record


def test_records_read_back_equal_from_their_json(results):
    """``from_dict`` is ``to_dict``'s inverse, also through JSON (episode keys as strings there)."""
    records = [r for result in results.values() for r in result.records]
    assert any(len(r.phases) > 1 for r in records) and any(r.kind is None for r in records)
    for r in records:
        assert PersonalizationRecord.from_dict(r.to_dict()) == r
        assert PersonalizationRecord.from_dict(json.loads(json.dumps(r.to_dict()))) == r
