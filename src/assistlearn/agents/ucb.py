"""The UCB exploration score (paper Eq. 7) and its tie-breaking, as pure functions.

``score(s, a) = Q(s, a) + lambda * sqrt(ln N(s) / N(s, a))``; an untried action
(``N(s, a) = 0``) scores ``+inf`` so every candidate is tried once first; a
non-candidate scores ``-inf``. ``lambda = 0`` is greedy. Ties (for instance
between untried actions) go to the highest random key, drawn once per agent, so
the first tries are in a random but reproducible order ("initially UCB selects
all behaviors with equal probability").
"""

from __future__ import annotations

import numpy as np


def ucb_scores(
    q: np.ndarray, counts: np.ndarray, total: np.ndarray, lam: float, candidates: np.ndarray
) -> np.ndarray:
    """UCB scores along the last axis.

    Parameters
    ----------
    q, counts
        ``Q(s, .)`` and ``N(s, .)``, shape ``(..., n_actions)``.
    total
        ``N(s)``, shape ``(...)``: how often the state was acted in.
    lam
        The exploration weight ``lambda >= 0``.
    candidates
        Boolean mask of the actions that may be chosen.
    """
    if lam < 0:
        raise ValueError(f"lambda must be >= 0, got {lam}")
    total = np.asarray(total, dtype=np.float64)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        bonus = lam * np.sqrt(np.log(np.maximum(total, 1.0)) / counts)
    scores = np.where(counts == 0, np.inf, q + bonus)
    return np.where(candidates, scores, -np.inf)


def argmax_tiebreak(scores: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Index of the maximum along the last axis; ties go to the largest key."""
    best = scores.max(axis=-1, keepdims=True)
    return np.argmax(np.where(scores == best, keys, -1.0), axis=-1)
