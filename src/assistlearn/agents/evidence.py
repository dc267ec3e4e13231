"""The pooled learner's rules (Numba), written once for the plain agent and the kernel.

What is learned is P(helped | state, labeled behavior): whether showing the
labeled behavior keeps the user out of an undesirable state (reward >= 0). The
evidence is Beta-Bernoulli counts in *cells*. Each level of pooling maps a
``(state, action)`` to a cell (``cells[level, s, a]``): every level but the last
pools the label's evidence over a group of states (all states, the same
functioning state, the same step, the same behavior, the same step and
functioning state; :mod:`.pooled` builds them); the last level, when
``state_level``, is the state's own ``(s, a)``.

* **Prediction.** The first level (all states) has a uniform Beta(1, 1) prior;
  every other group level backs off to it with weight ``kappa_group``. The
  group levels are averaged with weights ``exp(score)``: ``score`` is each
  level's discounted log predictive score on what this user did (Bayesian model
  averaging over "which grouping holds", with forgetting ``rho`` so the answer
  may change). The state's own evidence then updates that pooled mean as a prior
  of weight ``kappa_state``: a state trusts its own evidence as it accumulates.
* **Choice.** An optimistic index, the pooled mean plus ``z`` posterior standard
  deviations, among the state's candidates; ties go to the agent's keys.
* **Change.** Each cell runs a CUSUM test of its recent outcomes against its own
  Beta posterior (``log(0.5 / P(outcome))`` accumulated, floored at 0); past
  ``threshold`` the user has changed there, and the cell's group (the nine
  labeled variants of that behavior in that group of states) forgets its evidence.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..states import N_LABELS

_LAB = N_LABELS
_EPS = 1e-6


@njit(cache=True)
def _level_mean(cells, succ, fail, level, s, a, p0, kappa):
    c = cells[level, s, a]
    return (succ[c] + kappa * p0) / (succ[c] + fail[c] + kappa)


@njit(cache=True)
def predict(cells, succ, fail, score, s, a, kappa_group, kappa_state, state_level):
    """``(P(helped), evidence)`` of action ``a`` in state ``s``: pooled mean, then the state's own."""
    n_group = score.shape[0]
    c0 = cells[0, s, a]
    p0 = (succ[c0] + 1.0) / (succ[c0] + fail[c0] + 2.0)
    top = score[0]
    for g in range(1, n_group):
        top = max(top, score[g])
    total = 0.0
    mean = 0.0
    for g in range(n_group):
        w = math.exp(score[g] - top)
        p = p0 if g == 0 else _level_mean(cells, succ, fail, g, s, a, 0.5, kappa_group)
        total += w
        mean += w * p
    mean /= total
    if not state_level:
        return mean, succ[c0] + fail[c0] + 2.0
    c = cells[n_group, s, a]
    n = succ[c] + fail[c]
    return (succ[c] + kappa_state * mean) / (n + kappa_state), n + kappa_state


@njit(cache=True)
def choose(cells, succ, fail, score, s, cand, keys_s, kappa_group, kappa_state, state_level, z, greedy):
    """The candidate with the largest optimistic index (``greedy``: the largest mean); -1 if none."""
    best = -np.inf
    best_key = -1.0
    act = -1
    for a in range(cand.shape[0]):
        if not cand[a]:
            continue
        p, n = predict(cells, succ, fail, score, s, a, kappa_group, kappa_state, state_level)
        v = p if greedy else p + z * math.sqrt(p * (1.0 - p) / (n + 1.0))
        if act < 0 or v > best or (v == best and keys_s[a] > best_key):
            best = v
            best_key = keys_s[a]
            act = a
    return act


@njit(cache=True)
def update(cells, succ, fail, cusum, score, s, a, helped, kappa_group, rho, threshold):
    """Learn from one try: the levels' scores (before the outcome is counted), then every cell's evidence."""
    y = 1.0 if helped else 0.0
    n_group = score.shape[0]
    c0 = cells[0, s, a]
    p0 = (succ[c0] + 1.0) / (succ[c0] + fail[c0] + 2.0)
    for g in range(n_group):
        p = p0 if g == 0 else _level_mean(cells, succ, fail, g, s, a, 0.5, kappa_group)
        p = min(max(p, _EPS), 1.0 - _EPS)
        score[g] = rho * score[g] + math.log(p if helped else 1.0 - p)
    for level in range(cells.shape[0]):
        c = cells[level, s, a]
        own = (succ[c] + 1.0) / (succ[c] + fail[c] + 2.0)
        cusum[c] = max(0.0, cusum[c] + math.log(0.5 / (own if helped else 1.0 - own)))
        if cusum[c] > threshold:
            first = a - a % _LAB
            for b in range(first, first + _LAB):
                g = cells[level, s, b]
                succ[g] = 0.0
                fail[g] = 0.0
                cusum[g] = 0.0
        succ[c] += y
        fail[c] += 1.0 - y


@njit(cache=True)
def forget(succ, fail, cusum, score):
    """Forget everything (a learner told that the user changed)."""
    succ[:] = 0.0
    fail[:] = 0.0
    cusum[:] = 0.0
    score[:] = 0.0


@njit(cache=True)
def greedy_table(cells, succ, fail, score, cand_table, keys, kappa_group, kappa_state, state_level):
    """``(n_states,)`` greedy action of every state among its candidates."""
    S = cand_table.shape[0]
    out = np.empty(S, dtype=np.int64)
    for s in range(S):
        out[s] = choose(cells, succ, fail, score, s, cand_table[s], keys[s], kappa_group, kappa_state, state_level, 0.0, True)
    return out
