"""Tests of ``assistlearn personalize`` and ``assistlearn compare-learners`` (in-process, small runs)."""

from __future__ import annotations

import json

import pytest

from assistlearn.agents.learners import DEFAULT_LEARNER, LEARNER_NAMES
from assistlearn.cli._experiment import LEARNER_HELP
from assistlearn.experiments.methods import LIMIT_METHOD
from assistlearn.users import bundled_population
from cli_support import assert_ok, assert_user_error, run

POPULATION = bundled_population()
DRIFTER = """\
name: drifter
kind: drifting
preferred: {speech: assertive, movement: high}
drift:
  - {from_episode: 20, preferred: {speech: suggestive, movement: low}, compliance: 0.9}
seed: 7
"""


@pytest.fixture
def drifter(tmp_path):
    path = tmp_path / "drifter.yaml"
    path.write_text(DRIFTER, encoding="utf-8")
    return path


def words(text: str) -> str:
    return " ".join(text.split())


def test_help_of_both_commands():
    for command, names in (("personalize", ("--users", "--compliance", "--learner", "--proposer", "--alpha-power")),
                           ("compare-learners", ("--population", "--learners", "--compliance", "--proposer"))):
        result = run(command, "--help")
        assert_ok(result)
        for name in names:
            assert name in result.stdout, (command, name)
        assert "--share-labels" not in result.stdout and "--tree" not in result.stdout
    assert "preference structure but not the labels" in words(run("compare-learners", "--help").stdout)
    # The help names the learners without importing them: it must keep up with them.
    for name in LEARNER_NAMES:
        assert f"{name} (" in LEARNER_HELP
    assert f"{DEFAULT_LEARNER} (pooled Bayesian evidence; the default learner)" in LEARNER_HELP


def test_personalize_two_users_one_drifting(tmp_path, drifter):
    out = tmp_path / "out"
    result = run("personalize", "--users", f"user1,{drifter}", "--compliance", "1.0", "--learner", "limit",
                 "--episodes", 40, "--runs", 1, "--out", out)
    assert_ok(result)
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert set(data) == {"config", "records", "curves", "summary", "speedup"}
    assert {(r["method"], r["user"]) for r in data["records"]} == {
        (m, u) for m in ("oracle_rl", "rl_only") for u in ("user1", "drifter")}
    for r in data["records"]:
        assert r["learner"] == "limit" and r["compliance"] == 1.0
        assert r["greedy_return"] <= r["phases"][-1]["optimal_return"] + 1e-9
    drift = next(r for r in data["records"] if r["user"] == "drifter" and r["method"] == "oracle_rl")
    assert [p["from_episode"] for p in drift["phases"]] == [0, 20]
    assert drift["phases"][1]["optimal_return"] < drift["phases"][0]["optimal_return"] == pytest.approx(1.0)
    assert drift["kind"] == "drifting" and drift["optimal_at"]["30"] == drift["phases"][1]["optimal_return"]
    assert sorted(p.name for p in (out / "figures").glob("*.png")) == ["figure8_cumulative_reward.png", "figure9_steps.png"]
    assert max(len(line) for line in result.stdout.splitlines()) <= 80, result.stdout
    assert "results:" in result.stdout


def test_personalize_keeps_share_labels_as_a_deprecated_alias(tmp_path):
    result = run("personalize", "--users", "user2", "--compliance", "1.0", "--share-labels", "--learner", "paper",
                 "--episodes", 20, "--runs", 1, "--out", tmp_path)
    assert_ok(result)
    assert "deprecated" in result.stderr
    records = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))["records"]
    assert {r["learner"] for r in records} == {"shared"}


def test_compare_learners_writes_its_three_files(tmp_path):
    users = ",".join(str(POPULATION / f) for f in ("global-01.yaml", "by-step-01.yaml", "drifting-01.yaml"))
    out = tmp_path / "compare"
    result = run("compare-learners", "--population", users, "--learners", "paper,pooled", "--compliance", "1.0",
                 "--episodes", 40, "--runs", 1, "--out", out)
    assert_ok(result)
    assert sorted(p.name for p in out.iterdir()) == [".outputs.json", "compare.html", "compare.json", "compare.png"]
    data = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    assert data["limit_method"] == LIMIT_METHOD
    assert data["config"]["learners"] == ["paper", "pooled", "limit"]
    assert len(data["records"]) == 3 * 3
    assert {(s["learner"], s["kind"]) for s in data["summaries"]} == {
        (learner, kind) for learner in ("paper", "pooled", "limit") for kind in ("global", "by-step", "drifting")}
    limit = next(r for r in data["records"] if r["learner"] == "limit" and r["kind"] == "global")
    assert limit["greedy_return_at"]["30"] >= 0.3
    page = (out / "compare.html").read_text(encoding="utf-8")
    assert "data:image/png;base64," in page and "100% compliance" in page
    assert max(len(line) for line in result.stdout.splitlines()) <= 80, result.stdout
    assert "G10" in result.stdout and "G30" in result.stdout


@pytest.mark.parametrize("command", ["personalize", "compare-learners"])
def test_a_bad_learner_is_one_line_and_status_2(command, tmp_path):
    option = "--learner" if command == "personalize" else "--learners"
    result = run(command, option, "nope", "--episodes", 20, "--runs", 1, "--out", tmp_path)
    line = assert_user_error(result, "nope")
    assert "pooled" in line
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("command, option", [("personalize", "--users"), ("compare-learners", "--population")])
def test_a_bad_user_is_one_line_and_status_2(command, option, tmp_path):
    result = run(command, option, "user1,nobody", "--episodes", 20, "--runs", 1, "--out", tmp_path)
    assert_user_error(result, "nobody")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("command, option, module", [("personalize", "--users", "personalize"),
                                                     ("compare-learners", "--population", "compare")])
def test_a_user_file_that_cannot_serve_is_told_before_the_learners_compile(command, option, module, tmp_path,
                                                                          monkeypatch):
    # On a fresh clone compiling takes 50-70 s: a user's typo was told only after it.
    import importlib

    def compile_learners(*args) -> None:
        raise AssertionError("the learners compiled before the users were read")

    monkeypatch.setattr(importlib.import_module(f"assistlearn.experiments.{module}"), "compile_learners",
                        compile_learners)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\ncompliance: 0.9\n", encoding="utf-8")
    result = run(command, option, f"user1,{bad}", "--episodes", 20, "--runs", 1, "--out", tmp_path / "out")
    assert "preferred" in assert_user_error(result, bad)
    assert not (tmp_path / "out").exists()


ONE_STEP = """\
name: one-step
behaviors:
  - {id: greet, name: Greet the user}
  - {id: help, name: Help a user who is not focused}
steps:
  - {id: hello, behavior: greet, action: say hello}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {functioning: any}
    behavior: help
start: {step: hello, functioning: focused, activity: idle}
"""


def test_an_activity_of_one_step_runs_generate_and_compare(tmp_path):
    # A one-step activity has no step to step table; its users' check once failed on the empty table.
    activity = tmp_path / "one-step.yaml"
    activity.write_text(ONE_STEP, encoding="utf-8")
    users = tmp_path / "users"
    for kind in ("global", "by-functioning", "drifting"):
        assert_ok(run("users", "generate", "--kind", kind, "--n", 1, "--seed", 3, "--activity", activity, "--out", users))
    assert_user_error(run("users", "generate", "--kind", "by-step", "--n", 1, "--activity", activity, "--out", users),
                      "one step")
    out = tmp_path / "compare"
    result = run("compare-learners", "--activity", activity, "--population", users, "--learners", "pooled",
                 "--compliance", "1.0", "--episodes", 30, "--runs", 1, "--out", out)
    assert_ok(result)
    records = json.loads((out / "compare.json").read_text(encoding="utf-8"))["records"]
    assert {(r["learner"], r["kind"]) for r in records} == {
        (learner, kind) for learner in ("pooled", "limit") for kind in ("global", "by-functioning", "drifting")}
    assert all(r["optimal_at"]["10"] == 1.0 for r in records)


def test_the_greedy_return_after_as_many_episodes_as_were_run_is_measured(tmp_path):
    """``--episodes 30``: the greedy policy after 30 episodes is the final one, and is reported as such."""
    out = tmp_path / "out"
    assert_ok(run("personalize", "--users", "user1", "--compliance", "1.0", "--episodes", 30, "--runs", 1, "--out", out))
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    for r in data["records"]:
        assert sorted(r["greedy_return_at"], key=int) == ["10", "30"]
        assert r["greedy_return_at"]["30"] == r["greedy_return"]


def test_compare_learners_table_fits_80_columns_whatever_the_kinds(tmp_path):
    # A kind may be 40 characters (docs/users.md); two alike but for their last one must still read apart.
    kinds = ["k" * 40, "by-step." + "x" * 31 + "1", "by-step." + "x" * 31 + "2"]
    users = tmp_path / "users"
    users.mkdir()
    for i, kind in enumerate(kinds):
        (users / f"u{i}.yaml").write_text(f"name: u{i}\nkind: {kind}\npreferred: {{speech: assertive, movement: high}}\n",
                                          encoding="utf-8")
    out = tmp_path / "compare"
    result = run("compare-learners", "--population", users, "--learners", "pooled", "--compliance", "1.0",
                 "--episodes", 30, "--runs", 1, "--ideal", "--out", out)
    assert_ok(result)
    assert max(len(line) for line in result.stdout.splitlines()) <= 80, result.stdout
    flat = "".join(result.stdout.split())
    assert all(flat.count(kind[:16]) for kind in kinds) and "…" not in result.stdout  # wrapped, not cut
    data = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    assert {s["kind"] for s in data["summaries"]} == set(kinds)
    shown = json.loads(run("compare-learners", "--population", users, "--learners", "pooled", "--compliance", "1.0",
                           "--episodes", 30, "--runs", 1, "--out", tmp_path / "again", "--format", "json").stdout)
    assert {row["kind"] for table in shown for row in table["rows"]} == set(kinds)
