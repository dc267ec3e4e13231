"""Tabular Q-learning with UCB exploration, one step at a time (the reference agent).

This is the paper's learner written plainly, to be read and to drive a real
robot turn by turn. :mod:`assistlearn.agents.batched` trains many runs of the same
algorithm at once and is tested against this one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import rules
from .base import EpisodeStats, TabularAgent
from .candidates import CandidateSpec

__all__ = ["EpisodeStats", "QLearningConfig", "QLearningUCB", "shared_labels_config"]


@dataclass(frozen=True)
class QLearningConfig:
    """Hyperparameters of Q-learning with UCB (paper values by default)."""

    gamma: float = 0.8
    """Discount factor."""
    alpha: float = 0.3
    """Learning rate."""
    alpha_power: float = 0.0
    """Step size ``alpha * n(s, a) ** -alpha_power``; 0 is the paper's constant rate."""
    lam: float = 0.1
    """UCB exploration weight lambda (0 is greedy)."""
    optimistic: bool = False
    """Start Q at ``r_max / (1 - gamma)`` (the paper's optimistic start) instead of 0."""
    r_max: float = 1.0
    """Largest one-step reward, for the optimistic start."""
    fallback_after: int = 2
    """Admit the next proposed behavior once the candidates were tried this often each (on average) and none helped."""
    share_labels: bool = False
    """Narrow every state's candidates to the labels that have helped this user in any state
    (:func:`~assistlearn.agents.rules.candidates`); a state whose narrowed candidates
    never help opens all labels. Off is the paper's learner."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma < 1:
            raise ValueError(f"gamma must be in [0, 1), got {self.gamma}")
        if not 0 < self.alpha <= 1:
            raise ValueError(f"alpha must be in (0, 1], got {self.alpha}")
        if self.lam < 0:
            raise ValueError(f"lam must be >= 0, got {self.lam}")
        if self.fallback_after < 1:
            raise ValueError(f"fallback_after must be >= 1, got {self.fallback_after}")

    @property
    def q_init(self) -> float:
        return self.r_max / (1 - self.gamma) if self.optimistic else 0.0


def shared_labels_config(base: QLearningConfig | None = None, **changes) -> QLearningConfig:
    """Our learner: ``base`` (default: the paper's values) with ``share_labels`` and ``fallback_after = 3``.

    With shared labels a state's narrowed candidate is usually one labeled
    behavior backed by its help in every other state; a user who complies 90% of
    the time fails it twice in a row once in a hundred tries, three times once
    in a thousand, so two failures are weak evidence against it
    (docs/personalization.md shows both).
    """
    return replace(base or QLearningConfig(), **{"share_labels": True, "fallback_after": 3, **changes})


class QLearningUCB(TabularAgent):
    """Q-learning with UCB exploration over a candidate set of labeled behaviors.

    Parameters
    ----------
    candidates
        Which actions are considered in which state (:class:`CandidateSpec`).
    config
        Hyperparameters.
    seed
        Seeds the agent's only randomness: the tie-break keys.
    """

    FORMAT = "assistlearn.q_policy/1"
    CONFIG = QLearningConfig
    LEARNED = ("q",)
    ADDED = ("label_helped", "open_labels")

    def __init__(self, candidates: CandidateSpec, config: QLearningConfig | None = None, seed: int | None = None) -> None:
        super().__init__(candidates, config, seed)
        self.q = np.full(self.counts.shape, self.config.q_init)

    @property
    def narrow(self) -> bool:
        return self.config.share_labels

    def _choose(self, state: int, cand: np.ndarray) -> int:
        return rules.ucb_choose(self.q[state], self.counts[state], self.visits[state], self.config.lam, cand, self.keys[state])

    def _learn(self, state: int, action: int, reward: float, next_state: int, terminated: bool) -> None:
        """One Q-learning update: ``Q += alpha (r + gamma max_a' Q(s', a') - Q)``."""
        c = self.config
        cand2 = self.candidate_mask(next_state)
        rules.record(self.counts, self.helped, self.visits, self.label_helped, state, action, reward)
        rules.q_update(self.q, self.counts, state, action, reward, next_state, terminated, cand2, c.gamma, c.alpha, c.alpha_power)

    def greedy_policy(self) -> np.ndarray:
        """The greedy action of every state."""
        cand = self.candidate_mask(np.arange(self.n_states))
        return rules.greedy_table(self.q, cand, self.keys)
