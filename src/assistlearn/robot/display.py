"""Showing a learned behavior: whose words and whose gesture to imitate, and how the robot displays it.

A labeled behavior ``(behavior, speech, movement)`` chosen by the learned
policies stands for the usable demonstrations that carry those labels in the
repository. Words name objects ("turn the faucet on"), so what the robot says
must fit the step the user is at: at "stir", a "remind" demonstrated at the
faucet would name the faucet. :func:`choose_demonstration` therefore takes the
first of three levels that has candidates, and says which one it took
(:attr:`Choice.source`):

1. ``"this_step"``: a demonstration of this behavior given at this step with
   both labels; its words and its gesture are shown together.
2. ``"composed"``: the words of a demonstration of this behavior given at this
   step with this speech label, and the gesture (arm trajectory) of a
   demonstration of this behavior with this movement label, given at this step
   if there is one, otherwise at any step (a gesture names objects less than
   words do). The speech label comes from the text and the movement label from
   the joint track (Eqs 4-5), so the behavior shown has exactly the chosen
   labels.
3. ``"other_step"``: a demonstration with both labels given at another step,
   words and gesture together; the words may name another step's objects, and
   the choice says so.

Within a level, each part (the words' candidates, the gesture's candidates)
is picked by a rule:

- ``"typical"``: the one whose movement activity (Eqs 4-5,
  :func:`~assistlearn.labeling.movement_activity`) is closest to the median of
  the candidates, ties broken by the smaller id. Always the same one: a
  predictable robot for a user who finds change confusing.
- ``"varied"``: one uniformly at random with the given ``numpy.random.Generator``
  (the words first, then the gesture), never the one shown last time for that
  part (``previous``) when there is another: the robot does not repeat itself
  word for word. :class:`DemonstrationChooser` remembers ``previous`` per
  labeled behavior.

:func:`display` then has the robot imitate the choice (paper, Fig. 6: Casper
replays the demonstrator's speech and gesture).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..demonstrations.record import Demonstration
from ..errors import RepositoryError, UsageError
from ..labeling import movement_activity
from ..repository.store import Repository
from ..states import MovementLabel, SpeechLabel
from .interface import Robot
from .model import Expression

RULES = ("typical", "varied")
SOURCES = ("this_step", "composed", "other_step")
"""The levels of :func:`choose_demonstration`, in the order they are tried."""


@dataclass(frozen=True)
class Choice:
    """What the robot shows for a labeled behavior: whose words, whose gesture, and from which level."""

    words: Demonstration
    """The demonstration whose utterances are said; it carries the chosen speech label."""
    gesture: Demonstration
    """The demonstration whose arm trajectory is played; it carries the chosen movement label."""
    source: str
    """``"this_step"``, ``"composed"`` or ``"other_step"`` (module docstring)."""

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise UsageError(f"unknown source {self.source!r} (choose from {', '.join(SOURCES)})")

    @classmethod
    def of(cls, demonstration: Demonstration, source: str = "this_step") -> Choice:
        """One demonstration's words and gesture together."""
        return cls(demonstration, demonstration, source)

    @property
    def ids(self) -> tuple[str, ...]:
        """The demonstration ids shown: one, or the words' then the gesture's when composed."""
        return (self.words.id,) if self.words.id == self.gesture.id else (self.words.id, self.gesture.id)

    @property
    def text(self) -> str:
        """What the robot says."""
        return self.words.text


def _pick(candidates: list[Demonstration], rule: str, rng: np.random.Generator | None,
          previous: str | None) -> Demonstration:
    """One of ``candidates`` (sorted by id, not empty) by ``rule`` (module docstring)."""
    if rule == "typical":
        activity = np.array([movement_activity(d.joints) if len(d.joints) > 1 else 0.0 for d in candidates])
        distance = np.abs(activity - np.median(activity))
        return candidates[min(range(len(candidates)), key=lambda i: (distance[i], candidates[i].id))]
    fresh = [d for d in candidates if d.id != previous] or candidates
    return fresh[int(rng.integers(len(fresh)))]


def choose_demonstration(
    repo: Repository,
    behavior: str,
    speech: SpeechLabel | str,
    movement: MovementLabel | str,
    *,
    step: str,
    activity: str | None = None,
    rng: np.random.Generator | None = None,
    rule: str = "typical",
    previous: Choice | None = None,
) -> Choice:
    """The words and the gesture to imitate for a labeled behavior at a step (module docstring).

    Parameters
    ----------
    repo
        The behavior repository; only usable, labeled demonstrations are considered.
    behavior, speech, movement
        The labeled behavior.
    step
        The activity step the robot is at (an id of the activity's steps).
    activity
        Only this activity's demonstrations (step ids mean something within
        one activity); ``None`` for every activity's.
    rng
        The random source of ``"varied"`` (required for it, unused by ``"typical"``).
    rule
        ``"typical"`` or ``"varied"``.
    previous
        What was shown last time for this labeled behavior: ``"varied"`` leaves
        out its words' demonstration from the words' candidates and its
        gesture's from the gesture's, unless it is the only candidate.

    Returns
    -------
    Choice
        The words' and the gesture's demonstrations and the level used.

    Raises
    ------
    RepositoryError
        If no level has candidates (no usable demonstration has both labels
        and none can be composed at this step); the message names the labels
        this behavior does have.
    ValueError
        For an unknown rule or label, or ``"varied"`` without ``rng``.
    """
    if rule not in RULES:
        raise UsageError(f"unknown rule {rule!r} (choose from {', '.join(RULES)})")
    if rule == "varied" and not isinstance(rng, np.random.Generator):
        raise ValueError(f"rule 'varied' needs a numpy.random.Generator as rng, got {rng!r}")
    speech, movement = SpeechLabel.parse(speech), MovementLabel.parse(movement)
    said = None if previous is None else previous.words.id
    moved = None if previous is None else previous.gesture.id

    def candidates(**where) -> list[Demonstration]:
        # Each level loads only what it needs: a behavior's demonstrations are many, a step's few.
        found = repo.demonstrations(behavior=behavior, activity=activity, usable=True, labeled=True, **where)
        return sorted(found, key=lambda d: d.id)

    here = candidates(step=step)
    both = [d for d in here if d.speech_label is speech and d.movement_label is movement]
    if both:
        return Choice.of(_pick(both, rule, rng, said), "this_step")
    words = [d for d in here if d.speech_label is speech]
    if words:
        gestures = [d for d in here if d.movement_label is movement] or candidates(movement=movement)
        if gestures:
            return Choice(_pick(words, rule, rng, said), _pick(gestures, rule, rng, moved), "composed")
    elsewhere = candidates(speech=speech, movement=movement)
    if elsewhere:
        return Choice.of(_pick(elsewhere, rule, rng, said), "other_step")
    have = sorted(f"{s.value}/{m.value}" for (b, s, m) in repo.labeled_behaviors(activity) if b == behavior)
    offer = f"; it has {', '.join(have)}" if have else "; it has no labeled usable demonstrations"
    raise RepositoryError(
        f"no usable demonstration of behavior {behavior!r} with speech {speech.value!r} and movement "
        f"{movement.value!r}{offer}", file=repo.location)


@dataclass
class DemonstrationChooser:
    """:func:`choose_demonstration` with a memory of the last choice per labeled behavior.

    Parameters
    ----------
    repo
        The behavior repository.
    rule
        ``"typical"`` or ``"varied"``.
    rng
        The random source (``"varied"``).
    activity
        Only this activity's demonstrations (``None``: every activity's).
    """

    repo: Repository
    rule: str = "typical"
    rng: np.random.Generator | None = None
    activity: str | None = None
    last: dict[tuple[str, SpeechLabel, MovementLabel], Choice] = field(default_factory=dict)
    """Labeled behavior -> what was chosen last for it."""

    def choose(self, behavior: str, speech: SpeechLabel | str, movement: MovementLabel | str, *, step: str) -> Choice:
        """The choice for a labeled behavior at ``step``, remembered for the next time."""
        key = (behavior, SpeechLabel.parse(speech), MovementLabel.parse(movement))
        choice = choose_demonstration(
            self.repo, *key, step=step, activity=self.activity, rng=self.rng, rule=self.rule,
            previous=self.last.get(key),
        )
        self.last[key] = choice
        return choice


def display(robot: Robot, shown: Choice | Demonstration, *, tablet: bool = False) -> np.ndarray:
    """Have the robot imitate a choice (or one demonstration): its words, its gesture, then a smile.

    1. The face turns neutral (attentive, no judgment yet).
    2. The arms play the gesture's joint track at its rate (prepared by
       :func:`~assistlearn.robot.interface.prepare_trajectory`), and each of the
       words' utterances is said, in order of its start, at its start time in
       the demonstration, so words stay with the gesture they came with (where
       the motion is slowed down for the speed limit, they move with the pose
       they came with). When the words and the gesture come from two
       demonstrations (a ``"composed"`` choice), the start times are scaled by
       the ratio of their durations: each utterance starts at the same fraction
       of the gesture as of its own demonstration. With ``tablet`` the words
       are also shown on the chest tablet.
    3. When the gesture and the words have started, the face turns happy
       (encouragement), and the tablet is cleared.

    Returns
    -------
    numpy.ndarray
        The arm trajectory sent (``Robot.play``'s result).
    """
    choice = shown if isinstance(shown, Choice) else Choice.of(shown)
    words, gesture = choice.words, choice.gesture
    scale = 1.0 if words is gesture else gesture.duration / words.duration
    utterances = sorted(words.utterances, key=lambda u: u.start)
    robot.express(Expression.NEUTRAL)
    if tablet and utterances:
        robot.show(words.text)
    sent = robot.play(gesture.joints, gesture.rate_hz, speech=[(u.start * scale, u.text) for u in utterances])
    robot.express(Expression.HAPPY)
    if tablet and utterances:
        robot.show("")
    return sent
