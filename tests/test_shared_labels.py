"""The shared-labels learner: which labels helped a user is learned once, for every state."""

from __future__ import annotations

import io

import numpy as np
import pytest

from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.rules import candidates
from assistlearn.agents.qlearning import QLearningUCB, shared_labels_config
from assistlearn.errors import ModelFileError
from assistlearn.experiments.personalization import PersonalizationConfig, run_personalization, summarize
from assistlearn.states import N_LABELS

SHARED = shared_labels_config()


def test_helpful_labels_are_those_that_helped_or_all_before_any_did():
    rank_pos, available, out = np.array([0]), np.ones(N_LABELS, bool), np.zeros(N_LABELS, bool)
    assert candidates(rank_pos, available, 1, True, np.zeros(N_LABELS, np.int64), False, out) == N_LABELS and out.all()
    counts = np.zeros(N_LABELS, np.int64)
    counts[4] = 3
    assert candidates(rank_pos, available, 1, True, counts, False, out) == 1 and np.flatnonzero(out).tolist() == [4]
    # A state that opened every label, or the paper's learner (no narrowing), keeps them all.
    assert candidates(rank_pos, available, 1, True, counts, True, out) == N_LABELS
    assert candidates(rank_pos, available, 1, False, counts, False, out) == N_LABELS
    # None of the state's variants has a helpful label: all of them stay.
    available[4] = False
    assert candidates(rank_pos, available, 1, True, counts, False, out) == N_LABELS - 1


def test_a_label_that_helped_in_one_state_narrows_every_other_state(tea):
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), SHARED, seed=0)
    first = tea.encode(*tea.start)
    other = tea.encode("teabag", "focused", "completed")
    assert agent.candidate_mask(other).sum() == N_LABELS
    helped = agent.act(first)
    agent.update(first, helped, 0.0, other, terminated=False)
    assert np.flatnonzero(agent.candidate_mask(other)).tolist() == [
        tea.behavior_index(tea.behavior_ids[int(tea.appropriate[tea.step_index("teabag"), 0])]) * N_LABELS + helped % N_LABELS
    ]
    # The paper's learner keeps every label.
    plain = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), seed=0)
    plain.update(first, helped, 0.0, other, terminated=False)
    assert plain.candidate_mask(other).sum() == N_LABELS


def test_a_state_whose_narrowed_candidates_never_help_opens_every_label(tea):
    agent = QLearningUCB(CandidateSpec.all_actions(tea), SHARED, seed=0)
    first, s = tea.encode(*tea.start), tea.encode("teabag", "focused", "completed")
    agent.update(first, 0, 0.0, s, terminated=False)  # label 0 helped somewhere
    narrowed = agent.candidate_mask(s)
    assert narrowed.sum() == tea.n_behaviors  # every behavior, label 0 only
    for _ in range(agent.config.fallback_after * tea.n_behaviors):
        agent.update(s, agent.act(s), -0.4, s, terminated=False)
    assert not agent.open_labels[s]
    agent.act(s)  # exhausted and no behavior left to admit: all labels
    assert agent.open_labels[s] and agent.candidate_mask(s).sum() == tea.n_actions


def test_save_load_round_trips_the_label_statistics_through_bytes(tea, tmp_path):
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), SHARED, seed=5)
    s = tea.encode(*tea.start)
    for _ in range(30):
        a = agent.act(s)
        agent.update(s, a, 0.0 if a % 3 == 0 else -0.4, s, terminated=False)
    agent.open_labels[7] = True
    buffer = io.BytesIO()
    agent.save(buffer)
    back = QLearningUCB.load(io.BytesIO(buffer.getvalue()))
    for name in ("q", "counts", "helped", "visits", "depth", "keys", "label_helped", "open_labels"):
        assert np.array_equal(getattr(back, name), getattr(agent, name)), name
    assert back.config == agent.config
    with pytest.raises(ModelFileError, match="policy 7"):
        QLearningUCB.load(io.BytesIO(b"not a zip"), source="policy 7")


def test_a_file_without_label_statistics_loads_them_empty(tea, tmp_path):
    agent = QLearningUCB(CandidateSpec.from_proposer(tea, GroundTruthProposer()), seed=1)
    path = agent.save(tmp_path / "p.npz")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k not in ("label_helped", "open_labels")}
    np.savez_compressed(tmp_path / "old.npz", **arrays)
    back = QLearningUCB.load(tmp_path / "old.npz")
    assert not back.label_helped.any() and not back.open_labels.any()
    assert np.array_equal(back.q, agent.q)


def test_shared_labels_cost_a_90_percent_user_fewer_lapses_and_end_better_than_the_paper_learner(tea):
    # Not a fixed number: the comparison of the two learners on the same paired
    # runs (same users, seeds and episodes).
    config = PersonalizationConfig(users=("user2", "user5"), compliances=(0.9,), n_runs=2, n_episodes=150, seed=3)
    methods = {"lfd_rl": GroundTruthProposer(), "rl_only": None}
    paper = summarize(run_personalization(tea, methods, config).records)
    ours = summarize(run_personalization(tea, methods, PersonalizationConfig(**{**config.__dict__, "learner": SHARED})).records)
    assert [p.method for p in paper] == [o.method for o in ours] == ["lfd_rl", "rl_only"]
    for p, o in zip(paper, ours):
        # Lapses: the undesirable user states (distracted, memory lapse, ...) the user went through.
        assert o.undesirable_total < p.undesirable_total, (o.method, o.undesirable_total, p.undesirable_total)
        assert o.final_return > p.final_return
    lfd = next(r for r in ours if r.method == "lfd_rl")
    rl = next(r for r in ours if r.method == "rl_only")
    assert lfd.converged_users == 2 and lfd.convergence_mean * 5 <= rl.convergence_mean
