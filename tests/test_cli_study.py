"""Tests of ``assistlearn study``: the files it writes, and a second study over its folder.

The study runs once per session, through the real entry point in a subprocess
(``conftest.study_process``); ``test_cli.py`` starts it before its own quick tests
when this file is part of the run, and the tests here wait for it to finish. The
second studies, which must fail and change nothing, run in-process (``cli_support``).
"""

from __future__ import annotations

import base64
import html
import json
import re
import shutil
import struct
from pathlib import Path

import pytest

from assistlearn._outputs import MANIFEST
from assistlearn.experiments.personalization import PAPER_USERS
from assistlearn.experiments.study_files import study_outputs
from assistlearn.lfd import CARTPolicy
from assistlearn.repository import Repository
from cli_support import BAD_RECORDS, EPISODES, assert_ok, assert_user_error, bad_file, run, snapshot

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# -- 2. the study's files --------------------------------------------------------------


def test_study_prints_where_its_files_are(study) -> None:
    out, stdout, _ = study
    text = " ".join(stdout.split())
    assert f"results: {out / 'results.json'}" in text
    assert f"report: {out / 'report.html'}" in text


def test_study_tables_fit_80_columns_headline_first(study) -> None:
    _, stdout, _ = study
    lines = stdout.splitlines()
    assert max(map(len, lines)) <= 80, stdout
    assert lines[0].startswith("Headline: episodes until LfD+RL and RL-only converge")
    header = lines[1].split()
    assert header[:3] == ["learner", "labels", "compl."] and len(set(header)) == len(header)
    assert lines[2].split()[:2] == ["pooled", "repo"]  # the product's learner first
    titles = [line for line in lines if line.startswith("The ") and "what learning costs" in line]
    assert len(titles) == 7 and all("labeled behaviors" in t for t in titles)


def test_results_lfd(study, tea) -> None:
    lfd = study[2]["lfd"]
    assert 0.0 <= lfd["cv_accuracy"] <= 1.0
    assert len(tea.behavior_ids) == 9
    assert set(lfd["per_behavior"]) == set(tea.behavior_ids)
    for behavior, rates in lfd["per_behavior"].items():
        for key in ("tpr", "fnr", "fpr"):
            assert 0.0 <= rates[key] <= 1.0, (behavior, key)
        assert rates["tpr"] + rates["fnr"] == pytest.approx(1.0), behavior
    assert type(lfd["n_demonstrations"]) is int and type(lfd["n_usable"]) is int
    assert 0 < lfd["n_usable"] <= lfd["n_demonstrations"]
    assert sum(r["support"] for r in lfd["per_behavior"].values()) == lfd["n_usable"]


def test_results_label_counts_cover_the_usable_demonstrations(study) -> None:
    results = study[2]
    speech, movement = results["labels"]["speech"], results["labels"]["movement"]
    assert set(speech) == {"assertive", "suggestive", "other"}
    assert set(movement) == {"high", "medium", "low"}
    assert sum(speech.values()) == results["lfd"]["n_usable"]
    assert sum(movement.values()) == results["lfd"]["n_usable"]


def test_results_personalization_records(study) -> None:
    records = study[2]["personalization"]
    assert {r["method"] for r in records} == {"lfd_rl", "rl_only"}
    assert {r["compliance"] for r in records} == {1.0, 0.9}
    assert {r["user"] for r in records} == set(PAPER_USERS)
    keys = {(r["method"], r["compliance"], r["user"]) for r in records}
    assert len(keys) == len(records) == 2 * 2 * len(PAPER_USERS)  # one per (method, compliance, user)
    for r in records:
        conv = r["convergence_episode"]
        assert conv is None or (type(conv) is int and 0 <= conv < EPISODES), conv
        assert r["converged"] == (conv is not None)
        assert type(r["first_episode_steps"]) is float and r["first_episode_steps"] >= 1
        assert type(r["optimal_return"]) is float


def test_figures_are_png_files(study) -> None:
    out, _, results = study
    figures = sorted((out / "figures").glob("*.png"))
    assert {out / p for k, p in results["files"].items() if k != "report"} == set(figures)
    assert len(figures) >= 5
    for png in figures:
        data = png.read_bytes()
        assert data[:8] == PNG_SIGNATURE, png
        assert data[12:16] == b"IHDR", png
        width, height = struct.unpack(">II", data[16:24])
        assert width >= 200 and height >= 200, (png, width, height)
        assert len(data) > 10_000, png


def test_the_study_wrote_the_files_it_names_before_it_runs(study) -> None:
    """The names a study checks before it computes (``study_files.study_outputs``, which the
    writer takes its names from) are the files it writes, and all of them."""
    out, _, results = study
    written = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file() and p.name != MANIFEST}
    assert written == set(study_outputs(results["learner"]["name"], own_repository=True))


def test_report_references_every_figure(study) -> None:
    out, _, results = study
    assert results["files"]["report"] == "report.html"  # paths relative to the output folder
    page = (out / "report.html").read_text(encoding="utf-8")
    # One self-contained file: every figure embedded, once (the tree's zoom is CSS on the same image).
    sources = re.findall(r"<img src='([^']+)'", page)
    assert all(src.startswith("data:image/png;base64,") for src in sources)
    pngs = sorted((out / "figures").glob("*.png"))
    assert sorted(set(sources)) == sorted({"data:image/png;base64," + base64.b64encode(p.read_bytes()).decode() for p in pngs})
    # Every link works: a section of the page, or a file the study wrote beside it.
    links = re.findall(r"href='([^']+)'", page)
    assert links and "src='figures/" not in page
    for link in links:
        assert (f"id='{link[1:]}'" in page) if link.startswith("#") else (out / link).exists(), link
    # The headline first; every table and figure names its learner and its labeled behaviors.
    assert page.index("Headline: episodes until LfD+RL") < page.index("<h2 id='lfd'>")
    for caption in map(html.unescape, re.findall(r"<caption>(.*?)</caption>", page)[3:]):  # after the headline, the LfD tables
        assert "labeled behaviors" in caption and ("learner" in caption or caption.startswith("Preferred")), caption
    for caption in map(html.unescape, re.findall(r"<figcaption>(.*?)</figcaption>", page)):
        assert "learner" in caption or "repository's usable demonstrations" in caption, caption


def test_the_saved_cart_loads_and_explains_itself(study, tea) -> None:
    out, _, results = study
    path = out / "models" / "cart.skops"
    assert results["lfd"]["model"] == "models/cart.skops"
    policy = CARTPolicy.load(path)
    assert set(map(str, policy.classes_)) <= set(tea.behavior_ids)
    rules = policy.explain()
    assert rules == results["lfd"]["rules"]
    result = run("explain", path)
    assert_ok(result)
    assert "behavior:" in result.stdout
    printed = {line.strip() for line in result.stdout.splitlines()}
    assert {line.strip() for line in rules.splitlines()} <= printed


def test_the_repository_holds_every_demonstration(study) -> None:
    out, _, results = study
    db = out / "behaviors.db"
    assert results["repository"] == "behaviors.db"
    assert not (out / "behaviors.db.building").exists()
    with Repository(db, create=False) as repo:
        assert repo.count() == results["lfd"]["n_demonstrations"]
        assert sum(d.usable for d in repo.demonstrations()) == results["lfd"]["n_usable"]
        n_milk = repo.count(behavior="ask_milk")
    assert n_milk > 0
    result = run("repo", "list", "--db", db, "--behavior", "ask_milk")
    assert_ok(result)
    assert result.stdout.lstrip().startswith(f"{n_milk} demonstrations")
    assert "ask_sugar" not in result.stdout


# -- 5. bad input to a study over the folder of a good one: status 2, nothing changed --


@pytest.fixture
def after_study(study, tmp_path) -> Path:
    """A copy of the study's folder: where a good study ran."""
    return Path(shutil.copytree(study[0], tmp_path / "out"))


@pytest.mark.parametrize("case", BAD_RECORDS)
def test_study_with_a_bad_demonstration_file_changes_nothing(case, demos_file, after_study, tmp_path) -> None:
    bad = bad_file(demos_file, tmp_path, case)
    before, db_bytes = snapshot(after_study), (after_study / "behaviors.db").read_bytes()
    result = run("study", "--demos", bad, "--out", after_study, "--episodes", EPISODES, "--runs", 1)
    record_id = json.loads(demos_file.read_text(encoding="utf-8").splitlines()[4])["id"]
    assert_user_error(result, bad, f"line 5, id '{record_id}'", BAD_RECORDS[case][1])
    assert (after_study / "behaviors.db").read_bytes() == db_bytes
    assert snapshot(after_study) == before


def test_study_with_an_empty_demonstration_file(after_study, tmp_path) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("", encoding="utf-8")
    before = snapshot(after_study)
    assert_user_error(run("study", "--demos", empty, "--out", after_study, "--episodes", EPISODES), empty)
    assert snapshot(after_study) == before


def test_study_with_a_corrupt_database_changes_nothing(after_study, corrupt_db) -> None:
    before, db_bytes = snapshot(after_study), corrupt_db.read_bytes()
    assert_user_error(run("study", "--database", corrupt_db, "--out", after_study, "--episodes", EPISODES), corrupt_db)
    assert corrupt_db.read_bytes() == db_bytes
    assert snapshot(after_study) == before
