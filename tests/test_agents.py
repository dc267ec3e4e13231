"""Tests of assistlearn.agents: the UCB score and the candidate sets.

The Q-learning agent that uses them, and its saved files, are in ``test_agents_qlearning.py``.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.learners import LEARNER_NAMES, learner_config, make_agent
from assistlearn.agents.rules import admit, argmax_keys, exhausted, ucb_choose
from assistlearn.agents.ucb import ucb_score
from assistlearn.states import N_LABELS
from assistlearn.users.env import AssistanceEnv


# -- the UCB score ---------------------------------------------------------------------


def scores(q, counts, visits, lam, cand):
    return np.array([ucb_score(q[a], counts[a], visits, lam) if cand[a] else -np.inf for a in range(len(q))])


def test_ucb_known_values():
    q = np.array([0.5, -0.2, 0.1, 0.3])
    counts = np.array([4, 1, 0, 2])
    cand = np.array([True, True, True, False])
    s = scores(q, counts, 16, 0.1, cand)
    assert s[0] == pytest.approx(0.5 + 0.1 * math.sqrt(math.log(16) / 4))
    assert s[1] == pytest.approx(-0.2 + 0.1 * math.sqrt(math.log(16) / 1))
    assert s[2] == np.inf  # untried candidate
    # Not a candidate, however promising: never chosen.
    assert ucb_choose(np.array([0.0, 9.0]), np.array([1, 1]), 2, 0.1, np.array([True, False]), np.zeros(2)) == 0


def test_ucb_has_no_bonus_before_a_second_visit():
    # N(s) = 1: ln 1 = 0.
    assert ucb_score(2.0, 1, 1, 0.5) == 2.0 and ucb_score(0.0, 0, 1, 0.5) == np.inf


@st.composite
def ucb_inputs(draw):
    n = draw(st.integers(1, 12))
    q = draw(hnp.arrays(np.float64, n, elements=st.floats(-5, 5)))
    counts = draw(hnp.arrays(np.int64, n, elements=st.integers(0, 50)))
    total = draw(st.integers(int(counts.sum()), int(counts.sum()) + 100))
    cand = draw(hnp.arrays(np.bool_, n))
    lam = sorted(draw(st.lists(st.floats(0, 10), min_size=2, max_size=2)))
    return q, counts, total, cand, lam


@settings(max_examples=200, deadline=None)
@given(ucb_inputs())
def test_ucb_invariants(inputs):
    q, counts, total, cand, (lam1, lam2) = inputs
    s0 = scores(q, counts, total, 0.0, cand)
    s1 = scores(q, counts, total, lam1, cand)
    s2 = scores(q, counts, total, lam2, cand)
    tried = cand & (counts > 0)
    assert np.array_equal(s0[tried], q[tried])  # lambda 0 is greedy Q
    assert (s1[cand & (counts == 0)] == np.inf).all()
    assert (s2 >= s1).all() and (s1 >= s0).all()  # monotone in lambda
    # The choice is a best-scoring candidate.
    a = ucb_choose(q, counts, total, lam1, cand, np.zeros(len(q)))
    assert (a == -1) == (not cand.any())
    if a >= 0:
        assert cand[a] and s1[a] == s1[cand].max()


def test_argmax_keys_picks_the_larger_key_on_ties():
    values = np.array([1.0, 3.0, 3.0, 2.0, 3.0])
    cand = np.ones(5, bool)
    assert argmax_keys(values, cand, np.array([0.9, 0.1, 0.7, 0.99, 0.2])) == 2
    assert argmax_keys(values, cand, np.array([0.9, 0.8, 0.7, 0.99, 0.2])) == 1
    # No tie: the key does not matter; non-candidates are never chosen.
    assert argmax_keys(np.array([0.0, 5.0]), np.ones(2, bool), np.array([0.9, 0.0])) == 1
    assert argmax_keys(np.array([0.0, 5.0]), np.array([True, False]), np.array([0.0, 0.9])) == 0
    assert argmax_keys(np.array([0.0]), np.array([False]), np.array([0.0])) == -1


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


def test_exhausted_semantics():
    cand = np.array([True, True, False])
    never = np.zeros(3, np.int64)
    # Every candidate tried twice on average, none helped: exhausted.
    assert exhausted(cand, np.array([2, 3, 0]), never, 2)
    # Not enough tries on average: not yet.
    assert not exhausted(cand, np.array([2, 1, 0]), never, 2)
    # A candidate never tried: not yet.
    assert not exhausted(cand, np.array([4, 0, 0]), never, 2)
    # Some candidate helped once: keep the set.
    assert not exhausted(cand, np.array([2, 3, 0]), np.array([0, 1, 0]), 2)
    # Help by a non-candidate does not count.
    assert exhausted(cand, np.array([2, 3, 5]), np.array([0, 0, 5]), 2)
    # An empty set is exhausted.
    assert exhausted(np.zeros(3, bool), never, never, 2)


def test_admit_widens_an_exhausted_state_until_a_behavior_is_left():
    rank_pos = np.array([[0, 1, 2]])
    available = np.ones(3 * N_LABELS, bool)
    depth, open_labels = np.array([1]), np.zeros(1, bool)
    counts = np.zeros(3 * N_LABELS, np.int64)
    counts[:N_LABELS] = 2
    out = np.zeros(3 * N_LABELS, bool)
    n = admit(rank_pos[0], available, depth, open_labels, 0, False, np.zeros(N_LABELS, np.int64), counts,
              np.zeros_like(counts), 2, out)
    assert depth[0] == 2 and n == 2 * N_LABELS and out[: 2 * N_LABELS].all() and not out[2 * N_LABELS :].any()


# -- the Stable-Baselines3 contract, for every learner ----------------------------
@pytest.mark.parametrize("name", LEARNER_NAMES)  # every learner a user may choose ("limit" needs the truth)
def test_learn_returns_self_and_predict_has_no_side_effects(tiny_activity, tiny_model, name):

    def twin():
        return make_agent(CandidateSpec.all_actions(tiny_activity), learner_config(name), seed=3)

    def saved(agent) -> bytes:
        buffer = io.BytesIO()
        agent.save(buffer)
        return buffer.getvalue()

    def env():
        return AssistanceEnv(tiny_activity, tiny_model(0.9).profile)

    agent, untouched = twin(), twin()
    assert agent.learn(env(), 4, env_seed=1) is agent  # learn -> self, its history on an attribute
    assert untouched.learn(env(), 4, env_seed=1).history_ == agent.history_ and len(agent.history_) == 4
    before = saved(agent)
    for state in range(tiny_activity.n_states):
        for deterministic in (True, False):
            action, hidden = agent.predict(state, deterministic=deterministic)
            assert 0 <= action < tiny_activity.n_actions and hidden is None
    assert saved(agent) == before  # predict changed nothing the policy holds ...
    # ... nor anything it learns from next: the same turns as an agent that never predicted.
    assert agent.learn(env(), 3, env_seed=2).history_ == untouched.learn(env(), 3, env_seed=2).history_
    assert saved(agent) == saved(untouched)
