"""Tests of assistlearn.agents: the UCB score and the candidate sets.

The Q-learning agent that uses them, and its saved files, are in ``test_agents_qlearning.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer, needs_expansion
from assistlearn.agents.ucb import argmax_tiebreak, ucb_scores
from assistlearn.states import N_LABELS


# -- the UCB score ---------------------------------------------------------------------


def test_ucb_known_values():
    q = np.array([0.5, -0.2, 0.1, 0.3])
    counts = np.array([4, 1, 0, 2])
    cand = np.array([True, True, True, False])
    s = ucb_scores(q, counts, np.array(16), 0.1, cand)
    assert s[0] == pytest.approx(0.5 + 0.1 * math.sqrt(math.log(16) / 4))
    assert s[1] == pytest.approx(-0.2 + 0.1 * math.sqrt(math.log(16) / 1))
    assert s[2] == np.inf  # untried candidate
    assert s[3] == -np.inf  # not a candidate, however promising


def test_untried_non_candidates_are_minus_infinity():
    s = ucb_scores(np.zeros(3), np.zeros(3, int), np.array(0), 0.1, np.array([False, True, False]))
    assert s.tolist() == [-np.inf, np.inf, -np.inf]


def test_ucb_rejects_negative_lambda():
    with pytest.raises(ValueError, match="-0.1"):
        ucb_scores(np.zeros(2), np.ones(2, int), np.array(2), -0.1, np.ones(2, bool))


def test_ucb_broadcasts_over_states():
    q = np.array([[0.0, 1.0], [2.0, 0.0]])
    counts = np.array([[1, 1], [1, 0]])
    s = ucb_scores(q, counts, np.array([1, 1]), 0.5, np.ones((2, 2), bool))
    # N(s) = 1: ln 1 = 0, no bonus yet.
    assert s.tolist() == [[0.0, 1.0], [2.0, np.inf]]


@st.composite
def ucb_inputs(draw):
    n = draw(st.integers(1, 12))
    q = draw(hnp.arrays(np.float64, n, elements=st.floats(-5, 5)))
    counts = draw(hnp.arrays(np.int64, n, elements=st.integers(0, 50)))
    total = draw(st.integers(int(counts.sum()), int(counts.sum()) + 100))
    cand = draw(hnp.arrays(np.bool_, n))
    lam = sorted(draw(st.lists(st.floats(0, 10), min_size=2, max_size=2)))
    return q, counts, np.array(total), cand, lam


@settings(max_examples=200, deadline=None)
@given(ucb_inputs())
def test_ucb_invariants(inputs):
    q, counts, total, cand, (lam1, lam2) = inputs
    s0 = ucb_scores(q, counts, total, 0.0, cand)
    s1 = ucb_scores(q, counts, total, lam1, cand)
    s2 = ucb_scores(q, counts, total, lam2, cand)
    tried = cand & (counts > 0)
    assert np.array_equal(s0[tried], q[tried])  # lambda 0 is greedy Q
    assert (s1[cand & (counts == 0)] == np.inf).all()
    assert (s1[~cand] == -np.inf).all()
    assert (s2 >= s1).all() and (s1 >= s0).all()  # monotone in lambda


def test_argmax_tiebreak_picks_the_larger_key_on_ties():
    scores = np.array([1.0, 3.0, 3.0, 2.0, 3.0])
    assert argmax_tiebreak(scores, np.array([0.9, 0.1, 0.7, 0.99, 0.2])) == 2
    assert argmax_tiebreak(scores, np.array([0.9, 0.8, 0.7, 0.99, 0.2])) == 1
    # No tie: the key does not matter.
    assert argmax_tiebreak(np.array([0.0, 5.0]), np.array([0.9, 0.0])) == 1
    # Infinite ties (untried actions) and rows.
    rows = np.array([[np.inf, -np.inf, np.inf], [0.0, 0.0, -1.0]])
    keys = np.array([[0.2, 0.9, 0.3], [0.4, 0.1, 0.9]])
    assert argmax_tiebreak(rows, keys).tolist() == [2, 0]


# -- candidate sets --------------------------------------------------------------------


def test_all_actions_admits_all_81(tea):
    spec = CandidateSpec.all_actions(tea)
    states = np.arange(tea.n_states)
    assert spec.mask(states, spec.start_depth).all()
    assert spec.mask(states, spec.start_depth).shape == (300, 81)
    assert spec.initial_depth == 9


def test_ground_truth_proposer_admits_the_9_variants_of_the_appropriate_behavior(tea):
    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer())
    assert (spec.start_depth == 1).all()
    mask = spec.mask(np.arange(tea.n_states), spec.start_depth)
    for s in range(tea.n_states):
        k, f, _ = tea.decode(s)
        b = tea.appropriate[k, f.index]
        assert np.flatnonzero(mask[s]).tolist() == list(range(b * N_LABELS, (b + 1) * N_LABELS))
    # Deeper sets add the next behaviors of the ranking, nine labels each.
    assert (spec.mask(np.arange(tea.n_states), np.full(tea.n_states, 3)).sum(axis=1) == 27).all()


def test_start_depth_skips_a_top_behavior_without_demonstrations(tea):
    available = np.ones(tea.n_actions, bool)
    remind = tea.behavior_index("remind")
    available[remind * N_LABELS : (remind + 1) * N_LABELS] = False
    available[tea.encode_action("invite", "other", "low")] = False  # a variant missing: no skip
    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer(), available)
    depth = spec.start_depth
    ranking = GroundTruthProposer().rank_behaviors(tea)
    for s in range(tea.n_states):
        k, f, _ = tea.decode(s)
        cand = np.flatnonzero(spec.mask(np.array(s), depth[s]))
        if f.value == "memory_lapse":
            second = ranking[s, 1]
            assert depth[s] == 2
            want = [a for a in range(second * N_LABELS, (second + 1) * N_LABELS) if available[a]]
            assert cand.tolist() == want
        else:
            assert depth[s] == 1 and len(cand) >= 8
    assert tea.encode_action("invite", "other", "low") not in np.flatnonzero(spec.mask(np.array(0), depth[0]))


def test_candidate_spec_rejects_bad_inputs(tea):
    with pytest.raises(ValueError, match="shape"):
        CandidateSpec.all_actions(tea, np.ones(80, bool))
    with pytest.raises(ValueError, match="no labeled behavior"):
        CandidateSpec.all_actions(tea, np.zeros(81, bool))

    class Short:
        name = "short"

        def rank_behaviors(self, activity):
            return np.zeros((10, activity.n_behaviors), int)

    with pytest.raises(ValueError, match="shape"):
        CandidateSpec.from_proposer(tea, Short())


def test_needs_expansion_semantics():
    cand = np.array([True, True, False])
    never = np.zeros(3, int)
    depth, B = np.array(1), 4
    # Every candidate tried twice, none helped: expand.
    assert needs_expansion(cand, np.array([2, 3, 0]), never, depth, B, 2)
    # One candidate tried only once: not yet.
    assert not needs_expansion(cand, np.array([2, 1, 0]), never, depth, B, 2)
    # Some candidate helped once: keep the set.
    assert not needs_expansion(cand, np.array([2, 3, 0]), np.array([0, 1, 0]), depth, B, 2)
    # Help by a non-candidate does not count.
    assert needs_expansion(cand, np.array([2, 3, 5]), np.array([0, 0, 5]), depth, B, 2)
    # An empty set always expands; nothing is left to admit: never.
    assert needs_expansion(np.zeros(3, bool), never, never, depth, B, 2)
    assert not needs_expansion(cand, np.array([2, 3, 0]), never, np.array(4), B, 2)
    # Row-wise over states.
    out = needs_expansion(np.stack([cand, cand]), np.array([[2, 2, 0], [2, 0, 0]]), np.zeros((2, 3), int), np.array([1, 1]), B, 2)
    assert out.tolist() == [True, False]
