"""The repository's movement cut points: kept once they tell the levels apart, until then set afresh."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import THRESHOLDS_SETTING, MovementThresholds, import_labeled, label_movement, movement_activity
from assistlearn.labeling.movement import settled
from assistlearn.repository import Repository
from assistlearn.states import MovementLabel


@pytest.fixture(scope="module")
def demos(tea):
    return simulate_study(tea, StudyConfig(seed=3))


def _still(demo, suffix="-still"):
    return replace(demo, id=demo.id + suffix, joints=np.repeat(demo.joints[:1], len(demo.joints), axis=0))


def test_settled_needs_five_of_each_level():
    low, medium, high = MovementLabel
    assert settled([low] * 5 + [medium] * 5 + [high] * 5 + [None])
    assert not settled([low] * 5 + [medium] * 4 + [high] * 9)
    assert not settled([])


def test_a_first_import_of_still_recordings_does_not_fix_the_cut_points(tmp_path, tea, demos):
    with Repository(tmp_path / "r.db") as repo:
        first, thresholds = import_labeled(repo, [_still(d) for d in demos[:4]], activity=tea)
        assert thresholds == MovementThresholds(0.0, 0.0) and repo.get_setting(THRESHOLDS_SETTING) is None
        assert {d.movement_label for d in first} == {MovementLabel.LOW}
        _, thresholds = import_labeled(repo, demos[4:120], activity=tea)
        assert repo.get_setting(THRESHOLDS_SETTING) == thresholds.to_dict()
        labels = Counter(d.movement_label for d in repo.demonstrations())
        # Tertiles of all 120: no level is empty (with 0/0 kept every moving one was high).
        assert min(labels[m] for m in MovementLabel) >= 30, labels
        # Kept from now on: a later import is labeled by them, the earlier labels stay.
        before = {d.id: d.movement_label for d in repo.demonstrations()}
        _, again = import_labeled(repo, [_still(d, "-late") for d in demos[120:122]], activity=tea)
        assert again == thresholds
        assert {d.id: d.movement_label for d in repo.demonstrations() if d.id in before} == before


def test_until_then_the_earlier_labels_follow_the_new_cut_points(tmp_path, tea, demos):
    # One web upload: a single demonstration gives low == high. The next import's cut
    # points label it again, as the import's own demonstrations are labeled.
    with Repository(tmp_path / "r.db") as repo:
        import_labeled(repo, [demos[0]], activity=tea)
        assert repo.get_setting(THRESHOLDS_SETTING) is None
        labeled, thresholds = import_labeled(repo, demos[1:60], activity=tea)
        assert repo.get_setting(THRESHOLDS_SETTING) == thresholds.to_dict()
        stored = {d.id: d.movement_label for d in repo.demonstrations()}
        with Repository(tmp_path / "other.db") as other:  # the same 60 imported at once
            expected = {d.id: d.movement_label for d in import_labeled(other, demos[:60], activity=tea)[0]}
        assert stored == expected
        assert {d.id: d.speech_label for d in repo.demonstrations()}[demos[0].id] is not None


def test_small_batches_are_labeled_as_one(tmp_path, tea, demos):
    # Four still recordings, then two that move, then six more (a caregiver's first
    # teaching runs): twelve demonstrations are too few to keep cut points by, so each
    # import labels all of them afresh, as one import of the twelve does.
    batches = [[_still(d) for d in demos[:4]], demos[4:6], demos[6:12]]
    with Repository(tmp_path / "r.db") as repo, Repository(tmp_path / "one.db") as one:
        for batch in batches:
            import_labeled(repo, batch, activity=tea)
        assert repo.get_setting(THRESHOLDS_SETTING) is None
        together, _ = import_labeled(one, [d for b in batches for d in b], activity=tea)
        assert {d.id: d.movement_label for d in repo.demonstrations()} == {d.id: d.movement_label for d in together}
        assert len({d.movement_label for d in together}) == 3


IMPORT = """
import sys
from assistlearn.activities import load_activity
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import import_labeled
from assistlearn.repository import Repository
tea = load_activity("tea-making")
first = int(sys.argv[2])
demos = simulate_study(tea, StudyConfig(seed=3))[first:first + 40]
with Repository(sys.argv[1]) as repo:
    import_labeled(repo, demos, activity=tea)
"""


def test_two_imports_at_once_take_turns(tmp_path, tea, demos):
    # Both succeed, and every movement label is the stored cut points' (each import
    # read the cut points after the other had stored its own, not before).
    import subprocess
    import sys

    db = tmp_path / "r.db"
    procs = [subprocess.Popen([sys.executable, "-c", IMPORT, str(db), str(first)], stderr=subprocess.PIPE, text=True)
             for first in (0, 40)]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read()
    with Repository(db) as repo:
        stored = MovementThresholds.from_dict(repo.get_setting(THRESHOLDS_SETTING))
        found = repo.demonstrations()
        assert len(found) == 80
        for d in found:
            assert d.movement_label == label_movement(movement_activity(d.joints, d.rate_hz), stored), d.id


def test_an_import_says_while_the_labels_are_provisional(tmp_path):
    from cli_support import assert_ok, run

    from assistlearn.labeling import PROVISIONAL

    sessions = Path(__file__).resolve().parents[1] / "examples" / "sessions"
    db = tmp_path / "r.db"
    result = run("ingest", "session", sessions, "--db", db)
    assert_ok(result)
    assert " ".join(PROVISIONAL.split()) in " ".join(result.stdout.split())
    demos = tmp_path / "demos.jsonl"
    assert_ok(run("demos", "simulate", demos))
    result = run("repo", "import", demos, "--db", db)
    assert_ok(result)
    assert "provisional" not in result.stdout  # the study's hundreds settle them
