"""The user's step, written once (Numba): the environment and the batched trainer both call it.

``cdf_fnc[f, k, a]``, ``cdf_ac[f', ac, k]`` and ``cdf_step[k]`` are the rows of
``T_fnc``, ``T_ac`` and ``step_next`` as cumulative distributions
(:func:`assistlearn.users.env.cumulative`); ``reward[k, f', ac']`` is Table 5.
"""

from __future__ import annotations

from numba import njit

from ..states import N_ACTIVITY, N_FUNCTIONING, ActivityState, FunctioningState

_F = N_FUNCTIONING
_AC = N_ACTIVITY
FOCUSED = FunctioningState.FOCUSED.index
COMPLETED = ActivityState.COMPLETED.index


@njit(cache=True)
def sample(cdf, u):
    """Inverse-CDF sampling: the first index whose cumulative probability exceeds ``u``."""
    n = cdf.shape[0]
    i = 0
    for j in range(n):
        if cdf[j] <= u:
            i += 1
    return min(i, n - 1)


@njit(cache=True)
def user_step(cdf_fnc, cdf_ac, cdf_step, reward, s, a, u0, u1, u2):
    """One turn of the user model: ``(next state, reward, terminated)``.

    ``u0`` draws the functioning state from ``T_fnc``, ``u1`` the activity state
    from ``T_ac``, ``u2`` the next step after a focused completion.
    """
    M = cdf_step.shape[0]
    k = s // (_F * _AC)
    f = (s % (_F * _AC)) // _AC
    ac = s % _AC
    f2 = sample(cdf_fnc[f, k, a], u0)
    ac2 = sample(cdf_ac[f2, ac, k], u1)
    rew = reward[k, f2, ac2]
    success = f2 == FOCUSED and ac2 == COMPLETED
    term = success and k == M - 1
    k2 = k
    if success and not term:
        k2 = sample(cdf_step[k], u2)
    return (k2 * _F + f2) * _AC + ac2, rew, term
