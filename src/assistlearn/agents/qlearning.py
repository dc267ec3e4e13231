"""Tabular Q-learning with UCB exploration, one step at a time (the reference agent).

This is the paper's learner written plainly, to be read and to drive a real
robot turn by turn. :mod:`assistlearn.agents.batched` trains many runs of the same
algorithm at once and is tested against this one.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import BinaryIO, Callable

import numpy as np

from ..errors import ModelFileError
from ..states import N_LABELS
from .candidates import CandidateSpec, exhausted, narrow_to_labels
from .ucb import argmax_tiebreak, ucb_scores

FORMAT = "assistlearn.q_policy/1"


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
    (:func:`~assistlearn.agents.candidates.helpful_labels`); a state whose narrowed candidates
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


@dataclass
class EpisodeStats:
    """What one episode cost and earned."""

    steps: int
    total_reward: float
    undesirable: int
    """Turns that put the user in an undesirable state (negative reward)."""
    terminated: bool


class QLearningUCB:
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

    def __init__(self, candidates: CandidateSpec, config: QLearningConfig | None = None, seed: int | None = None) -> None:
        self.spec = candidates
        self.config = config or QLearningConfig()
        self.seed = seed
        S, B = candidates.rank_position.shape
        A = candidates.available.shape[0]
        rng = np.random.default_rng(seed)
        self.keys = rng.random((S, A))
        self.q = np.full((S, A), self.config.q_init)
        self.counts = np.zeros((S, A), dtype=np.int64)
        self.helped = np.zeros((S, A), dtype=np.int64)
        self.visits = np.zeros(S, dtype=np.int64)
        self.depth = candidates.start_depth
        self.label_helped = np.zeros(N_LABELS, dtype=np.int64)
        """Tries, in any state, that helped, per (speech, movement) label."""
        self.open_labels = np.zeros(S, dtype=bool)
        """States whose candidates have every label (``share_labels``)."""
        self.episodes = 0

    @property
    def n_states(self) -> int:
        return self.q.shape[0]

    def candidate_mask(self, state: int | np.ndarray) -> np.ndarray:
        """Candidate actions of ``state`` (an int or an array of states).

        With ``share_labels``, the admitted variants with a helpful label, unless
        the state has opened every label or none of its variants has one.
        """
        state = np.asarray(state)
        cand = self.spec.mask(state, self.depth[state])
        if self.config.share_labels:
            cand = narrow_to_labels(cand, self.label_helped, self.open_labels[state])
        return cand

    def _admit(self, state: int) -> np.ndarray:
        """The state's candidates, widened while they are exhausted.

        The next ranked behavior is admitted first (a tree mistake is likelier than
        labels that helped everywhere else failing here); a state opens every label
        when no behavior is left to admit.
        """
        c = self.config
        B = self.spec.n_behaviors
        while True:
            cand = self.candidate_mask(state)
            if not exhausted(cand, self.counts[state], self.helped[state], c.fallback_after):
                return cand
            if c.share_labels and not self.open_labels[state] and self.depth[state] >= B:
                self.open_labels[state] = True
            elif self.depth[state] < B:
                self.depth[state] += 1
            else:
                return cand

    def act(self, state: int) -> int:
        """Choose a labeled behavior by UCB (may widen the state's candidate set)."""
        cand = self._admit(state)
        scores = ucb_scores(self.q[state], self.counts[state], self.visits[state], self.config.lam, cand)
        return int(argmax_tiebreak(scores, self.keys[state]))

    def update(self, state: int, action: int, reward: float, next_state: int, terminated: bool) -> None:
        """One Q-learning update: ``Q += alpha (r + gamma max_a' Q(s', a') - Q)``."""
        c = self.config
        if terminated:
            target = reward
        else:
            cand = self.candidate_mask(next_state)
            target = reward + c.gamma * np.where(cand, self.q[next_state], -np.inf).max()
        self.counts[state, action] += 1
        step_size = c.alpha if c.alpha_power == 0.0 else c.alpha * self.counts[state, action] ** (-c.alpha_power)
        self.q[state, action] += step_size * (target - self.q[state, action])
        self.helped[state, action] += reward >= 0
        self.label_helped[action % N_LABELS] += reward >= 0
        self.visits[state] += 1

    def predict(self, state: int, deterministic: bool = True) -> tuple[int, None]:
        """Stable-Baselines3-style: the greedy candidate (``deterministic``) or the UCB choice."""
        if not deterministic:
            return self.act(state), None
        cand = self.candidate_mask(state)
        return int(argmax_tiebreak(np.where(cand, self.q[state], -np.inf), self.keys[state])), None

    def greedy_policy(self) -> np.ndarray:
        """The greedy action of every state."""
        cand = self.candidate_mask(np.arange(self.n_states))
        return argmax_tiebreak(np.where(cand, self.q, -np.inf), self.keys)

    def run_episode(self, env, learn: bool = True) -> EpisodeStats:
        """Play one episode in a Gymnasium env (already reset by :meth:`learn`)."""
        state = self._state
        steps, total, bad = 0, 0.0, 0
        while True:
            action = self.act(state) if learn else self.predict(state)[0]
            next_state, reward, terminated, truncated, _ = env.step(action)
            if learn:
                self.update(state, action, reward, next_state, terminated)
            steps += 1
            total += reward
            bad += reward < 0
            state = next_state
            if terminated or truncated:
                break
        self._state, _ = env.reset()
        self.episodes += learn
        return EpisodeStats(steps, total, bad, bool(terminated))

    def learn(
        self,
        env,
        n_episodes: int,
        env_seed: int | None = None,
        callback: Callable[[int, EpisodeStats], None] | None = None,
    ) -> list[EpisodeStats]:
        """Learn for ``n_episodes`` episodes in ``env``; returns each episode's stats.

        ``env_seed`` seeds the environment's first reset (later resets continue
        its random stream). ``callback(episode, stats)`` is called after each episode.
        """
        self._state, _ = env.reset(seed=env_seed)
        history = []
        for episode in range(n_episodes):
            stats = self.run_episode(env, learn=True)
            history.append(stats)
            if callback is not None:
                callback(episode, stats)
        return history

    # -- persistence (no pickle) -------------------------------------------------
    def save(self, file: str | Path | BinaryIO) -> str | Path | BinaryIO:
        """Save Q, counts, depths, keys, label statistics, candidate spec and parameters as ``.npz``.

        ``file`` is a path or a binary file object (``io.BytesIO`` for a database blob).
        """
        if isinstance(file, (str, Path)):
            file = Path(file)
            file.parent.mkdir(parents=True, exist_ok=True)
        meta = {"format": FORMAT, "config": asdict(self.config), "seed": self.seed, "episodes": self.episodes,
                "initial_depth": self.spec.initial_depth}
        np.savez_compressed(
            file, meta=np.array(json.dumps(meta)), rank_position=self.spec.rank_position, available=self.spec.available,
            **{name: getattr(self, name) for name in _STATE},
        )
        return file

    @classmethod
    def load(cls, file: str | Path | BinaryIO, source: str | Path | None = None) -> QLearningUCB:
        """Load an agent saved by :meth:`save` from a path or binary file object.

        ``ModelFileError`` (naming ``source``, or the path) if it is not one. Files
        written before the label statistics existed load with them empty.
        """
        source = source if source is not None else (file if isinstance(file, (str, Path)) else "<bytes>")
        try:
            with np.load(file, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
            meta = json.loads(str(arrays.pop("meta")))
            if not isinstance(meta, dict) or meta.get("format") != FORMAT:
                raise ValueError("format")
            spec = CandidateSpec(arrays["rank_position"], arrays["available"].astype(bool), int(meta["initial_depth"]))
            agent = cls(spec, QLearningConfig(**meta["config"]), meta["seed"])
            for name in _STATE:
                if name not in arrays and name in _ADDED:
                    continue
                if arrays[name].shape != getattr(agent, name).shape:
                    raise ValueError(name)
                setattr(agent, name, arrays[name].astype(getattr(agent, name).dtype))
            agent.episodes = int(meta["episodes"])
        except FileNotFoundError:
            raise ModelFileError("no such file", file=source) from None
        except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError, TypeError) as exc:
            raise ModelFileError(f"not an assistlearn Q-policy file ({exc.__class__.__name__}: {exc})", file=source) from None
        return agent


_STATE = ("q", "counts", "helped", "visits", "depth", "keys", "label_helped", "open_labels")
"""The learned arrays :meth:`QLearningUCB.save` writes."""
_ADDED = ("label_helped", "open_labels")
"""Arrays that files of the first format version lack."""
