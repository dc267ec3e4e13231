"""The vocabularies of the paper: user states and behavior labels.

The user state is ``s_u = (s_fnc, s_ac)``: a *functioning* state (how the user's
cognition is doing) and an *activity* state (what the user just did). The robot
state ``s_r`` is the activity step; steps belong to an activity file, not to this
module, so that a new activity needs no code change.

Labels describe *how* a behavior is displayed: speech wording (suggestive,
assertive, other) and movement activity (high, medium, low). A labeled behavior is
``(behavior, speech, movement)``.
"""

from __future__ import annotations

import enum

from .errors import UsageError


class _Vocabulary(str, enum.Enum):
    """A string enum whose members are looked up by value with a clear error."""

    @classmethod
    def parse(cls, value: str | _Vocabulary) -> _Vocabulary:
        """Return the member named ``value``; raise :class:`~assistlearn.errors.UsageError` (a ``ValueError``) naming the choices."""
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            choices = ", ".join(m.value for m in cls)
            raise UsageError(f"unknown {cls.kind()} {value!r} (choose from {choices})") from None

    @classmethod
    def kind(cls) -> str:
        return cls.__name__.replace("State", " state").replace("Label", " label").lower()

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(m.value for m in cls)

    @property
    def index(self) -> int:
        return list(type(self)).index(self)


class FunctioningState(_Vocabulary):
    """User functioning state ``s_fnc`` (paper, "User States")."""

    FOCUSED = "focused"
    """Attending to the activity: the only desirable functioning state."""
    DISTRACTED = "distracted"
    """Attention drawn away from the activity."""
    MEMORY_LAPSE = "memory_lapse"
    """Does not remember what comes next."""
    MISJUDGMENT = "misjudgment"
    """Misjudges what to do, e.g. a teabag into the kettle."""
    APATHETIC = "apathetic"
    """No longer wants to go on with the activity."""


class ActivityState(_Vocabulary):
    """User activity state ``s_ac`` (paper, "User States")."""

    COMPLETED = "completed"
    """Successfully completed the step: the only desirable activity state."""
    IDLE = "idle"
    """Does nothing."""
    REPEATING = "repeating"
    """Repeats a step already done."""
    INCORRECT = "incorrect"
    """Conducts a step incorrectly."""
    DECLINING = "declining"
    """Declines to continue the activity."""


class SpeechLabel(_Vocabulary):
    """Speech label ``l_s`` of a demonstration (paper, "Speech Labeling")."""

    ASSERTIVE = "assertive"
    """Exclusively imperative wording: "fill the kettle"."""
    SUGGESTIVE = "suggestive"
    """Propositional wording: "can you", "if you want", "try", "maybe"."""
    OTHER = "other"
    """Neither, e.g. social questions: "how are you doing today?"."""


class MovementLabel(_Vocabulary):
    """Movement activity label ``l_ma`` of a demonstration (paper, Eqs 4-5)."""

    HIGH = "high"
    """Much arm motion."""
    MEDIUM = "medium"
    """Some arm motion."""
    LOW = "low"
    """Little arm motion."""


N_FUNCTIONING = len(FunctioningState)
N_ACTIVITY = len(ActivityState)
N_SPEECH = len(SpeechLabel)
N_MOVEMENT = len(MovementLabel)
N_LABELS = N_SPEECH * N_MOVEMENT
"""Labels per behavior: 3 speech x 3 movement = 9."""

UNDESIRABLE_ACTIVITY = frozenset(
    {ActivityState.REPEATING, ActivityState.INCORRECT, ActivityState.DECLINING}
)
"""Activity states that are undesirable whatever the functioning state (Table 5)."""


def label_index(speech: SpeechLabel | str, movement: MovementLabel | str) -> int:
    """Index of a (speech, movement) label pair in ``range(N_LABELS)``."""
    return SpeechLabel.parse(speech).index * N_MOVEMENT + MovementLabel.parse(movement).index


def label_pair(index: int) -> tuple[SpeechLabel, MovementLabel]:
    """Inverse of :func:`label_index`."""
    if not 0 <= index < N_LABELS:
        raise ValueError(f"label index {index} is outside 0..{N_LABELS - 1}")
    s, m = divmod(index, N_MOVEMENT)
    return list(SpeechLabel)[s], list(MovementLabel)[m]
