"""Environment states as features for the CART policy (paper, "Environment State-Assistive
Behavior Mapping").

A state ``s = (s_r, s_fnc, s_ac)`` becomes one row of three integer codes:
the step index in the activity's order, the functioning state index and the
activity state index (the orders of :class:`~assistlearn.states.FunctioningState`
and :class:`~assistlearn.states.ActivityState`). How those codes are shown to the
tree (one-hot or ordinal) is the policy's business, not this module's, so the same
``X`` serves every encoding.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..activities import Activity
from ..demonstrations import Demonstration
from ..errors import DemonstrationError
from ..states import N_ACTIVITY, N_FUNCTIONING

FEATURES = ("step", "functioning", "activity")
"""The three columns of a feature matrix, in order."""


def state_features(
    activity: Activity, demos: Iterable[Demonstration], *, usable_only: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The (state, behavior) pairs of demonstrations, as the CART's training data.

    Parameters
    ----------
    activity
        The activity the demonstrations belong to; its step order defines the step codes.
    demos
        Demonstration records.
    usable_only
        Leave out demonstrations marked unusable (the paper trains on the 233 usable
        of 255).

    Returns
    -------
    X : ndarray of int64, shape (n, 3)
        ``(step index, functioning index, activity-state index)`` per demonstration.
    y : ndarray of str, shape (n,)
        The behavior id of each demonstration.

    Raises
    ------
    DemonstrationError
        If a demonstration names a step or behavior the activity does not have, naming
        the demonstration and the field.
    """
    rows: list[tuple[int, int, int]] = []
    labels: list[str] = []
    for demo in demos:
        if usable_only and not demo.usable:
            continue
        if demo.step not in activity.step_ids:
            raise DemonstrationError(
                f"unknown step {demo.step!r} in activity {activity.name!r}", record=demo.id, field="scenario.step"
            )
        if demo.behavior not in activity.behavior_ids:
            raise DemonstrationError(
                f"unknown behavior {demo.behavior!r} in activity {activity.name!r}", record=demo.id, field="behavior"
            )
        rows.append((activity.step_index(demo.step), demo.functioning.index, demo.activity_state.index))
        labels.append(demo.behavior)
    X = np.asarray(rows, dtype=np.int64).reshape(-1, len(FEATURES))
    # A fixed-width unicode array (not object) so it prints, compares and serializes plainly.
    y = np.asarray(labels, dtype=str) if labels else np.empty(0, dtype="<U1")
    return X, y


def all_states(activity: Activity) -> np.ndarray:
    """Every environment state of ``activity`` as a feature row: row ``s`` is state ``s``.

    The rows follow :meth:`Activity.encode`, i.e. ``all_states(a)[a.encode(k, f, ac)] == (k, f, ac)``,
    so a prediction over all states is a policy table indexed by encoded state.

    Returns
    -------
    ndarray of int64, shape (activity.n_states, 3)
    """
    # encode is (step * N_FUNCTIONING + fnc) * N_ACTIVITY + ac: a C-order grid of the three codes.
    grid = np.indices((activity.n_steps, N_FUNCTIONING, N_ACTIVITY), dtype=np.int64)
    return grid.reshape(3, -1).T.copy()


def ground_truth(activity: Activity, X: np.ndarray) -> np.ndarray:
    """The activity's appropriate behavior id for each state row (for evaluation only).

    The activity file's ground truth depends on step and functioning state; it drives
    simulated users and demonstrators and is used here only to *score* a policy, never
    to train one.
    """
    X = np.asarray(X, dtype=np.int64)
    ids = np.asarray(activity.behavior_ids, dtype=str)
    return ids[activity.appropriate[X[:, 0], X[:, 1]]]
