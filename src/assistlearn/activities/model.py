"""The activity model: steps, behaviors, the state encoding and the ground truth.

An activity is data (a YAML file, see ``data/tea-making.yaml``); this module turns
it into an immutable :class:`Activity` with the integer encodings that the
environment and the learners use:

* state ``s = (step, functioning, activity)`` -> ``(step * 5 + fnc) * 5 + ac``;
* labeled behavior ``(behavior, speech, movement)`` -> ``behavior * 9 + speech * 3 + movement``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol

import numpy as np

from ..states import (
    N_ACTIVITY,
    N_FUNCTIONING,
    N_LABELS,
    ActivityState,
    FunctioningState,
    MovementLabel,
    SpeechLabel,
    label_index,
    label_pair,
)


@dataclass(frozen=True)
class Behavior:
    """A behavior class the robot learns (Table 3)."""

    id: str
    name: str
    description: str = ""
    phrases: dict[SpeechLabel, tuple[str, ...]] = field(default_factory=dict, hash=False)
    """The file's own wording of the behavior for the simulated caregivers, by speech label
    (``behaviors[].phrases``): phrases with placeholders (:data:`~.wording.PLACEHOLDERS`). A
    label left out keeps the simulator's built-in wording, made of the step's action and objects."""


@dataclass(frozen=True)
class Step:
    """A robot activity state ``s_r``: one step of the activity."""

    id: str
    behavior: str
    """The behavior a caregiver shows when the user is focused at this step."""
    action: str
    """What the user does at this step, in words ("fill the kettle with water")."""
    objects: tuple[str, ...] = ()
    optional: bool = False
    """An optional step may be skipped when the user does not want it."""


@dataclass(frozen=True)
class Scenario:
    """The environment states a demonstrated behavior is meant for (any of each)."""

    steps: tuple[str, ...]
    functioning: tuple[FunctioningState, ...]
    activity: tuple[ActivityState, ...]


@dataclass(frozen=True)
class DemonstratedBehavior:
    """A behavior caregivers are asked to demonstrate (Table 1), mapped to its class."""

    number: int
    text: str
    behavior: str
    scenario: Scenario


STEP_BEHAVIOR = "step"
"""A rule's behavior that means each step's own behavior (so no behavior may have this id)."""

ANY = "any"
"""A rule's or a scenario's ``step`` (or ``functioning``) that means every one (so no step may have this id)."""


@dataclass(frozen=True)
class Rule:
    """``when`` (steps, functioning states; empty means any) -> behavior id or :data:`STEP_BEHAVIOR`."""

    steps: tuple[str, ...]
    functioning: tuple[FunctioningState, ...]
    behavior: str


class When(Protocol):
    """The condition of an activity's assistance rule or of a user profile's override: the steps and
    the functioning states it names, empty meaning any. Tried in order, the first that matches wins."""

    steps: tuple[str, ...]
    functioning: tuple[FunctioningState, ...]


def matches(when: When, step: str, functioning: FunctioningState) -> bool:
    """Whether ``when`` matches the state of ``step`` and ``functioning``."""
    return (not when.steps or step in when.steps) and (not when.functioning or functioning in when.functioning)


@dataclass(frozen=True)
class Shadowed:
    """A ``when`` that never applies (:func:`never_applies`), and the ones before it that take its states."""

    index: int
    by: tuple[int, ...]


def never_applies(whens: Sequence[When], step_ids: Sequence[str]) -> Shadowed | None:
    """The first of ``whens`` that is never the first to match a state of the steps ``step_ids``
    (every state it matches, one before it matches too), or ``None`` if each is.

    ``when.steps`` are assumed to be among ``step_ids`` (the callers refuse any other first)."""
    each: list[set[tuple[str, FunctioningState]]] = []
    taken: set[tuple[str, FunctioningState]] = set()
    for i, when in enumerate(whens):
        states = {(k, f) for k in (when.steps or step_ids) for f in (when.functioning or FunctioningState)}
        if states <= taken:
            return Shadowed(i, tuple(j for j, before in enumerate(each) if before & states))
        each.append(states)
        taken |= states
    return None


@dataclass(frozen=True)
class Activity:
    """An assistive activity: ordered steps, behavior classes and the ground truth.

    Build one with :func:`assistlearn.activities.load_activity`.
    """

    name: str
    description: str
    behaviors: tuple[Behavior, ...]
    steps: tuple[Step, ...]
    rules: tuple[Rule, ...]
    start: tuple[int, FunctioningState, ActivityState]
    demonstrations: tuple[DemonstratedBehavior, ...] = ()
    source: str | None = field(default=None, compare=False)

    # -- sizes ---------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        return len(self.steps)

    @property
    def n_behaviors(self) -> int:
        return len(self.behaviors)

    @property
    def n_states(self) -> int:
        return self.n_steps * N_FUNCTIONING * N_ACTIVITY

    @property
    def n_actions(self) -> int:
        return self.n_behaviors * N_LABELS

    @property
    def terminal_step(self) -> int:
        """The last step: completing it focused ends the activity."""
        return self.n_steps - 1

    @cached_property
    def behavior_ids(self) -> tuple[str, ...]:
        return tuple(b.id for b in self.behaviors)

    @cached_property
    def step_ids(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.steps)

    # -- lookups -------------------------------------------------------------
    def step_index(self, step: str | int) -> int:
        """Index of a step given by id or index; ``ValueError`` if unknown."""
        if isinstance(step, (int, np.integer)):
            if not 0 <= step < self.n_steps:
                raise ValueError(f"step index {step} is outside 0..{self.n_steps - 1}")
            return int(step)
        try:
            return self.step_ids.index(step)
        except ValueError:
            raise ValueError(
                f"unknown step {step!r} in activity {self.name!r} (choose from {', '.join(self.step_ids)})"
            ) from None

    def behavior_index(self, behavior: str | int) -> int:
        """Index of a behavior given by id or index; ``ValueError`` if unknown."""
        if isinstance(behavior, (int, np.integer)):
            if not 0 <= behavior < self.n_behaviors:
                raise ValueError(f"behavior index {behavior} is outside 0..{self.n_behaviors - 1}")
            return int(behavior)
        try:
            return self.behavior_ids.index(behavior)
        except ValueError:
            raise ValueError(
                f"unknown behavior {behavior!r} in activity {self.name!r} "
                f"(choose from {', '.join(self.behavior_ids)})"
            ) from None

    # -- encodings -----------------------------------------------------------
    def encode(
        self, step: str | int, functioning: FunctioningState | str, activity: ActivityState | str
    ) -> int:
        """Encode an environment state to an integer in ``range(n_states)``."""
        k = self.step_index(step)
        f = FunctioningState.parse(functioning).index
        a = ActivityState.parse(activity).index
        return (k * N_FUNCTIONING + f) * N_ACTIVITY + a

    def decode(self, state: int) -> tuple[int, FunctioningState, ActivityState]:
        """Inverse of :meth:`encode`: ``(step index, functioning, activity)``."""
        if not 0 <= state < self.n_states:
            raise ValueError(f"state {state} is outside 0..{self.n_states - 1}")
        rest, a = divmod(int(state), N_ACTIVITY)
        k, f = divmod(rest, N_FUNCTIONING)
        return k, list(FunctioningState)[f], list(ActivityState)[a]

    def state_names(self, state: int) -> dict[str, str]:
        """The decoded state as names, e.g. ``{"step": "fill_kettle", ...}``."""
        k, f, a = self.decode(state)
        return {"step": self.step_ids[k], "functioning": f.value, "activity": a.value}

    def encode_action(
        self, behavior: str | int, speech: SpeechLabel | str, movement: MovementLabel | str
    ) -> int:
        """Encode a labeled behavior to an integer in ``range(n_actions)``."""
        return self.behavior_index(behavior) * N_LABELS + label_index(speech, movement)

    def decode_action(self, action: int) -> tuple[int, SpeechLabel, MovementLabel]:
        """Inverse of :meth:`encode_action`: ``(behavior index, speech, movement)``."""
        if not 0 <= action < self.n_actions:
            raise ValueError(f"action {action} is outside 0..{self.n_actions - 1}")
        b, lab = divmod(int(action), N_LABELS)
        speech, movement = label_pair(lab)
        return b, speech, movement

    def action_names(self, action: int) -> dict[str, str]:
        b, speech, movement = self.decode_action(action)
        return {"behavior": self.behavior_ids[b], "speech": speech.value, "movement": movement.value}

    # -- ground truth --------------------------------------------------------
    @cached_property
    def appropriate(self) -> np.ndarray:
        """``appropriate[step, fnc]``: the index of the behavior a caregiver would show.

        Drives the simulated user and the simulated demonstrators; never the learner.
        """
        table = np.full((self.n_steps, N_FUNCTIONING), -1, dtype=np.int64)
        for k, step in enumerate(self.steps):
            for f in FunctioningState:
                for rule in self.rules:
                    if not matches(rule, step.id, f):
                        continue
                    bid = step.behavior if rule.behavior == STEP_BEHAVIOR else rule.behavior
                    table[k, f.index] = self.behavior_ids.index(bid)
                    break
        return table

    def appropriate_behavior(self, step: str | int, functioning: FunctioningState | str) -> str:
        """The id of the appropriate behavior for a step and functioning state."""
        k = self.step_index(step)
        return self.behavior_ids[self.appropriate[k, FunctioningState.parse(functioning).index]]
