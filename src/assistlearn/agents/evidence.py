"""The pooled learner's rules (Numba), written once for the plain agent and the kernel.

What is learned is P(helped | state, labeled behavior): whether showing the
labeled behavior keeps the user out of an undesirable state (reward >= 0). The
evidence is Beta-Bernoulli counts in *cells*. Each level of pooling maps a
``(state, action)`` to a cell (``cells[level, s, a]``): every level but the last
pools the label's evidence over a group of states (all states, the same
functioning state, the same step, the same behavior, the same step and
functioning state; :mod:`.pooled` builds them); the last level, when
``state_level``, is the state's own ``(s, a)``.

* **Prediction.** Each group level's cell has a uniform Beta(1, 1) prior; the
  group levels are averaged with weights ``exp(score)``: ``score`` is each level's
  discounted log predictive score on what this user did (Bayesian model averaging
  over "which grouping holds", forgetting ``rho`` so the answer may change). The
  state's own evidence then updates that pooled mean as a prior; how much weight
  the prior keeps (``kappa_state * 4**j``, j < 3) is averaged the same way, so a
  user whose states differ learns to trust a state's own few tries, and a user
  whose states agree learns to trust the pool.
* **Choice.** An optimistic index, the upper confidence bound of the estimate
  (Wilson's, :func:`upper_bound`) at ``z sqrt(2 ln(1 + visits))`` deviations
  (:func:`optimism`), among the state's candidates; ties go to the agent's keys.
* **Change.** Each cell runs a CUSUM test of its recent outcomes: ``log(q / p)``
  accumulated, floored at 0 (:func:`_surprise`). ``q`` is what a fresh start
  predicts, a Beta(1, 1) learned on the outcomes since the statistic was last 0
  (the adaptive CUSUM of Lorden and Pollak, 2005: the alternative's rate is
  estimated from the run, not fixed, so a user whose rate is near a fixed
  alternative, say helped half the time, does not read as a change through mere
  estimation noise). ``p`` is what was known, whichever expected the outcome more:
  the cell's own rate, or what the outcome's own state has shown of that action
  (the Beta(1, 1) posterior of the state's cell). So a group whose states differ is
  not a change when the tries move between its states, and a try in a new state is
  not a surprise when the group expected it. Past ``threshold`` the user has
  changed there, and the cell's group (the nine labeled variants of that behavior
  in that group of states) forgets its evidence.
  A group's change forgets the finer levels' evidence inside the group too (a
  state's own cells, the same step and functioning state's, a learned block's
  that lies within it; coarser levels test themselves): a rare state or a small
  group would take as many failures of its own to notice the change as the busy
  group took, and meanwhile trusts what the user no longer wants.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..states import N_LABELS
from .rules import argmax_keys

_LAB = N_LABELS
_EPS = 1e-6


N_TRUST = 3
"""Prior weights of a state's own evidence compared: ``kappa_state * 4**j``."""

TEST_COLUMNS = 3
"""A cell's change test, ``cusum[c]``: the statistic, and the successes and failures of the
run since the statistic was last 0 (what a fresh start has learned)."""


@njit(cache=True)
def _log_lik(p, helped):
    p = min(max(p, _EPS), 1.0 - _EPS)
    return math.log(p if helped else 1.0 - p)


@njit(cache=True)
def _rate(succ, fail, c):
    # The Beta(1, 1) posterior mean of cell c.
    return (succ[c] + 1.0) / (succ[c] + fail[c] + 2.0)


@njit(cache=True)
def _level_mean(cells, remap, succ, fail, level, s, a):
    # A group level's own estimate: the posterior mean of its cell.
    return _rate(succ, fail, remap[cells[level, s, a]])


@njit(cache=True)
def _softmax(score, first, n):
    # exp(score) over score[first:first + n], normalized.
    top = score[first]
    for g in range(first + 1, first + n):
        top = max(top, score[g])
    w = np.empty(n)
    total = 0.0
    for g in range(n):
        w[g] = math.exp(score[first + g] - top)
        total += w[g]
    return w / total


@njit(cache=True)
def weights(cells, score, state_level):
    """The group levels' weights and the trust weights (``N_TRUST``, none without ``state_level``)."""
    n_group = cells.shape[0] - 1 if state_level else cells.shape[0]
    trust = _softmax(score, n_group, N_TRUST) if state_level else np.empty(0)
    return _softmax(score, 0, n_group), trust


@njit(cache=True)
def _pooled_mean(cells, remap, succ, fail, w_group, s, a):
    # (mean, evidence): the weighted group estimates and how many tries (plus the prior's 2) back them.
    mean = 0.0
    n = 0.0
    for g in range(w_group.shape[0]):
        c = remap[cells[g, s, a]]
        mean += w_group[g] * _level_mean(cells, remap, succ, fail, g, s, a)
        n += w_group[g] * (succ[c] + fail[c] + 2.0)
    return mean, n


@njit(cache=True)
def _predict(cells, remap, succ, fail, w_group, w_trust, s, a, kappa_state):
    # The prior's weight counts as evidence only as far as the pool has tries behind it:
    # a label nobody has tried stays uncertain however much the pool is trusted.
    mean, n_pool = _pooled_mean(cells, remap, succ, fail, w_group, s, a)
    if w_trust.shape[0] == 0:
        return mean, n_pool
    c = remap[cells[w_group.shape[0], s, a]]
    n = succ[c] + fail[c]
    p = 0.0
    weight = 0.0
    kappa = kappa_state
    for j in range(w_trust.shape[0]):
        p += w_trust[j] * (succ[c] + kappa * mean) / (n + kappa)
        weight += w_trust[j] * min(kappa, n_pool)
        kappa *= 4.0
    return p, n + weight


@njit(cache=True)
def predict(cells, remap, succ, fail, score, s, a, kappa_state, state_level):
    """``(P(helped), evidence)`` of action ``a`` in state ``s``.

    The group levels' estimates averaged by their scores; then, with
    ``state_level``, the state's own evidence on that prior, with the prior's weight
    one of ``kappa_state * 4**j`` (``j < N_TRUST``) averaged by their scores too:
    how far to trust a state's own few tries is learned per user.
    """
    w_group, w_trust = weights(cells, score, state_level)
    return _predict(cells, remap, succ, fail, w_group, w_trust, s, a, kappa_state)


@njit(cache=True)
def upper_bound(p, n, z):
    """Wilson's upper confidence bound of a probability estimated ``p`` from ``n`` tries, ``z`` deviations.

    Unlike ``p + z sd`` it stays in [0, 1]: a behavior that has always helped is
    not outbid by a rival's unbounded bonus, and the bonus can grow with a
    state's visits (:func:`optimism`) without forcing re-tries at full compliance.
    """
    z2 = z * z
    return (p + z2 / (2.0 * n) + z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))) / (1.0 + z2 / n)


@njit(cache=True)
def optimism(z, visits_s):
    """Deviations of optimism in a state met ``visits_s`` times: ``z sqrt(2 ln(1 + visits_s))``.

    UCB's rate: a fixed number of deviations can lock a state onto a behavior
    that helps half the time once the right one failed its first tries by
    chance; a bonus growing with the log of the visits re-tries it, more and more
    rarely. A state met for the first time (no visits) takes the pool's best.
    """
    return z * math.sqrt(2.0 * math.log(1.0 + visits_s))


@njit(cache=True)
def choose(cells, remap, succ, fail, score, s, cand, keys_s, kappa_state, state_level, z, greedy):
    """The candidate with the largest optimistic index (``greedy``: the largest mean); -1 if none."""
    w_group, w_trust = weights(cells, score, state_level)
    index = np.empty(cand.shape[0])
    for a in range(cand.shape[0]):
        if cand[a]:
            p, n = _predict(cells, remap, succ, fail, w_group, w_trust, s, a, kappa_state)
            index[a] = p if greedy else upper_bound(p, n + 1.0, z)
    return argmax_keys(index, cand, keys_s)


@njit(cache=True)
def update(cells, remap, succ, fail, cusum, score, s, a, helped, proposed, kappa_state, state_level, rho, threshold):
    """Learn from one try: the levels' scores (before the outcome is counted), then the cells' evidence.

    A try of a behavior the proposer did not propose for ``s`` (``proposed`` false:
    the learner is searching for the right behavior) is evidence about that
    behavior in that state, not about the user's labels: only the state's own
    cell counts it.
    """
    y = 1.0 if helped else 0.0
    n_group = cells.shape[0] - 1 if state_level else cells.shape[0]
    # What every level's change test judges the outcome by besides its own cell's rate: the state's
    # own evidence of the action, before this try (-1: none).
    expected = _rate(succ, fail, remap[cells[n_group, s, a]]) if state_level else -1.0
    if not proposed:
        if state_level:
            _count(cells, remap, succ, fail, cusum, n_group, s, a, helped, expected, threshold)
        return
    for g in range(n_group):
        score[g] = rho * score[g] + _log_lik(_level_mean(cells, remap, succ, fail, g, s, a), helped)
    if state_level:
        mean = _pooled_mean(cells, remap, succ, fail, weights(cells, score, state_level)[0], s, a)[0]
        c = remap[cells[n_group, s, a]]
        kappa = kappa_state
        for j in range(N_TRUST):
            p = (succ[c] + kappa * mean) / (succ[c] + fail[c] + kappa)
            score[n_group + j] = rho * score[n_group + j] + _log_lik(p, helped)
            kappa *= 4.0
    for level in range(cells.shape[0]):
        _count(cells, remap, succ, fail, cusum, level, s, a, helped, expected, threshold)


@njit(cache=True)
def _count(cells, remap, succ, fail, cusum, level, s, a, helped, expected, threshold):
    # The cell's change test of the outcome (forgetting its group, and the finer levels inside
    # it, on a change), then the outcome.
    c = remap[cells[level, s, a]]
    cusum[c, 0] = max(0.0, cusum[c, 0] + _surprise(cusum[c], _rate(succ, fail, c), helped, expected))
    if cusum[c, 0] == 0.0:  # the run restarts
        cusum[c, 1] = 0.0
        cusum[c, 2] = 0.0
    else:
        cusum[c, 1 if helped else 2] += 1.0
    if cusum[c, 0] > threshold:
        first = a - a % _LAB
        _forget_within(cells, remap, succ, fail, cusum, level, s, first)
        for b in range(first, first + _LAB):
            g = remap[cells[level, s, b]]
            succ[g] = 0.0
            fail[g] = 0.0
            cusum[g] = 0.0
    if helped:
        succ[c] += 1.0
    else:
        fail[c] += 1.0


@njit(cache=True)
def _surprise(test, rate, helped, expected):
    # log(q / p) of one outcome: q what a fresh start learned on the run predicts (Beta(1, 1)
    # on the run's counts, ``test[1:]``), p what was known: the cell's rate or the state's
    # (``expected``, -1 if none), whichever expected the outcome more.
    n_run = test[1] + test[2]
    q = ((test[1] if helped else test[2]) + 1.0) / (n_run + 2.0)
    p = rate if helped else 1.0 - rate
    if expected >= 0.0:
        p = max(p, expected if helped else 1.0 - expected)
    return math.log(q / p)


@njit(cache=True)
def _within(cells, remap, level, s, a, inner):
    # Whether the cell of (s, a) at level `inner` lies within its cell at `level`.
    own = remap[cells[inner, s, a]]
    outer = remap[cells[level, s, a]]
    for s2 in range(cells.shape[1]):
        for b in range(cells.shape[2]):
            if remap[cells[inner, s2, b]] == own and remap[cells[level, s2, b]] != outer:
                return False
    return True


@njit(cache=True)
def _member(values, x):
    for v in values:
        if v == x:
            return True
    return False


@njit(cache=True)
def _forget_within(cells, remap, succ, fail, cusum, level, s, first):
    # A level saw a change in a group of states: the finer levels' evidence inside that group
    # (the states' own, the same step and functioning state's, ...) is of the user before it too.
    # A state's own cell has nothing finer: then nothing is scanned.
    L = cells.shape[0]
    finer = np.zeros(L, dtype=np.bool_)
    for inner in range(L):
        finer[inner] = inner != level and _within(cells, remap, level, s, first, inner)
    if not finer.any():
        return
    group = np.empty(_LAB, dtype=np.int64)  # the nine cells the level forgets
    for v in range(_LAB):
        group[v] = remap[cells[level, s, first + v]]
    for s2 in range(cells.shape[1]):
        for b in range(cells.shape[2]):
            if _member(group, remap[cells[level, s2, b]]):
                for inner in range(L):
                    if finer[inner]:
                        g = remap[cells[inner, s2, b]]
                        succ[g] = 0.0
                        fail[g] = 0.0
                        cusum[g] = 0.0


@njit(cache=True)
def forget(succ, fail, cusum, score):
    """Forget everything (a learner told that the user changed)."""
    succ[:] = 0.0
    fail[:] = 0.0
    cusum[:] = 0.0
    score[:] = 0.0


@njit(cache=True)
def greedy_table(cells, remap, succ, fail, score, cand_table, keys, kappa_state, state_level):
    """``(n_states,)`` greedy action of every state among its candidates."""
    S = cand_table.shape[0]
    out = np.empty(S, dtype=np.int64)
    for s in range(S):
        out[s] = choose(cells, remap, succ, fail, score, s, cand_table[s], keys[s], kappa_state, state_level, 0.0, True)
    return out
