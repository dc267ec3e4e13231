"""Learned groupings (Numba): which steps, and which functioning states, go together for this user.

The pooled learner's fixed groupings (all states, the same functioning state, the
same step, ...) cannot express a person whose preferences follow the stage of
the activity *and* the kind of situation at once (firm and plain in the first
steps when focused, gentle and animated later when distracted): the grouping
that fits is a product of a partition of the steps and a partition of the
functioning states, and it is the person's own. The ``blocks`` level learns it.

* **The data.** The evidence of the ``step_functioning`` level: per (step,
  functioning state, label), how often the label helped and failed.
* **The partitions.** Steps are grouped by how alike that evidence is across
  functioning states and labels; functioning states by how alike it is across
  steps and labels. Both by greedy Bayesian agglomerative merging (:func:`cluster`):
  two groups merge while one Beta prior per entry for both explains their counts
  as well as one for each: the Bayes factor of the merge times the prior odds
  :data:`MERGE_ODDS` is at least 1; then single items move between groups while
  that raises the same posterior (:func:`_refine`). The prior expects most labels
  not to help (:data:`PRIOR_HELP`): failures shared by two groups are what every
  user shows, not a sign that the groups are one. The steps are in order, and the
  prior over their partitions gives half its weight to stages, runs of consecutive
  steps (:data:`STAGES_PRIOR`): two far steps alike on thin evidence stay apart.
  With no evidence every merge is neutral, so a new user starts with one block: the
  ``all`` grouping; blocks split off as the evidence disagrees.
* **The level.** Cells keyed by (step block, functioning block, label): a rare
  state (say, memory lapse at the last step, never met) borrows from the states of
  its step's block in its functioning state's block, which may be common. The
  level's counts are the sums of its members' ``step_functioning`` counts,
  recomputed when the partitions change (:func:`relearn`, at the end of each
  activity and after a failure where nothing was known: :func:`due`); between, each outcome counts in it as
  in every level, and its change tests run on.

The level is addressed through ``remap``: every cell of every level is
``remap[cells[level, s, a]]``; the identity, except that the ``blocks`` level's
cells (numbered like ``step_functioning``'s) point at their block's cells.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..states import N_ACTIVITY, N_FUNCTIONING, N_LABELS

_F = N_FUNCTIONING
_L = N_LABELS

MERGE_ODDS = 1.0
"""Prior odds that two groups of steps (or of functioning states) share the user's preferences:
even, so the evidence alone decides. (Odds of 3:1 for the simpler explanation, measured on
seed 0 of the bundled population, kept mixed users' blocks together too long: 2 of 10 within
0.1 of their optimum after 30 episodes at 90% compliance against 3, and 74 undesirable states
until convergence at 100% against 53.)"""
_LOG_MERGE = math.log(MERGE_ODDS)


PRIOR_HELP = 1.0 / 8.0
PRIOR_FAIL = 1.0
"""The Beta prior of a label's P(helped) in a group when clustering: mean 1/9, one of the nine
labeled variants helps. A label that fails in two groups then says little about whether they
are one (most labels fail everywhere); one that helps in both, or helps in one and fails in
the other, says much. With Beta(1, 1) (sessions 4-5) the many shared failures of wrong labels
outweighed the one label that told two step segments apart: the step partition after 30
episodes at 90% compliance was right in 8 of 30 runs of six mixed users, 11 of 30 with this
prior (and the functioning partition 15 and 20 of 30)."""
_LOG_B0 = math.lgamma(PRIOR_HELP) + math.lgamma(PRIOR_FAIL) - math.lgamma(PRIOR_HELP + PRIOR_FAIL)


STAGES_PRIOR = 0.5
"""Prior probability that the user's step groups are stages: runs of consecutive steps.

The activity is a sequence, and what a person needs often follows its stages (setting out,
the kettle, serving); but a person may need the same firm help at two steps far apart (both
with hot water). So the prior over partitions of the steps is a mixture: with this
probability a partition into runs, uniform among the ``2 ** (K - 1)`` of them; otherwise any
partition, uniform among all ``Bell(K)``. No partition is ruled out; one into runs is
:func:`stage_penalty` likelier (in log) than one that splits a group across the activity."""


@njit(cache=True)
def stage_penalty(n):
    """Log prior odds of a partition of ``n`` ordered items into runs against one that is not.

    ``log(1 + q / (1 - q) * Bell(n) / 2 ** (n - 1))`` for ``q =`` :data:`STAGES_PRIOR`
    (see there); 7.6 for the 12 steps of the tea-making activity. Bell numbers by the Bell
    triangle in floating point (exact to ``n`` of 20; infinite past 200: runs only).
    """
    row = np.zeros(n + 1)
    row[0] = 1.0
    size = 1
    for _ in range(n - 1):
        nxt = np.zeros(n + 1)
        nxt[0] = row[size - 1]
        for j in range(size):
            nxt[j + 1] = nxt[j] + row[j]
        row = nxt
        size += 1
    bell = row[size - 1]
    return math.log1p(STAGES_PRIOR / (1.0 - STAGES_PRIOR) * bell / 2.0 ** (n - 1))


@njit(cache=True)
def in_runs(group):
    """Whether every group of ``group`` (items in order) is one run of consecutive items."""
    return _runs(group, -1, -1, np.zeros(group.shape[0], dtype=np.bool_))


@njit(cache=True)
def _runs(group, i, j, seen):
    # in_runs of ``group`` with group j read as group i (-1, -1: as it is); ``seen`` is scratch.
    seen[:] = False
    prev = -1
    for m in range(group.shape[0]):
        g = i if group[m] == j else group[m]
        if g == prev:
            continue
        if seen[g]:
            return False
        seen[g] = True
        prev = g
    return True


_TABLE = 1 << 14
"""Counts below this are looked up in the tables of :func:`_entry` (they are whole numbers)."""


@njit(cache=True)
def _lgamma_table(n, offset):
    out = np.empty(n)
    for i in range(n):
        out[i] = math.lgamma(i + offset)
    return out


_LG_HELP = _lgamma_table(_TABLE, PRIOR_HELP)
_LG_FAIL = _lgamma_table(_TABLE, PRIOR_FAIL)
_LG_BOTH = _lgamma_table(2 * _TABLE, PRIOR_HELP + PRIOR_FAIL)


@njit(cache=True)
def _lgamma(table, x, offset):
    # lgamma(x + offset): from the table for a whole x it covers (the same number, computed once).
    if 0.0 <= x < table.shape[0] and x == math.floor(x):
        return table[int(x)]
    return math.lgamma(x + offset)


@njit(cache=True)
def _entry(s, f):
    # log marginal likelihood of one entry's counts under the Beta(PRIOR_HELP, PRIOR_FAIL) prior.
    # The clustering spends its time here: the lgamma of whole counts come from tables.
    both = _lgamma(_LG_BOTH, s + f, PRIOR_HELP + PRIOR_FAIL)
    return _lgamma(_LG_HELP, s, PRIOR_HELP) + _lgamma(_LG_FAIL, f, PRIOR_FAIL) - both - _LOG_B0


@njit(cache=True)
def _log_ml(gs, gf, i, j=-1):
    # log marginal likelihood of group i's Bernoulli counts (with j >= 0: of groups i and j
    # together), one Beta prior per entry (empty entries add 0). Summed in place: the merge
    # scores of every pair are computed at each relearn.
    total = 0.0
    for e in range(gs.shape[1]):
        s, f = gs[i, e], gf[i, e]
        if j >= 0:
            s, f = s + gs[j, e], f + gf[j, e]
        if s + f > 0.0:
            total += _entry(s, f)
    return total


@njit(cache=True)
def _merge_score(gs, gf, ml, i, j):
    # log Bayes factor of merging groups i and j.
    return _log_ml(gs, gf, i, j) - ml[i] - ml[j]


@njit(cache=True)
def _stage_term(group, penalty, seen, i=-1, j=-1):
    # The partition's prior term: 0 in runs, -penalty otherwise (0 for unordered items); with
    # i, j: that of the partition with groups i and j merged. ``seen`` is scratch.
    return 0.0 if penalty == 0.0 or _runs(group, i, j, seen) else -penalty


@njit(cache=True)
def cluster(succ, fail, ordered):
    """``(n,)`` group of each of ``n`` items with counts ``succ[i], fail[i]`` (``(n, d)``).

    Greedy agglomerative: merge the pair with the largest log posterior gain (the
    Bayes factor, times :data:`MERGE_ODDS`, and for ``ordered`` items the stages
    prior's :func:`stage_penalty` when a merge breaks or restores runs) while it
    is at least 0; ties to the first pair in order. Groups are numbered from 0 by
    their first member. The pairs' factors are kept, and only the merged group's
    are computed again after a merge.
    """
    n, d = succ.shape
    group = np.arange(n)
    gs = succ.copy()
    gf = fail.copy()
    alive = np.ones(n, dtype=np.bool_)
    ml = np.empty(n)
    for i in range(n):
        ml[i] = _log_ml(gs, gf, i)
    score = np.full((n, n), -np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            score[i, j] = _merge_score(gs, gf, ml, i, j)
    penalty = stage_penalty(n) if ordered else 0.0
    seen = np.zeros(n, dtype=np.bool_)
    while True:
        best, bi, bj = -np.inf, -1, -1
        now = _stage_term(group, penalty, seen)
        for i in range(n):
            if not alive[i]:
                continue
            for j in range(i + 1, n):
                if alive[j]:
                    gain = score[i, j] + (_stage_term(group, penalty, seen, i, j) - now if ordered else 0.0)
                    if gain > best:
                        best, bi, bj = gain, i, j
        if bi < 0 or best < -_LOG_MERGE:
            break
        gs[bi] += gs[bj]
        gf[bi] += gf[bj]
        ml[bi] = _log_ml(gs, gf, bi)
        alive[bj] = False
        for m in range(n):
            if group[m] == bj:
                group[m] = bi
            if alive[m] and m != bi:
                lo, hi = min(m, bi), max(m, bi)
                score[lo, hi] = _merge_score(gs, gf, ml, lo, hi)
    _refine(succ, fail, group, penalty, seen)
    out = np.empty(n, dtype=np.int64)
    ids = np.full(n, -1)
    k = 0
    for m in range(n):
        if ids[group[m]] < 0:
            ids[group[m]] = k
            k += 1
        out[m] = ids[group[m]]
    return out


@njit(cache=True)
def _join_gain(gs, gf, b, succ, fail, i):
    # log ML gained by adding item i's counts to group b's (only i's non-empty entries change).
    total = 0.0
    for e in range(succ.shape[1]):
        s, f = succ[i, e], fail[i, e]
        if s + f > 0.0:
            a, c = gs[b, e], gf[b, e]
            total += _entry(a + s, c + f) - _entry(a, c)
    return total


@njit(cache=True)
def _refine(succ, fail, group, penalty, seen):
    """Move single items between groups while that raises the partition's posterior.

    Greedy merging cannot undo a merge made on little evidence (two steps alike in
    their common states, merged before their rare states disagreed); moving one
    item at a time to the group (or a group of its own) that explains its counts
    best, until none moves, can. Each move raises the same objective the merges
    do (the sum of the groups' log marginal likelihoods, ``log(MERGE_ODDS)`` per
    merge, and ``-penalty`` for a partition of ordered items not in runs, see
    :func:`stage_penalty`), so it ends.
    """
    n = succ.shape[0]
    gs = np.zeros_like(succ)
    gf = np.zeros_like(fail)
    size = np.zeros(n, dtype=np.int64)
    for m in range(n):
        gs[group[m]] += succ[m]
        gf[group[m]] += fail[m]
        size[group[m]] += 1
    for _ in range(n):
        moved = False
        for i in range(n):
            b0 = group[i]
            gs[b0] -= succ[i]
            gf[b0] -= fail[i]
            size[b0] -= 1
            best_b = b0
            best = _join_gain(gs, gf, b0, succ, fail, i) + (_LOG_MERGE if size[b0] > 0 else 0.0)
            best += _stage_term(group, penalty, seen)
            empty_seen = size[b0] == 0
            for b in range(n):
                if b == b0:
                    continue
                if size[b] > 0:
                    g = _join_gain(gs, gf, b, succ, fail, i) + _LOG_MERGE
                elif not empty_seen:
                    empty_seen = True
                    g = _join_gain(gs, gf, b, succ, fail, i)
                else:
                    continue
                group[i] = b
                g += _stage_term(group, penalty, seen)
                group[i] = b0
                if g > best + 1e-9:
                    best, best_b = g, b
            group[i] = best_b
            gs[best_b] += succ[i]
            gf[best_b] += fail[i]
            size[best_b] += 1
            moved = moved or best_b != b0
        if not moved:
            break


@njit(cache=True)
def due(succ, fail, sf_offset, s, helped, proposed, terminated):
    """Whether to learn the partitions again after a try of state ``s``: at the end of an activity,
    and after a failure of a proposed behavior in a (step, functioning state) pair that had no
    evidence before it.

    That failure is news about the blocks: the pair's first try was the label the pool expected,
    the one that helps a neighbour, and it failed here, so the pair may belong elsewhere (a new
    stage of the activity, another kind of situation). A new user's first activity is made of
    such tries, and with the blocks learned only at an activity's end it had none
    (docs/personalization.md, session 18). Later failures, in pairs with evidence, wait for the
    activity's end: at 90% compliance one is as likely a chance lapse as news.
    """
    if terminated:
        return True
    if helped or not proposed or sf_offset < 0:
        return False
    first = sf_offset + (s // N_ACTIVITY) * _L  # the pair's cells: (step, functioning) is s // N_ACTIVITY
    tries = 0.0
    for lab in range(_L):
        tries += succ[first + lab] + fail[first + lab]
    return tries <= 1.0  # this failure is the pair's only evidence


def initial_remap(n_cells: int, blocks_offset: int, n_pairs: int) -> np.ndarray:
    """The identity over ``n_cells``, with every (step, functioning) pair of the ``blocks`` level in block 0."""
    remap = np.arange(n_cells, dtype=np.int64)
    if blocks_offset >= 0:
        first = blocks_offset + np.arange(n_pairs * _L)
        remap[first] = blocks_offset + first % _L
    return remap


@njit(cache=True)
def _same_blocks(remap, blocks_offset, step_block, fnc_block):
    # Whether the blocks level already points at these partitions' blocks.
    for k in range(step_block.shape[0]):
        for f in range(_F):
            first = blocks_offset + (k * _F + f) * _L
            if remap[first] != blocks_offset + (step_block[k] * _F + fnc_block[f]) * _L:
                return False
    return True


@njit(cache=True)
def relearn(remap, succ, fail, cusum, sf_offset, blocks_offset, n_steps):
    """Learn the partitions from the ``step_functioning`` counts; point and refill the ``blocks`` level."""
    if blocks_offset < 0:
        return
    K = n_steps
    by_step_s = np.empty((K, _F * _L))
    by_step_f = np.empty((K, _F * _L))
    by_fnc_s = np.empty((_F, K * _L))
    by_fnc_f = np.empty((_F, K * _L))
    for k in range(K):
        for f in range(_F):
            for lab in range(_L):
                c = sf_offset + (k * _F + f) * _L + lab
                by_step_s[k, f * _L + lab] = succ[c]
                by_step_f[k, f * _L + lab] = fail[c]
                by_fnc_s[f, k * _L + lab] = succ[c]
                by_fnc_f[f, k * _L + lab] = fail[c]
    step_block = cluster(by_step_s, by_step_f, True)
    fnc_block = cluster(by_fnc_s, by_fnc_f, False)
    if _same_blocks(remap, blocks_offset, step_block, fnc_block):
        return  # the level's cells, and their change tests, go on as they are
    end = blocks_offset + K * _F * _L
    succ[blocks_offset:end] = 0.0
    fail[blocks_offset:end] = 0.0
    cusum[blocks_offset:end] = 0.0
    for k in range(K):
        for f in range(_F):
            g = step_block[k] * _F + fnc_block[f]
            for lab in range(_L):
                src = sf_offset + (k * _F + f) * _L + lab
                dst = blocks_offset + g * _L + lab
                remap[blocks_offset + (k * _F + f) * _L + lab] = dst
                succ[dst] += succ[src]
                fail[dst] += fail[src]
