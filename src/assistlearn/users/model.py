"""The user cognitive model: explicit transition tables built from a profile.

``T_fnc[f, k, a, f']`` is P(s'_fnc = f' | s_fnc = f, s_r = k, labeled behavior a)
and ``T_ac[f', ac, k, ac']`` is P(s'_ac = ac' | s'_fnc = f', s_ac = ac, s_r = k),
the paper's two functions. ``step_next[k, k']`` is where the activity goes when
the user completes step ``k`` focused: the next step, or past an optional step
the user declines. Every row is checked to be a probability distribution.

How a profile becomes tables (the paper leaves this open; docs/personalization.md):

* The appropriate behavior (the activity's ground truth for ``(k, f)``) shown
  with the preferred labels makes the user focused with probability
  ``compliance``; with only one preferred label, ``compliance * partial_success``;
  otherwise, or with any other behavior, never.
* The rest of the mass goes to the undesirable functioning states:
  ``persistence`` keeps the current one (if it is undesirable), the remainder
  follows ``lapse``; ``noise`` mixes in a seeded Dirichlet draw per ``(f, k)``.
* ``T_ac`` rows start from ``activity_response[f']``; while the user is still
  not focused the previous activity state is kept with weight
  ``activity_persistence`` (if it is possible for ``f'``); ``noise`` perturbs the
  row within its support, so an outcome the profile rules out (by default,
  completing a step without focus) stays impossible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._text import listing
from ..activities import Activity
from ..activities.model import never_applies
from ..errors import ProfileError
from ..states import (
    N_ACTIVITY,
    N_FUNCTIONING,
    N_LABELS,
    ActivityState,
    FunctioningState,
    label_index,
)
from .profile import SUM_TOLERANCE, Profile

FOCUSED = FunctioningState.FOCUSED.index
COMPLETED = ActivityState.COMPLETED.index
IDLE = ActivityState.IDLE.index
UNDESIRABLE_AC = np.array([a in {"repeating", "incorrect", "declining"} for a in ActivityState.names()])


def _perturb(p: np.ndarray, noise: float, rng: np.random.Generator) -> np.ndarray:
    """Mix ``p`` with a Dirichlet draw on its support (weight ``noise``)."""
    support = p > 0
    if noise <= 0 or support.sum() <= 1:
        return p
    q = np.zeros_like(p)
    q[support] = rng.dirichlet(np.ones(support.sum()))
    return (1 - noise) * p + noise * q * p.sum()


@dataclass(frozen=True, eq=False)
class UserModel:
    """The tables of one user doing one activity (see the module docstring)."""

    activity: Activity
    profile: Profile
    T_fnc: np.ndarray
    """Shape ``(5, n_steps, n_actions, 5)``."""
    T_ac: np.ndarray
    """Shape ``(5, 5, n_steps, 5)``: indexed ``[f', ac, k, ac']``."""
    step_next: np.ndarray
    """Shape ``(n_steps, n_steps)``: P(k' | step k completed); the terminal row is 0."""

    @classmethod
    def build(cls, activity: Activity, profile: Profile, compliance: float | None = None) -> UserModel:
        """Build and check the tables for ``profile`` doing ``activity``.

        ``compliance`` overrides the profile's (the paper runs 1.0 and 0.9). A
        drifting profile's ``drift`` is not applied: this is its base phase
        (:func:`~assistlearn.users.drift.build_phases` builds every phase).
        """
        if compliance is not None:
            profile = profile.with_compliance(compliance)
        file = profile.source
        where = [o.origin or f"overrides.{i}" for i, o in enumerate(profile.overrides)]
        for i, o in enumerate(profile.overrides):
            for j, s in enumerate(o.steps):
                if s not in activity.step_ids:
                    raise ProfileError(f"unknown step {s!r} for activity {activity.name!r}", file=file,
                                       field=f"{where[i]}.when.step" + (f".{j}" if len(o.steps) > 1 else ""))
        unused = never_applies(profile.overrides, activity.step_ids)
        if unused is not None:  # a mistake, not a choice: the user described is not the one simulated
            by = listing([where[j] for j in unused.by], 4)
            raise ProfileError(f"this override never applies: every state of {activity.name!r} it names is matched "
                               f"first by {by} (the first override that matches wins: put the narrower one first)",
                               file=file, field=f"{where[unused.index]}.when")
        for s in profile.declines:
            if s not in activity.step_ids:
                raise ProfileError(f"unknown step {s!r} for activity {activity.name!r}", file=file, field=f"declines.{s}")
            if not activity.steps[activity.step_index(s)].optional:
                raise ProfileError(f"step {s!r} is not optional", file=file, field=f"declines.{s}")

        rng = np.random.default_rng(profile.seed)
        M, A = activity.n_steps, activity.n_actions
        fnc_names = FunctioningState.names()
        lapse = np.array([0.0] + [profile.lapse.get(f, 0.0) for f in fnc_names[1:]])

        T_fnc = np.zeros((N_FUNCTIONING, M, A, N_FUNCTIONING))
        behavior_of_action = np.arange(A) // N_LABELS
        label_of_action = np.arange(A) % N_LABELS
        for f in range(N_FUNCTIONING):
            for k in range(M):
                unhelped = (1 - profile.persistence) * lapse
                if f != FOCUSED:
                    unhelped = unhelped.copy()
                    unhelped[f] += profile.persistence
                else:
                    unhelped = lapse.copy()
                unhelped = _perturb(unhelped, profile.noise, rng)
                speech, movement = profile.preferred_for(activity.step_ids[k], FunctioningState(fnc_names[f]))
                both = label_index(speech, movement)
                p_focus = np.zeros(A)
                right = behavior_of_action == activity.appropriate[k, f]
                s_ok = label_of_action // 3 == both // 3
                m_ok = label_of_action % 3 == both % 3
                p_focus[right & s_ok & m_ok] = profile.compliance
                p_focus[right & s_ok & ~m_ok] = profile.compliance * profile.partial_success["speech_only"]
                p_focus[right & ~s_ok & m_ok] = profile.compliance * profile.partial_success["movement_only"]
                T_fnc[f, k] = (1 - p_focus)[:, None] * unhelped[None, :]
                T_fnc[f, k, :, FOCUSED] += p_focus

        ac_names = ActivityState.names()
        T_ac = np.zeros((N_FUNCTIONING, N_ACTIVITY, M, N_ACTIVITY))
        for f2 in range(N_FUNCTIONING):
            base = np.array([profile.activity_response[fnc_names[f2]].get(a, 0.0) for a in ac_names])
            for ac in range(N_ACTIVITY):
                row = base.copy()
                if f2 != FOCUSED and base[ac] > 0:
                    row = (1 - profile.activity_persistence) * row
                    row[ac] += profile.activity_persistence
                for k in range(M):
                    T_ac[f2, ac, k] = _perturb(row, profile.noise, rng)

        step_next = np.zeros((M, M))
        for k in range(M - 1):
            # Walk past optional steps the user may decline.
            mass, j = 1.0, k + 1
            while mass > 0:
                p_decline = profile.declines.get(activity.step_ids[j], 0.0) if activity.steps[j].optional else 0.0
                step_next[k, j] += mass * (1 - p_decline)
                mass *= p_decline
                j += 1
        model = cls(activity, profile, T_fnc, T_ac, step_next)
        model.check()
        return model

    def check(self) -> None:
        """Raise ``ProfileError`` unless every row is a probability distribution."""
        for name, table in (("T_fnc", self.T_fnc), ("T_ac", self.T_ac), ("step_next", self.step_next[:-1])):
            if (table < -SUM_TOLERANCE).any():
                raise ProfileError(f"{name} has negative probabilities", file=self.profile.source)
            sums = table.sum(axis=-1)
            if sums.size and np.abs(sums - 1).max() > SUM_TOLERANCE:  # a one-step activity has no step_next rows
                raise ProfileError(f"{name} rows sum to {sums.min():.6g}..{sums.max():.6g}, not 1", file=self.profile.source)

    # -- the world's rules (Table 5 and s_r' = f(s_r, s_u)) ----------------------
    @staticmethod
    def reward_table(n_steps: int) -> np.ndarray:
        """``R[k, f', ac']``: the reward of entering ``(f', ac')`` from step ``k`` (Table 5).

        -0.4 on entering repeating, incorrect or declining (any functioning state),
        or idle while not focused; +1.0 on completing the terminal step focused;
        0 otherwise (focused and idle is 0: the paper's table overlaps there).
        """
        R = np.zeros((n_steps, N_FUNCTIONING, N_ACTIVITY))
        R[:, :, UNDESIRABLE_AC] = -0.4
        R[:, 1:, IDLE] = -0.4
        R[n_steps - 1, FOCUSED, COMPLETED] = 1.0
        return R


def preference_groups(activity: Activity, profile: Profile) -> np.ndarray:
    """``group[s]`` of every state: states where the same labels help the user share a group.

    Two states are in one group when the profile prefers the same (speech,
    movement) pair in them and the same ``partial_success`` applies; groups are
    numbered by first appearance in state order. It is what a learner that knows
    the structure of the user's preferences, but not the labels, is given. A
    drifting profile gives its base phase's groups (pass a phase's profile for
    another).
    """
    partial = (profile.partial_success["speech_only"], profile.partial_success["movement_only"])
    ids: dict[tuple, int] = {}
    groups = np.empty(activity.n_states, dtype=np.int64)
    for s in range(activity.n_states):
        k, f, _ = activity.decode(s)
        key = (*profile.preferred_for(activity.step_ids[k], f), *partial)
        groups[s] = ids.setdefault(key, len(ids))
    return groups
