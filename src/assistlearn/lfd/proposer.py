"""The CART tree as the behavior proposer of LfD+RL."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..activities import Activity
from ..errors import ModelFileError
from .cart import CARTPolicy
from .features import all_states


class CARTProposer:
    """Ranks an activity's behaviors per state by a fitted :class:`CARTPolicy`.

    The tree's leaf probability comes first. Leaves are usually pure, so the
    behaviors behind the first need another order; they are ranked by what the
    tree does for the same user state at the other steps (the mean leaf
    probability over the states that share the functioning and activity state),
    then by how often each behavior was demonstrated (the class prior). So when
    the tree is wrong for one state -- say it learned "invite" for a distracted
    user at the first step, because nobody demonstrated re-engaging there -- the
    learner's fallback (:mod:`assistlearn.agents.candidates`) next tries what the
    tree shows a distracted user everywhere else. Behaviors never demonstrated
    come last, in the activity's order.
    """

    name = "cart"

    def __init__(self, policy: CARTPolicy, file: str | Path | None = None) -> None:
        self.policy = policy
        self.file = file
        """The tree's file, named by the error when it does not fit an activity."""

    def rank_behaviors(self, activity: Activity) -> np.ndarray:
        reason = self.policy.mismatch(activity)
        if reason is not None and self.file is not None:
            raise ModelFileError(f"{reason} (`assistlearn study --activity` learns a CART for an activity)",
                                 file=self.file)
        if reason is not None:
            raise ValueError(f"the CART {reason}")
        proba = self.policy.predict_proba(all_states(activity))  # (S, n_classes)
        classes = [str(c) for c in self.policy.classes_]
        prior = self.policy.estimator_.tree_.value[0, 0]  # root node: class frequencies
        B = activity.n_behaviors
        score = np.full((activity.n_states, B), -1.0)  # never demonstrated
        tie = np.zeros(B)
        for j, c in enumerate(classes):
            b = activity.behavior_index(c)
            score[:, b] = proba[:, j]
            tie[b] = prior[j]
        # States are encoded step-major: reshape to (steps, user states, B) to
        # average over the steps.
        by_step = score.reshape(activity.n_steps, -1, B)
        neighbor = np.broadcast_to(by_step.mean(axis=0, keepdims=True), by_step.shape).reshape(score.shape)
        order = -np.arange(B, dtype=float)
        # Descending by (leaf probability, neighbor probability, prior, activity order);
        # lexsort's last key is the primary one.
        return np.stack(
            [np.lexsort((order, tie, nb, row))[::-1] for row, nb in zip(score, neighbor)]
        ).astype(np.int64)
