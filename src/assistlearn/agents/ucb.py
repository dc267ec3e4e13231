"""The UCB exploration score (paper Eq. 7), a pure function.

``score(s, a) = Q(s, a) + lambda * sqrt(ln N(s) / N(s, a))``; an untried action
(``N(s, a) = 0``) scores ``+inf`` so every candidate is tried once first.
``lambda = 0`` is greedy. :func:`assistlearn.agents.rules.ucb_choose` takes the
best candidate by this score, ties to the agent's random keys, drawn once per
agent, so the first tries are in a random but reproducible order ("initially UCB
selects all behaviors with equal probability").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._numba_cache import drop_stale

drop_stale()  # before anything here or above is compiled


@njit(cache=True)
def ucb_score(q, n, visits, lam):
    """The UCB score of an action tried ``n`` times in a state acted in ``visits`` times."""
    if n == 0:
        return np.inf
    return q + lam * math.sqrt(math.log(max(float(visits), 1.0)) / n)
