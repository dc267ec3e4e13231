"""The learned groupings of the pooled learner (agents/blocks.py): known answers, the stages prior, a rare state borrowing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import betaln

from assistlearn.agents import blocks
from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
from assistlearn.agents.pooled import PooledConfig, PooledLearner, block_layout, level_cells
from assistlearn.states import N_FUNCTIONING, N_LABELS


def test_no_evidence_is_one_group_and_opposite_evidence_splits():
    empty = np.zeros((6, 4))
    assert blocks.cluster(empty, empty, True).tolist() == [0] * 6
    succ = np.zeros((6, 4))
    fail = np.zeros((6, 4))
    succ[:3, 0], fail[:3, 1] = 20, 20  # items 0-2: entry 0 helps, entry 1 fails
    succ[3:, 1], fail[3:, 0] = 20, 20  # items 3-5: the other way round
    assert blocks.cluster(succ, fail, True).tolist() == [0, 0, 0, 1, 1, 1]


def test_shared_failures_do_not_merge_groups_that_a_helping_label_tells_apart():
    # Two steps alike in the wrong labels every user fails with (entries 0-7 failed twice
    # in each); label 8 helped the first step three times and failed the second three
    # times. Under a uniform prior per entry the sixteen shared failures outvote it (log
    # Bayes factor of the merge +2.5) and the steps merge; with the prior that expects
    # most labels not to help, shared failures say little (-2.0: apart).
    succ = np.zeros((2, 9))
    fail = np.zeros((2, 9))
    fail[:, :8] = 2
    succ[0, 8], fail[1, 8] = 3, 3
    assert blocks.cluster(succ, fail, False).tolist() == [0, 1]


def _bell(n):
    # Bell numbers exactly, by the recurrence B(m + 1) = sum_k C(m, k) B(k).
    bell = [1]
    for m in range(n):
        bell.append(sum(math.comb(m, k) * bell[k] for k in range(m + 1)))
    return bell[n]


def _runs(group):
    # Whether each group is one run of consecutive items, written independently.
    return all(np.ptp(np.flatnonzero(group == g)) + 1 == (group == g).sum() for g in set(group.tolist()))


@pytest.mark.parametrize("n", [1, 2, 3, 5, 12, 20])
def test_the_stages_prior_is_the_mixture_it_says(n):
    # P(partition) = q [in runs] / 2**(n-1) + (1 - q) / Bell(n): its log odds, runs against not.
    q = blocks.STAGES_PRIOR
    runs, other = q / 2 ** (n - 1) + (1 - q) / _bell(n), (1 - q) / _bell(n)
    assert blocks.stage_penalty(n) == pytest.approx(math.log(runs / other), rel=1e-12)


def test_in_runs():
    assert blocks.in_runs(np.array([0, 0, 1, 1, 2]))
    assert not blocks.in_runs(np.array([0, 1, 0]))
    assert not blocks.in_runs(np.array([0, 0, 1, 2, 2, 1]))


def test_the_stages_prior_keeps_far_steps_apart_on_thin_evidence():
    # Twelve steps: the ten in the middle helped by entry 1 (well known); the first and the
    # last step helped once each by entry 0. Unordered items with that little evidence in
    # common merge; steps do not: a merge of the first with the last would split a group
    # across the activity. (Enough evidence still does: test_relearn_finds_a_product_partition.)
    succ = np.zeros((12, 2))
    fail = np.zeros((12, 2))
    succ[1:11, 1], fail[1:11, 0] = 5, 2
    succ[[0, 11], 0], fail[[0, 11], 1] = 1, 1
    assert blocks.cluster(succ, fail, False).tolist() == [0] + [1] * 10 + [0]
    assert blocks.cluster(succ, fail, True).tolist() == [0] + [1] * 10 + [2]


def _objective(succ, fail, group, ordered):
    # The partition's log posterior, written independently: sum over groups and entries of
    # log B(s + a, f + b) - log B(a, b) (non-empty entries), log(MERGE_ODDS) per merge, and for
    # ordered items the stages prior (a partition not in runs pays its log odds).
    a, b = blocks.PRIOR_HELP, blocks.PRIOR_FAIL
    total = (len(group) - len(set(group))) * np.log(blocks.MERGE_ODDS)
    if ordered and not _runs(group):
        n, q = len(group), blocks.STAGES_PRIOR
        total -= math.log1p(q / (1 - q) * _bell(n) / 2 ** (n - 1))
    for g in set(group):
        s, f = succ[group == g].sum(0), fail[group == g].sum(0)
        seen = s + f > 0
        total += (betaln(s[seen] + a, f[seen] + b) - betaln(a, b)).sum()
    return total


@pytest.mark.parametrize("ordered", [False, True])
@pytest.mark.parametrize("seed", range(30))
def test_no_single_move_raises_the_posterior_of_the_learned_partition(seed, ordered):
    # Greedy merging alone leaves partitions that moving one item improves (for several of
    # these seeds); the refinement ends only where no move of one item to another group,
    # or to a group of its own, raises the posterior.
    rng = np.random.default_rng(seed)
    n, d = 8, 12
    truth = rng.integers(0, 3, n)
    p = rng.uniform(0, 1, (3, d)) ** 3
    tries = rng.integers(0, 6, (n, d)).astype(float)
    succ = rng.binomial(tries.astype(int), p[truth]).astype(float)
    fail = tries - succ
    group = blocks.cluster(succ, fail, ordered)
    best = _objective(succ, fail, group, ordered)
    for i in range(n):
        for target in [*set(group.tolist()), n]:  # n: a group of its own
            moved = group.copy()
            moved[i] = target
            assert _objective(succ, fail, moved, ordered) <= best + 1e-9, (i, target)


def _product_counts(n_steps, step_block, fnc_block, n=6):
    # step_functioning counts of a user whose label depends on (step block, functioning block):
    # the good label helped n times, every other label failed twice.
    succ = np.zeros((n_steps, N_FUNCTIONING, N_LABELS))
    fail = np.full_like(succ, 2.0)
    for k in range(n_steps):
        for f in range(N_FUNCTIONING):
            good = (2 * step_block[k] + fnc_block[f]) % N_LABELS
            succ[k, f, good], fail[k, f, good] = n, 0.0
    return succ, fail


@pytest.mark.parametrize("step_block, fnc_block", [
    ([0] * 6 + [1] * 6, [0, 1, 1, 0, 1]),
    ([0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2], [0, 0, 0, 0, 0]),  # not contiguous: any partition
])
def test_relearn_finds_a_product_partition_and_sums_its_cells(step_block, fnc_block):
    K = len(step_block)
    config = PooledConfig()
    cells = level_cells(config, K, 1)
    sf, blk = block_layout(config, cells)
    C = int(cells.max()) + 1
    succ, fail, cusum = np.zeros(C), np.zeros(C), np.zeros(C)
    s, f = _product_counts(K, step_block, fnc_block)
    succ[sf: sf + s.size], fail[sf: sf + f.size] = s.ravel(), f.ravel()
    remap = blocks.initial_remap(C, blk, K * N_FUNCTIONING)
    blocks.relearn(remap, succ, fail, cusum, sf, blk, K)
    group = (remap[blk + np.arange(K * N_FUNCTIONING) * N_LABELS] - blk) // N_LABELS
    pairs = np.array([[step_block[k], fnc_block[f]] for k in range(K) for f in range(N_FUNCTIONING)])
    # Same block pair <=> same learned group.
    same_truth = (pairs[:, None, :] == pairs[None, :, :]).all(-1)
    assert np.array_equal(same_truth, group[:, None] == group[None, :])
    for g in np.unique(group):  # the block's counts are its members' sums
        members = np.flatnonzero(group == g)
        assert succ[blk + g * N_LABELS: blk + (g + 1) * N_LABELS].tolist() == s.reshape(-1, N_LABELS)[members].sum(0).tolist()


@pytest.mark.parametrize("learned", [True, False])
def test_a_state_never_met_borrows_from_its_learned_blocks(tea, learned):
    # A user who prefers label 2 in the activity's second half when distracted or apathetic,
    # label 7 elsewhere; the pair (last step, distracted) is never met. The fixed groupings
    # disagree about it (its step says 7, its functioning state says half 2, half 7); the
    # learned blocks (second half) x (distracted, apathetic) say 2.
    # Every state is fed in order, both labels each time: runs of a label's failures over
    # the second half that a coarse level's change test would read as a change (no robot
    # tries a label so), so the test is off here; borrowing is what is tested.
    levels = PooledConfig().levels if learned else tuple(v for v in PooledConfig().levels if v != "blocks")
    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer())
    agent = PooledLearner(spec, PooledConfig(levels=levels, threshold=1e9), seed=0)
    half = tea.n_steps // 2
    target = tea.encode(tea.step_ids[-1], "distracted", "idle")

    def first(s, label):
        return int(np.argmin(spec.rank_position[s])) * N_LABELS + label

    for _ in range(4):
        agent.update(0, first(0, 7), 0.0, 0, True)  # an activity ends: the groupings are learned
        for s in range(tea.n_states):
            k, f, _ = tea.decode(s)
            if tea.decode(target)[:2] == (k, f):
                continue
            good = 2 if (k >= half and f.name in ("DISTRACTED", "APATHETIC")) else 7
            for label in (2, 7):
                agent.update(s, first(s, label), 0.0 if label == good else -0.4, s, False)
    p2, p7 = (agent.helped_probability(target, first(target, label)) for label in (2, 7))
    assert (p2 > 0.9 > 0.1 > p7) if learned else abs(p2 - p7) < 0.2


@pytest.mark.parametrize("s, f", [(0.0, 0.0), (3.0, 5.0), (0.0, 7.0), (2.5, 1.0), (blocks._TABLE - 1.0, 2.0),
                                  (blocks._TABLE + 3.0, 4.0), (1e7, 0.0)])
def test_an_entrys_tabled_lgamma_is_the_formula(s, f):
    # Whole counts in the tables' range are looked up, others computed; both are the same number.
    a, b = blocks.PRIOR_HELP, blocks.PRIOR_FAIL
    expected = betaln(s + a, f + b) - betaln(a, b)
    scale = math.lgamma(s + f + a + b) + 1.0  # the terms cancel: an error of their size is float's
    assert blocks._entry(s, f) == pytest.approx(expected, abs=1e-14 * scale)


def test_the_merged_run_test_is_the_run_test_of_the_merged_partition():
    rng = np.random.default_rng(3)
    seen = np.zeros(8, dtype=np.bool_)
    for _ in range(300):
        group = rng.integers(0, 4, 8)
        i, j = sorted(rng.choice(4, 2, replace=False))
        merged = np.where(group == j, i, group)
        assert blocks._runs(group, i, j, seen) == _runs(merged) == blocks.in_runs(merged)


def test_a_failure_splits_the_blocks_before_the_activity_ends(tea):
    # A new user's first activity: the label that helped at the first steps fails at a later one.
    # The blocks are learned again at that failure (blocks.due), not only when the activity ends,
    # so the rest of this activity already tells the two stages apart.
    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer())
    agent = PooledLearner(spec, PooledConfig(), seed=0)
    first_cell = agent.remap.copy()

    def focused(k):
        return tea.encode(tea.step_ids[k], "focused", "idle")

    def action(s, label):
        return int(np.argmin(spec.rank_position[s])) * N_LABELS + label

    for k in range(4):
        agent.update(focused(k), action(focused(k), 7), 0.0, focused(k + 1), False)
    assert np.array_equal(agent.remap, first_cell)  # helps alike: still one block
    agent.update(focused(6), action(focused(6), 7), -0.4, focused(6), False)  # step 6's first try
    _, blk = agent._layout
    block_of = lambda k: agent.remap[blk + (k * N_FUNCTIONING) * N_LABELS]  # noqa: E731
    assert block_of(6) != block_of(0)
    split = agent.remap.copy()
    agent.update(focused(1), action(focused(1), 7), -0.4, focused(1), False)  # a lapse where much is known
    assert np.array_equal(agent.remap, split)  # waits for the activity's end
    agent.update(focused(1), action(focused(1), 7), 0.0, focused(2), True)
    assert block_of(1) == block_of(0)


def test_a_relearn_that_finds_the_same_blocks_leaves_the_level_as_it_is():
    # Between relearns every outcome counts in the blocks level as in every other, and its change
    # tests run; relearning the same partitions must not restart them (nor refill a cell a change
    # forgot from members that still remember).
    step_block, fnc_block = [0] * 6 + [1] * 6, [0, 1, 1, 0, 1]
    K = len(step_block)
    config = PooledConfig()
    cells = level_cells(config, K, 1)
    sf, blk = block_layout(config, cells)
    C = int(cells.max()) + 1
    succ, fail, cusum = np.zeros(C), np.zeros(C), np.zeros((C, 3))
    s, f = _product_counts(K, step_block, fnc_block)
    succ[sf: sf + s.size], fail[sf: sf + f.size] = s.ravel(), f.ravel()
    remap = blocks.initial_remap(C, blk, K * N_FUNCTIONING)
    blocks.relearn(remap, succ, fail, cusum, sf, blk, K)
    learned = remap.copy()
    cusum[blk: blk + 4 * N_LABELS] = 1.5  # the block cells' tests under way
    succ[blk: blk + N_LABELS] = 0.0  # a change forgot the first block
    before = (succ.copy(), fail.copy(), cusum.copy())
    blocks.relearn(remap, succ, fail, cusum, sf, blk, K)
    assert np.array_equal(remap, learned)
    for now, then in zip((succ, fail, cusum), before):
        assert np.array_equal(now, then)
