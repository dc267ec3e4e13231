"""Which labeled behaviors the robot considers in a state.

The environment's action space is every labeled behavior. What the robot learned
from demonstration lives here: a *proposer* ranks the behaviors for each state
(the CART tree, most probable first) and the agent considers the labeled variants
of the top ``depth[s]`` behaviors that exist in the behavior repository. A tree
mistake cannot trap the user: when every candidate of a state has been tried and
none of them has ever helped (every try put the user in an undesirable state,
i.e. a negative reward), the next behavior of the ranking is admitted
(:func:`.rules.exhausted`, :func:`.rules.admit`). Counting help rather than comparing values keeps the
rule right when even the best behavior has a negative value, as it has for a
user who complies only 90% of the time. RL-only is the same machinery
with every behavior admitted from the start.

With ``QLearningConfig(share_labels=True)`` the agent also narrows the labels: a
state's candidates keep only the labels that have helped this user in any state
(:func:`.rules.candidates`), and a state whose narrowed candidates are
exhausted opens all labels before it admits the next behavior.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..activities import Activity
from ..states import N_LABELS
from . import rules


class BehaviorProposer(Protocol):
    """Anything that ranks an activity's behaviors for every state."""

    name: str

    def rank_behaviors(self, activity: Activity) -> np.ndarray:
        """``(n_states, n_behaviors)`` int array: behavior indices, best first, per encoded state."""


class GroundTruthProposer:
    """Proposes the activity file's own answer: an oracle for tests and ablations.

    This is *not* learning from demonstration; user-facing experiments label it
    ``oracle``.
    """

    name = "oracle"

    def rank_behaviors(self, activity: Activity) -> np.ndarray:
        ranking = np.empty((activity.n_states, activity.n_behaviors), dtype=np.int64)
        for s in range(activity.n_states):
            k, f, _ = activity.decode(s)
            best = int(activity.appropriate[k, f.index])
            ranking[s] = [best] + [b for b in range(activity.n_behaviors) if b != best]
        return ranking


@dataclass(frozen=True, eq=False)
class CandidateSpec:
    """The fixed part of a candidate set: ranking, available actions, starting depth.

    Attributes
    ----------
    rank_position
        ``(n_states, n_behaviors)``: position of each behavior in the state's ranking.
    available
        ``(n_actions,)`` bool: labeled behaviors that exist (have a demonstration).
    initial_depth
        How many ranked behaviors are admitted at the start (1 for LfD+RL, all for RL-only).
    """

    rank_position: np.ndarray
    available: np.ndarray
    initial_depth: int

    @property
    def n_behaviors(self) -> int:
        return self.rank_position.shape[1]

    @property
    def start_depth(self) -> np.ndarray:
        """Per-state starting depth: ``initial_depth``, deepened until some action is available.

        So a candidate set is never empty (a proposed behavior may have no
        demonstration with any labels).
        """
        S = self.rank_position.shape[0]
        depth = np.full(S, self.initial_depth, dtype=np.int64)
        while True:
            empty = ~self.mask(np.arange(S), depth).any(axis=1) & (depth < self.n_behaviors)
            if not empty.any():
                return depth
            depth[empty] += 1

    @classmethod
    def all_actions(cls, activity: Activity, available: np.ndarray | None = None) -> CandidateSpec:
        """RL-only: every available labeled behavior is a candidate everywhere."""
        B = activity.n_behaviors
        rank_position = np.broadcast_to(np.arange(B), (activity.n_states, B)).copy()
        return cls(rank_position, _available(activity, available), B)

    @classmethod
    def from_proposer(
        cls, activity: Activity, proposer: BehaviorProposer, available: np.ndarray | None = None
    ) -> CandidateSpec:
        """LfD+RL: start with the proposer's top behavior in each state."""
        ranking = np.asarray(proposer.rank_behaviors(activity))
        if ranking.shape != (activity.n_states, activity.n_behaviors):
            raise ValueError(f"ranking has shape {ranking.shape}, expected {(activity.n_states, activity.n_behaviors)}")
        position = np.empty_like(ranking)
        np.put_along_axis(position, ranking, np.arange(activity.n_behaviors)[None, :], axis=1)
        return cls(position, _available(activity, available), 1)

    def mask(self, state: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Candidate actions of ``state`` given its ``depth``; shape ``state.shape + (n_actions,)``.

        The admitted variants, by :func:`.rules.candidates` (no label narrowing).
        """
        state = np.asarray(state)
        depth = np.broadcast_to(np.asarray(depth), state.shape)
        out = np.zeros(state.shape + self.available.shape, dtype=bool)
        no_labels = np.zeros(N_LABELS, dtype=np.int64)
        for i in np.ndindex(state.shape):
            rules.candidates(self.rank_position[state[i]], self.available, depth[i], False, no_labels, False, out[i])
        return out


def available_actions(activity: Activity, labeled_counts: dict) -> np.ndarray:
    """``(n_actions,)`` bool: the labeled behaviors with at least one demonstration.

    ``labeled_counts`` maps ``(behavior, speech, movement)`` to a count, as
    :meth:`Repository.labeled_behaviors <assistlearn.repository.Repository.labeled_behaviors>`
    returns it; behaviors the activity does not have are ignored.
    """
    mask = np.zeros(activity.n_actions, dtype=bool)
    for (behavior, speech, movement), n in labeled_counts.items():
        if n > 0 and behavior in activity.behavior_ids:
            mask[activity.encode_action(behavior, speech, movement)] = True
    return mask


def _available(activity: Activity, available: np.ndarray | None) -> np.ndarray:
    if available is None:
        return np.ones(activity.n_actions, dtype=bool)
    available = np.asarray(available, dtype=bool)
    if available.shape != (activity.n_actions,):
        raise ValueError(f"available has shape {available.shape}, expected ({activity.n_actions},)")
    if not available.any():
        raise ValueError("no labeled behavior is available")
    return available
