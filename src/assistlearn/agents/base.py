"""What every tabular learner shares: the candidate sets, the episode loop, saving.

A learner chooses among the labeled behaviors its candidate set admits in a
state (:mod:`.candidates`; the widening rule is :func:`.rules.admit`). The
subclasses add what they learn (:class:`~.qlearning.QLearningUCB`: Q values;
:class:`~.pooled.PooledLearner`: pooled evidence) and choose by their own rule.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import BinaryIO, Callable, ClassVar

import numpy as np

from .._files import open_private
from ..errors import ModelFileError
from ..states import N_LABELS
from . import rules
from .candidates import CandidateSpec


@dataclass
class EpisodeStats:
    """What one episode cost and earned."""

    steps: int
    total_reward: float
    undesirable: int
    """Turns that put the user in an undesirable state (negative reward)."""
    terminated: bool


class TabularAgent:
    """Candidate sets, the episode loop and ``.npz`` persistence (no pickle).

    Subclasses set ``FORMAT``, ``CONFIG`` (the config dataclass), ``LEARNED`` (the
    names of their learned arrays) and implement ``_choose``, ``_greedy`` and ``_learn``.
    """

    FORMAT: ClassVar[str]
    CONFIG: ClassVar[type]
    LEARNED: ClassVar[tuple[str, ...]] = ()
    ADDED: ClassVar[tuple[str, ...]] = ()
    """Arrays that files of an older version of the format may lack."""

    def __init__(self, candidates: CandidateSpec, config=None, seed: int | None = None) -> None:
        self.spec = candidates
        self.config = config if config is not None else self.CONFIG()
        self.seed = seed
        S = candidates.rank_position.shape[0]
        A = candidates.available.shape[0]
        self.keys = np.random.default_rng(seed).random((S, A))
        self.counts = np.zeros((S, A), dtype=np.int64)
        self.helped = np.zeros((S, A), dtype=np.int64)
        self.visits = np.zeros(S, dtype=np.int64)
        self.depth = candidates.start_depth
        self.label_helped = np.zeros(N_LABELS, dtype=np.int64)
        """Tries, in any state, that helped, per (speech, movement) label."""
        self.open_labels = np.zeros(S, dtype=bool)
        """States whose candidates have every label (the shared-labels learner)."""
        self.episodes = 0
        self._scratch = np.zeros(A, dtype=np.bool_)

    @property
    def n_states(self) -> int:
        return self.counts.shape[0]

    @property
    def narrow(self) -> bool:
        """Whether candidates are narrowed to the labels that helped (the shared-labels learner)."""
        return False

    def candidate_mask(self, state: int | np.ndarray) -> np.ndarray:
        """Candidate actions of ``state`` (an int or an array of states), without widening."""
        table = rules.candidate_table(
            self.spec.rank_position, self.spec.available, self.depth, self.narrow, self.label_helped, self.open_labels
        )
        return table[state]

    def _admit(self, state: int) -> np.ndarray:
        """The state's candidates, widened while they are exhausted (:func:`.rules.admit`)."""
        rules.admit(
            self.spec.rank_position[state], self.spec.available, self.depth, self.open_labels, state, self.narrow,
            self.label_helped, self.counts[state], self.helped[state], self.config.fallback_after, self._scratch,
        )
        return self._scratch

    def act(self, state: int) -> int:
        """Choose a labeled behavior to explore or exploit (may widen the state's candidate set)."""
        return int(self._choose(state, self._admit(state)))

    def widen(self, state: int) -> None:
        """Widen the state's candidate set as :meth:`act` does before it chooses (no choice, no randomness).

        For a copy of the policy that learns a turn another copy chose (two robots of one user).
        """
        self._admit(state)

    def update(self, state: int, action: int, reward: float, next_state: int, terminated: bool) -> None:
        """Learn from one turn."""
        self._learn(state, action, reward, next_state, terminated)

    def predict(self, state: int, deterministic: bool = True) -> tuple[int, None]:
        """Stable-Baselines3-style: the greedy candidate (``deterministic``) or the exploring choice.

        No side effects: unlike :meth:`act` it never widens a candidate set.
        """
        if not deterministic:
            return int(self._choose(state, self.candidate_mask(state))), None
        return int(self.greedy_policy()[state]), None

    def greedy_policy(self) -> np.ndarray:
        """The greedy action of every state."""
        raise NotImplementedError

    def run_episode(self, env, learn: bool = True, seed: int | None = None) -> EpisodeStats:
        """Play one episode in a Gymnasium env: its reset (``seed``, if given, seeds it) and its turns.

        One reset per episode, at its start: a drifting user's env counts its resets as the
        user's episodes, so an extra reset between episodes would bring a change early.
        """
        state, _ = env.reset(seed=seed)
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
        self.episodes += learn
        return EpisodeStats(steps, total, bad, bool(terminated))

    def learn(
        self,
        env,
        n_episodes: int,
        env_seed: int | None = None,
        callback: Callable[[int, EpisodeStats], None] | None = None,
    ) -> TabularAgent:
        """Learn for ``n_episodes`` episodes in ``env``; returns ``self`` (Stable-Baselines3's way).

        ``history_`` then holds each episode's :class:`EpisodeStats`. ``env_seed``
        seeds the environment's first reset (later resets continue its random
        stream). ``callback(episode, stats)`` is called after each episode. Calling
        it again on the same env continues: ``learn(env, 3)`` then ``learn(env, 2)``
        is ``learn(env, 5)``.
        """
        self.history_: list[EpisodeStats] = []
        for episode in range(n_episodes):
            stats = self.run_episode(env, learn=True, seed=env_seed if episode == 0 else None)
            self.history_.append(stats)
            if callback is not None:
                callback(episode, stats)
        return self

    # -- persistence (no pickle) -------------------------------------------------
    _COMMON = ("counts", "helped", "visits", "depth", "keys", "label_helped", "open_labels")

    def save(self, file: str | Path | BinaryIO) -> str | Path | BinaryIO:
        """Save the learned arrays, candidate spec and parameters as ``.npz`` (a path or a binary file object)."""
        if isinstance(file, (str, Path)):  # a resident's policy: 0600
            with open_private(file) as out:
                self.save(out)
            return Path(file)
        meta = {"format": self.FORMAT, "config": asdict(self.config), "seed": self.seed, "episodes": self.episodes,
                "initial_depth": self.spec.initial_depth}
        derived = self._derived()
        names = [n for n in self.LEARNED + self._COMMON if n not in derived]
        np.savez_compressed(
            file, meta=np.array(json.dumps(meta)), rank_position=self.spec.rank_position, available=self.spec.available,
            **{name: getattr(self, name) for name in names},
        )
        return file

    def _derived(self) -> set[str]:
        """Arrays :meth:`save` leaves out because loading rebuilds them: the tie-break keys, drawn
        from the seed (most of a policy file's compressed bytes; assist writes it every turn)."""
        return {"keys"} if self.seed is not None else set()

    def _take(self, arrays: dict, names: tuple[str, ...]) -> None:
        """Set each of ``names`` from a loaded file's ``arrays``, of the same shape; one added to
        the format since (``ADDED``) or rebuilt on load (:meth:`_derived`) may be missing."""
        optional = set(self.ADDED) | self._derived()
        for name in names:
            if name not in arrays and name in optional:
                continue
            if arrays[name].shape != getattr(self, name).shape:
                raise ValueError(name)
            setattr(self, name, arrays[name].astype(getattr(self, name).dtype))

    @classmethod
    def load(cls, file: str | Path | BinaryIO, source: str | Path | None = None) -> TabularAgent:
        """Load an agent saved by :meth:`save`; ``ModelFileError`` (naming ``source``, or the path) if it is not one."""
        source = source if source is not None else (file if isinstance(file, (str, Path)) else "<bytes>")
        try:
            arrays, meta = _read(file)
            if meta.get("format") != cls.FORMAT:
                raise ValueError("format")
            return cls._from_arrays(arrays, meta)
        except FileNotFoundError:
            raise ModelFileError("no such file", file=source) from None
        except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError, TypeError) as exc:
            raise ModelFileError(f"not an assistlearn policy file ({exc.__class__.__name__}: {exc})", file=source) from None

    @classmethod
    def _from_arrays(cls, arrays: dict, meta: dict) -> TabularAgent:
        spec = CandidateSpec(arrays["rank_position"], arrays["available"].astype(bool), int(meta["initial_depth"]))
        agent = cls(spec, cls.CONFIG(**meta["config"]), meta["seed"])
        agent._take(arrays, cls.LEARNED + cls._COMMON)
        agent.episodes = int(meta["episodes"])
        return agent


def _read(file: str | Path | BinaryIO) -> tuple[dict, dict]:
    with np.load(file, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("meta")))
    if not isinstance(meta, dict):
        raise ValueError("meta")
    return arrays, meta

