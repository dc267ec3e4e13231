"""The repository's movement cut points: kept once they tell the levels apart, until then set afresh."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import THRESHOLDS_SETTING, MovementThresholds, import_labeled
from assistlearn.repository import Repository
from assistlearn.states import MovementLabel


@pytest.fixture(scope="module")
def demos(tea):
    return simulate_study(tea, StudyConfig(seed=3))


def _still(demo, suffix="-still"):
    return replace(demo, id=demo.id + suffix, joints=np.repeat(demo.joints[:1], len(demo.joints), axis=0))


def test_separates():
    assert MovementThresholds(0.1, 0.2).separates
    assert not MovementThresholds(0.0, 0.0).separates and not MovementThresholds(0.3, 0.3).separates


def test_a_first_import_of_still_recordings_does_not_fix_the_cut_points(tmp_path, tea, demos):
    with Repository(tmp_path / "r.db") as repo:
        first, thresholds = import_labeled(repo, [_still(d) for d in demos[:4]], activity=tea)
        assert thresholds == MovementThresholds(0.0, 0.0) and repo.get_setting(THRESHOLDS_SETTING) is None
        assert {d.movement_label for d in first} == {MovementLabel.LOW}
        _, thresholds = import_labeled(repo, demos[4:120], activity=tea)
        assert thresholds.separates and repo.get_setting(THRESHOLDS_SETTING) == thresholds.to_dict()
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
        assert thresholds.separates
        stored = {d.id: d.movement_label for d in repo.demonstrations()}
        with Repository(tmp_path / "other.db") as other:  # the same 60 imported at once
            expected = {d.id: d.movement_label for d in import_labeled(other, demos[:60], activity=tea)[0]}
        assert stored == expected
        assert {d.id: d.speech_label for d in repo.demonstrations()}[demos[0].id] is not None
