"""Tests of :func:`run_pipeline`: the CART drives LfD+RL, seeds fix everything, failures change nothing.

Three small studies run once (module fixture): seed 0, seed 0 again and seed 1.
The figures and the report are drawn for the first only; ``test_cli`` checks them
on the full command, here only the numbers matter.
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from assistlearn._outputs import MANIFEST
from assistlearn.agents.candidates import GroundTruthProposer
from assistlearn.demonstrations.jsonl import write_jsonl
from assistlearn.errors import DemonstrationError, UnfinishableError
from assistlearn.experiments import pipeline, report
from assistlearn.experiments.records import CurveKey
from assistlearn.experiments.pipeline import PipelineConfig, run_pipeline
from assistlearn.lfd import CARTPolicy
from assistlearn.lfd.proposer import CARTProposer
from assistlearn.repository import Repository

SMALL = dict(users=("user1", "user4"), compliances=(1.0,), episodes=40, runs=2)


def small(out: Path, **changes) -> PipelineConfig:
    return PipelineConfig(out=out, **{**SMALL, **changes})


@dataclass
class Recorder:
    """A :class:`pipeline.Progress` that keeps ``[description, total, advanced]`` per stage."""

    stages: list[list] = field(default_factory=list)

    def stage(self, description: str, total: int | None = None) -> None:
        self.stages.append([description, total, 0])

    def advance(self, n: int = 1) -> None:
        self.stages[-1][2] += n


@dataclass
class Runs:
    first: dict
    again: dict
    other: dict
    out: dict[str, Path]
    progress: Recorder
    cart_rankings: list[CARTPolicy]
    """The policy of every ``CARTProposer.rank_behaviors`` call of the first study."""


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Runs:
    """The three studies, with the activity's ground-truth proposer made to fail if used."""
    root = tmp_path_factory.mktemp("pipeline")
    out = {name: root / name for name in ("first", "again", "other")}
    rankings: list[CARTPolicy] = []
    rank_by_cart = CARTProposer.rank_behaviors

    def spy(self, activity):
        rankings.append(self.policy)
        return rank_by_cart(self, activity)

    def oracle(self, activity):
        raise AssertionError("a learner read the activity's ground truth")

    progress = Recorder()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(GroundTruthProposer, "rank_behaviors", oracle)
        mp.setattr(CARTProposer, "rank_behaviors", spy)
        first = run_pipeline(small(out["first"], seed=0), progress)
        calls = list(rankings)
        mp.setattr(report, "write_all", lambda *args, **kwargs: {})
        again = run_pipeline(small(out["again"], seed=0))
        other = run_pipeline(small(out["other"], seed=1))
    return Runs(first, again, other, out, progress, calls)


def _lfd_numbers(results: dict) -> dict:
    return {k: v for k, v in results["lfd"].items() if k != "model"}  # the model's path names the folder


def _without_paths(results: dict) -> dict:
    """results.json without what names the output folder (and the figures, drawn once)."""
    data = json.loads(json.dumps(results))
    data["config"].pop("out")
    data["lfd"].pop("model")
    for key in ("repository", "files"):
        data.pop(key)
    return data


# -- LfD+RL learns from the CART ------------------------------------------------------


def test_the_pipeline_runs_without_the_ground_truth(runs: Runs) -> None:
    records = runs.first["personalization"]
    assert {r["method"] for r in records} == {"lfd_rl", "rl_only"}
    assert {r["user"] for r in records} == {"user1", "user4"}
    assert {r["compliance"] for r in records} == {1.0}
    assert len(records) == 2 * 2
    assert len(runs.first["all_labels"]["personalization"]) == 2 * 2


def test_lfd_rl_ranks_behaviors_with_the_trained_cart(runs: Runs) -> None:
    assert runs.cart_rankings, "LfD+RL never asked the CART"
    saved = CARTPolicy.load(runs.out["first"] / "models" / "cart.skops")
    for policy in runs.cart_rankings:
        assert policy.explain() == saved.explain() == runs.first["lfd"]["rules"]
    curves = json.loads((runs.out["first"] / "curves.json").read_text(encoding="utf-8"))
    assert curves["config"]["methods"] == {"lfd_rl": "cart", "rl_only": None}
    # Each variant's curves are in curves.json, its records in results.json; the headline is named.
    variants = ("learner", "learner_all_labels", "all_labels", "ablation_lambda0_all_labels", "shared_labels",
                "shared_labels_all_labels")
    assert sorted(curves["variants"]) == sorted(variants)
    for key in variants:
        named = {"name"} if key.startswith("learner") else set()
        assert set(runs.first[key]) == {"personalization", "summary", "speedup"} | named
        records = runs.first[key]["personalization"]
        assert sorted(curves["variants"][key]) == sorted({str(CurveKey(r["method"], r["compliance"], r["user"]))
                                                         for r in records})


def test_results_json_is_what_run_pipeline_returns(runs: Runs) -> None:
    written = json.loads((runs.out["first"] / "results.json").read_text(encoding="utf-8"))
    assert written == json.loads(json.dumps(runs.first))
    assert set(written["files"]) >= {"report", "figure7_tree", "figure8_cumulative_reward", "figure9_steps"}


def test_every_stage_with_a_total_reaches_it(runs: Runs) -> None:
    episodes = 2 * 1 * 2 * 2 * 40  # users x compliances x methods x runs x episodes
    totals = [s for s in runs.progress.stages if s[1] is not None]
    assert sum(total for _, total, _ in totals) == 7 * episodes  # the main run and its six variants
    for description, total, advanced in totals:
        assert advanced == total, description


def test_the_repository_holds_the_study_and_its_models(runs: Runs) -> None:
    out = runs.out["first"]
    assert runs.first["repository"] == "behaviors.db"
    assert not (out / "behaviors.db.building").exists()
    with Repository(out / "behaviors.db", create=False) as repo:
        assert repo.count() == runs.first["lfd"]["n_demonstrations"]
        carts = repo.models("cart")
        assert [m.uri for m in carts] == [str(out / "models" / "cart.skops")]
        assert carts[0].metrics["cv_accuracy"] == runs.first["lfd"]["cv_accuracy"]
        curves = repo.models("learning_curves")
        assert [m.uri for m in curves] == [str(out / "curves.json")] and not repo.models("q_policy")


# -- seeds ---------------------------------------------------------------------------


def test_the_same_seed_gives_the_same_results(runs: Runs) -> None:
    assert runs.again["personalization"] == runs.first["personalization"]
    assert runs.again["all_labels"] == runs.first["all_labels"]
    assert runs.again["summary"] == runs.first["summary"]
    assert _lfd_numbers(runs.again) == _lfd_numbers(runs.first)
    assert runs.again["labels"] == runs.first["labels"]
    assert _without_paths(runs.again) == _without_paths(runs.first)
    # Byte for byte: the mean curves of every run.
    assert (runs.out["again"] / "curves.json").read_bytes() == (runs.out["first"] / "curves.json").read_bytes()


def test_another_seed_gives_other_results(runs: Runs) -> None:
    assert runs.other["personalization"] != runs.first["personalization"]
    assert _lfd_numbers(runs.other) != _lfd_numbers(runs.first)
    assert (runs.out["other"] / "curves.json").read_bytes() != (runs.out["first"] / "curves.json").read_bytes()


# -- failures leave the repository as it was ----------------------------------------------


@pytest.fixture
def earlier(runs: Runs, tmp_path) -> Path:
    """A folder holding the first study's repository, which its manifest lists: where a study ran before."""
    out = tmp_path / "out"
    out.mkdir()
    shutil.copyfile(runs.out["first"] / "behaviors.db", out / "behaviors.db")
    (out / MANIFEST).write_text(json.dumps(["behaviors.db"]), encoding="utf-8")
    return out


def test_a_bad_demonstration_file_changes_nothing(runs: Runs, earlier: Path, tmp_path) -> None:
    with Repository(earlier / "behaviors.db", create=False) as repo:
        demos = repo.export()[:3]
    bad = write_jsonl(tmp_path / "bad.jsonl", demos)
    lines = bad.read_text(encoding="utf-8").splitlines()
    record = json.loads(lines[1])
    record["scenario"]["activity"] = "half-done"
    bad.write_text("\n".join([lines[0], json.dumps(record), lines[2]]) + "\n", encoding="utf-8")
    before = (earlier / "behaviors.db").read_bytes()
    with pytest.raises(DemonstrationError) as info:
        run_pipeline(small(earlier, demos=bad))
    assert (info.value.file, info.value.field) == (str(bad), "scenario.activity")
    assert "line 2" in str(info.value.record)
    assert (earlier / "behaviors.db").read_bytes() == before
    assert sorted(p.name for p in earlier.iterdir()) == [MANIFEST, "behaviors.db"]


def test_an_empty_demonstration_file_is_an_error(earlier: Path, tmp_path) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n", encoding="utf-8")
    before = (earlier / "behaviors.db").read_bytes()
    with pytest.raises(DemonstrationError) as info:
        run_pipeline(small(earlier, demos=empty))
    assert info.value.file == str(empty)
    assert (earlier / "behaviors.db").read_bytes() == before
    assert sorted(p.name for p in earlier.iterdir()) == [MANIFEST, "behaviors.db"]


def test_a_failure_while_learning_keeps_the_old_repository(earlier: Path, monkeypatch) -> None:
    class Interrupted(Exception):
        pass

    def fail(*args, **kwargs):
        raise Interrupted

    monkeypatch.setattr(pipeline, "cross_validate_policy", fail)
    before = (earlier / "behaviors.db").read_bytes()
    with pytest.raises(Interrupted):
        run_pipeline(small(earlier, seed=7))
    assert (earlier / "behaviors.db").read_bytes() == before
    assert not (earlier / "behaviors.db.building").exists()


GREET = """\
name: greet
behaviors: [{id: greet, name: Greet}, {id: help, name: Help}]
steps: [{id: hello, behavior: greet, action: say hello}, {id: bye, behavior: greet, action: say goodbye}]
assistance: [{when: {functioning: focused}, behavior: step}, {when: {}, behavior: help}]
start: {step: hello, functioning: focused, activity: idle}
demonstrations:
  - {number: 1, text: Help, behavior: help, scenario: {step: any, functioning: distracted, activity: idle}}
"""
"""Two steps, two behaviors (18 labeled behaviors), one demonstration: of 'help'."""

GREET_DEMONSTRATED = GREET + """\
  - {number: 2, text: Hello, behavior: greet, scenario: {step: any, functioning: focused, activity: idle}}
"""


def test_a_study_of_another_activity_counts_its_own_labeled_behaviors(tmp_path) -> None:
    # "all 81" is tea-making's 9 behaviors x 9 labels; an activity of 2 behaviors has 18.
    from assistlearn.demonstrations.study import StudyConfig
    from assistlearn.experiments.tables import study_tables

    activity = tmp_path / "greet.yaml"
    activity.write_text(GREET_DEMONSTRATED, encoding="utf-8")
    progress = Recorder()
    results = run_pipeline(small(tmp_path / "study", activity=str(activity), users=("user1",), folds=2, episodes=20,
                                 runs=1), progress)
    assert results["labeled_behaviors"] == 18
    text = "\n".join(t.to_text(200) for t in study_tables(results))
    page = re.sub(r"data:[^'\"]*", "", (tmp_path / "study" / "report.html").read_text(encoding="utf-8"))  # not the figures
    stages = " ".join(description for description, _, _ in progress.stages)
    for shown in (text, page, stages):
        assert "81" not in shown and "all 18 labeled behaviors" in shown
    assert "all: all 18" in text and "the activity's 18" in page


def test_a_simulated_study_that_lacks_a_behavior_names_the_activity_not_its_staged_repository(tmp_path) -> None:
    # The study's repository is staged in OUT/.study-*.tmp/ and removed when the run fails (with OUT,
    # which the run made): the error names the activity's demonstrations, from which the study was simulated.
    from assistlearn.demonstrations.study import StudyConfig

    activity = tmp_path / "greet.yaml"
    activity.write_text(GREET, encoding="utf-8")  # no demonstration of 'greet'
    out = tmp_path / "study"
    with pytest.raises(UnfinishableError) as info:  # user4 alone: a user the study can finish with would run
        run_pipeline(small(out, activity=str(activity), study=StudyConfig(n_demonstrators=4), folds=2, episodes=20, runs=1,
                           users=("user4",)))
    assert (info.value.file, info.value.field) == (str(activity), "demonstrations")
    assert "'greet'" in info.value.message
    assert not out.exists()  # the run made it, and removed it with its staged repository
