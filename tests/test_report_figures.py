"""The study's figures say what they show: Figure 8's panels each on their own scale, a clipped
axis said in the title, the learner and its labeled behaviors named."""

from __future__ import annotations

import numpy as np
import pytest
from records_support import make_record

from assistlearn.experiments import figures
from assistlearn.experiments.records import Curve, CurveKey, PersonalizationRecord


def _result(rl_first: float = -500.0, lfd_first: float = -2.0) -> tuple[list[PersonalizationRecord], dict[CurveKey, Curve]]:
    """Two users, LfD+RL near the optimum from the start, RL-only starting far below it: records and curves."""
    records, curves = [], {}
    for method, first in (("lfd_rl", lfd_first), ("rl_only", rl_first)):
        for user, optimum in (("u1", 1.0), ("u2", 0.5)):
            y = np.full(40, optimum)
            y[0], y[1] = first, first / 2
            curves[CurveKey(method, 1.0, user)] = Curve(y.tolist(), (10 - y).tolist())
            records.append(make_record(method=method, user=user, optimal_return=optimum, convergence_episode=2, n_runs=3))
    return records, curves


@pytest.fixture
def drawn(monkeypatch):
    """The figures a plot function drew, instead of writing them."""
    seen = []
    monkeypatch.setattr(figures, "_save", lambda fig, path, dpi=130: seen.append(fig) or path)
    return seen


def test_figure8_gives_lfd_rl_its_own_scale(drawn, tmp_path) -> None:
    figures.plot_cumulative_reward(*_result(), tmp_path / "f8.png", learner="pooled learner, the repository's 61 labeled behaviors")
    lfd, rl = drawn[0].axes[:2]
    assert lfd.get_ylim()[0] > -10 and rl.get_ylim()[0] < -400  # not flattened by RL-only's first episodes
    title = drawn[0].get_suptitle()
    assert "pooled learner" in title and "61 labeled behaviors" in title and "dashed: the optimum" in title
    # two users with different optima: each has its own dashed line
    dashed = [line for line in lfd.get_lines() if line.get_linestyle() == "--"]
    assert sorted(line.get_ydata()[0] for line in dashed) == [0.5, 1.0]


@pytest.mark.parametrize("first, clipped", [(-500.0, True), (-0.5, False)])
def test_the_shortfall_figure_says_when_its_axis_clips(drawn, tmp_path, first, clipped) -> None:
    records, curves = _result(first, lfd_first=-1.0)
    for c in curves.values():  # a long run: the 20-episode windows reach the start's values
        c.returns[:0] = [c.returns[0]] * 30
    figures.plot_shortfall(records, curves, tmp_path / "s.png", learner="paper learner, all 81 labeled behaviors")
    title = drawn[0].get_suptitle()
    assert "paper learner, all 81 labeled behaviors" in title
    assert ("clipped at -3" in title) is clipped, title
