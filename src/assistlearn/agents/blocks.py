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
  two groups merge while one Beta(1, 1) per entry for both explains their counts
  as well as one for each: the Bayes factor of the merge times the prior odds
  :data:`MERGE_ODDS` is at least 1. With no evidence every merge is neutral, so a
  new user starts with one block: the ``all`` grouping; blocks split off as the
  evidence disagrees.
* **The level.** Cells keyed by (step block, functioning block, label): a rare
  state (say, memory lapse at the last step, never met) borrows from the states of
  its step's block in its functioning state's block, which may be common. The
  level's counts are the sums of its members' ``step_functioning`` counts,
  recomputed when the partitions are (:func:`relearn`, at the end of each
  activity); between, each outcome counts in it as in every level.

The level is addressed through ``remap``: every cell of every level is
``remap[cells[level, s, a]]``; the identity, except that the ``blocks`` level's
cells (numbered like ``step_functioning``'s) point at their block's cells.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..states import N_FUNCTIONING, N_LABELS

_F = N_FUNCTIONING
_L = N_LABELS

MERGE_ODDS = 1.0
"""Prior odds that two groups of steps (or of functioning states) share the user's preferences:
even, so the evidence alone decides. (Odds of 3:1 for the simpler explanation, measured on
seed 0 of the bundled population, kept mixed users' blocks together too long: 2 of 10 within
0.1 of their optimum after 30 episodes at 90% compliance against 3, and 74 undesirable states
until convergence at 100% against 53.)"""
_LOG_MERGE = math.log(MERGE_ODDS)


@njit(cache=True)
def _log_ml(succ, fail):
    # log marginal likelihood of Bernoulli counts, one Beta(1, 1) per entry (empty entries add 0).
    total = 0.0
    for i in range(succ.shape[0]):
        s, f = succ[i], fail[i]
        if s + f > 0.0:
            total += math.lgamma(s + 1.0) + math.lgamma(f + 1.0) - math.lgamma(s + f + 2.0)
    return total


@njit(cache=True)
def _merge_score(gs, gf, ml, i, j):
    # log Bayes factor of merging groups i and j.
    return _log_ml(gs[i] + gs[j], gf[i] + gf[j]) - ml[i] - ml[j]


@njit(cache=True)
def cluster(succ, fail):
    """``(n,)`` group of each of ``n`` items with counts ``succ[i], fail[i]`` (``(n, d)``).

    Greedy agglomerative: merge the pair with the largest log Bayes factor while it
    is at least ``-log(MERGE_ODDS)``; ties to the first pair in order. Groups are
    numbered from 0 by their first member. The pairs' factors are kept, and only
    the merged group's are computed again after a merge.
    """
    n, d = succ.shape
    group = np.arange(n)
    gs = succ.copy()
    gf = fail.copy()
    alive = np.ones(n, dtype=np.bool_)
    ml = np.empty(n)
    for i in range(n):
        ml[i] = _log_ml(gs[i], gf[i])
    score = np.full((n, n), -np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            score[i, j] = _merge_score(gs, gf, ml, i, j)
    while True:
        best, bi, bj = -np.inf, -1, -1
        for i in range(n):
            if not alive[i]:
                continue
            for j in range(i + 1, n):
                if alive[j] and score[i, j] > best:
                    best, bi, bj = score[i, j], i, j
        if bi < 0 or best < -_LOG_MERGE:
            break
        gs[bi] += gs[bj]
        gf[bi] += gf[bj]
        ml[bi] = _log_ml(gs[bi], gf[bi])
        alive[bj] = False
        for m in range(n):
            if group[m] == bj:
                group[m] = bi
            if alive[m] and m != bi:
                lo, hi = min(m, bi), max(m, bi)
                score[lo, hi] = _merge_score(gs, gf, ml, lo, hi)
    out = np.empty(n, dtype=np.int64)
    ids = np.full(n, -1)
    k = 0
    for m in range(n):
        if ids[group[m]] < 0:
            ids[group[m]] = k
            k += 1
        out[m] = ids[group[m]]
    return out


def initial_remap(n_cells: int, blocks_offset: int, n_pairs: int) -> np.ndarray:
    """The identity over ``n_cells``, with every (step, functioning) pair of the ``blocks`` level in block 0."""
    remap = np.arange(n_cells, dtype=np.int64)
    if blocks_offset >= 0:
        first = blocks_offset + np.arange(n_pairs * _L)
        remap[first] = blocks_offset + first % _L
    return remap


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
    step_block = cluster(by_step_s, by_step_f)
    fnc_block = cluster(by_fnc_s, by_fnc_f)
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
