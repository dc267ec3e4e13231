"""Every rule of the learners and of the user's step, written once (Numba).

The plain agents (:mod:`.qlearning`, :mod:`.pooled`) call these functions turn by
turn from Python; the batched trainer's compiled kernel (:mod:`._kernel`) calls
the very same functions (and the user's step of :mod:`assistlearn.users.step`) for many runs at once. There is no second copy kept
equal by tests: the tests that compare the two paths are a guard only.

The arrays are one run's: ``rank_pos_s`` is the state's row of a
:class:`~assistlearn.agents.candidates.CandidateSpec` ranking, ``available`` the
labeled behaviors with a demonstration, ``out`` a scratch ``(n_actions,)`` bool
array that receives a state's candidates.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..states import N_LABELS
from .ucb import ucb_score

_LAB = N_LABELS


# -- candidate sets (LfD: proposer ranking, fallback, shared labels) ---------------------
@njit(cache=True)
def candidates(rank_pos_s, available, d, narrow, label_helped, open_s, out):
    """Fill ``out`` with a state's candidates; returns how many there are.

    The labeled variants of the top ``d`` ranked behaviors that are available.
    With ``narrow`` (the shared-labels learner) only those whose label has helped
    this user in some state, unless no label has helped yet, the state opened
    every label (``open_s``), or none of its variants has such a label.
    """
    n = 0
    n_narrow = 0
    any_helped = False
    if narrow and not open_s:
        for lab in range(_LAB):
            if label_helped[lab] > 0:
                any_helped = True
    for a in range(available.shape[0]):
        ok = rank_pos_s[a // _LAB] < d and available[a]
        out[a] = ok
        if ok:
            n += 1
            if label_helped[a % _LAB] > 0:
                n_narrow += 1
    if any_helped and n_narrow > 0:
        for a in range(available.shape[0]):
            if out[a] and label_helped[a % _LAB] <= 0:
                out[a] = False
        n = n_narrow
    return n


@njit(cache=True)
def proposed(rank_pos_s, initial_depth, a):
    """Whether ``a`` is a variant of a behavior the proposer proposed for the state (among its first ``initial_depth``)."""
    return rank_pos_s[a // _LAB] < initial_depth


@njit(cache=True)
def exhausted(cand, counts_s, helped_s, min_tries):
    """Whether a state's candidates are none, or were all tried in vain.

    Tried in vain: every candidate tried, ``min_tries`` times each *on average*
    (UCB keeps re-choosing the least bad one, so a per-candidate count may never
    be reached by the others), and no try ever helped (kept the user out of an
    undesirable state).
    """
    n = 0
    tries = 0
    for a in range(cand.shape[0]):
        if cand[a]:
            if counts_s[a] == 0 or helped_s[a] > 0:
                return False
            n += 1
            tries += counts_s[a]
    return n == 0 or tries >= min_tries * n


@njit(cache=True)
def admit(rank_pos_s, available, depth, open_labels, s, narrow, label_helped, counts_s, helped_s, min_tries, out):
    """A state's candidates (into ``out``), widened while they are exhausted; returns their number.

    The next ranked behavior is admitted first (a tree mistake is likelier than
    labels that helped everywhere else failing here); with ``narrow`` a state
    opens every label when no behavior is left to admit.
    """
    B = rank_pos_s.shape[0]
    while True:
        n = candidates(rank_pos_s, available, depth[s], narrow, label_helped, open_labels[s], out)
        if not exhausted(out, counts_s, helped_s, min_tries):
            return n
        if narrow and not open_labels[s] and depth[s] >= B:
            open_labels[s] = True
        elif depth[s] < B:
            depth[s] += 1
        else:
            return n


@njit(cache=True)
def candidate_table(rank_pos, available, depth, narrow, label_helped, open_labels):
    """``(n_states, n_actions)`` bool: :func:`candidates` of every state (no widening)."""
    S = rank_pos.shape[0]
    table = np.zeros((S, available.shape[0]), dtype=np.bool_)
    for s in range(S):
        candidates(rank_pos[s], available, depth[s], narrow, label_helped, open_labels[s], table[s])
    return table


@njit(cache=True)
def argmax_keys(values_s, cand, keys_s):
    """The candidate with the largest value; ties go to the largest key; -1 if none."""
    best = -np.inf
    best_key = -1.0
    act = -1
    for a in range(values_s.shape[0]):
        if not cand[a]:
            continue
        v = values_s[a]
        if act < 0 or v > best or (v == best and keys_s[a] > best_key):
            best = v
            best_key = keys_s[a]
            act = a
    return act


@njit(cache=True)
def greedy_table(values, cand_table, keys):
    """``(n_states,)`` :func:`argmax_keys` of every state (the greedy policy of a Q table)."""
    out = np.empty(values.shape[0], dtype=np.int64)
    for s in range(values.shape[0]):
        out[s] = argmax_keys(values[s], cand_table[s], keys[s])
    return out


# -- Q-learning with UCB (the paper's learner) -------------------------------------------
@njit(cache=True)
def ucb_choose(q_s, counts_s, visits_s, lam, cand, keys_s):
    """The candidate with the best :func:`~.ucb.ucb_score`; ties go to the largest key."""
    scores = np.empty(q_s.shape[0])
    for a in range(q_s.shape[0]):
        if cand[a]:
            scores[a] = ucb_score(q_s[a], counts_s[a], visits_s, lam)
    return argmax_keys(scores, cand, keys_s)


@njit(cache=True)
def q_update(q, counts, s, a, reward, s2, terminated, cand2, gamma, alpha, alpha_power):
    """``Q += step (r + gamma max_{a' in cand2} Q(s', a') - Q)``; step ``alpha n(s, a)^-alpha_power``.

    ``counts`` already holds this try (:func:`record` comes first).
    """
    target = reward
    if not terminated:
        nb = -np.inf
        for b in range(cand2.shape[0]):
            if cand2[b] and q[s2, b] > nb:
                nb = q[s2, b]
        target = reward + gamma * nb
    step = alpha if alpha_power == 0.0 else alpha * counts[s, a] ** (-alpha_power)
    q[s, a] += step * (target - q[s, a])


@njit(cache=True)
def record(counts, helped, visits, label_helped, s, a, reward):
    """Count the try, and whether it helped (reward >= 0), for the state and for its label."""
    counts[s, a] += 1
    if reward >= 0:
        helped[s, a] += 1
        label_helped[a % _LAB] += 1
    visits[s] += 1
