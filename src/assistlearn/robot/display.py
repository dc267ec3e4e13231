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
   words and gesture together.

Words borrowed from another step never name that step's objects or action
(:func:`words_for_step`, :attr:`Choice.wording`): they are restated for this
step (:func:`~assistlearn.activities.wording.restatements`: "Stop, pour the boiling
water into the cup instead." at the invitation becomes "Stop, make a cup of tea
instead."), provided the restatement names nothing of another step and keeps
the words' speech label under the speech rule; otherwise the robot says a
step-neutral sentence of that label (:data:`NEUTRAL_WORDS`). Words demonstrated
at this step are said as they were.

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

from dataclasses import dataclass, field, replace

import numpy as np

from ..activities import Activity
from ..activities.wording import foreign_mentions, restatements
from ..demonstrations.record import Demonstration, Utterance, validate_rate
from ..errors import DemonstrationError, RepositoryError, UsageError
from ..labeling import DEFAULT_LEXICON, label_speech, label_utterance, movement_activity
from ..repository.store import Repository
from ..states import MovementLabel, SpeechLabel
from .interface import Robot
from .model import Expression

RULES = ("typical", "varied")
SOURCES = ("this_step", "composed", "other_step")
"""The levels of :func:`choose_demonstration`, in the order they are tried."""
WORDINGS = ("as_demonstrated", "restated", "neutral")
"""How the words of a :class:`Choice` are said (:func:`words_for_step`)."""

NEUTRAL_WORDS: dict[SpeechLabel, tuple[str, ...]] = {
    SpeechLabel.ASSERTIVE: ("Look at me, please.", "Stay with me, please."),
    SpeechLabel.SUGGESTIVE: ("Maybe we could do it together?", "Let's do it together."),
    SpeechLabel.OTHER: ("I am right here with you.", "We are doing this together."),
}
"""Step-neutral sentences by speech label, for borrowed words that cannot be restated.

They name no object (no noun at all), so they fit any step of any activity; the
first that names nothing of another step is said. Each carries its label under
the speech rule (a test checks it)."""


@dataclass(frozen=True)
class Choice:
    """What the robot shows for a labeled behavior: whose words, whose gesture, and from which level."""

    words: Demonstration
    """The demonstration whose utterances are said; it carries the chosen speech label."""
    gesture: Demonstration
    """The demonstration whose arm trajectory is played; it carries the chosen movement label."""
    source: str
    """``"this_step"``, ``"composed"`` or ``"other_step"`` (module docstring)."""
    said: tuple[Utterance, ...] | None = None
    """What the robot says, timed as in the words' demonstration; ``None``: the words' own utterances."""
    wording: str = "as_demonstrated"
    """``"as_demonstrated"``, ``"restated"`` or ``"neutral"`` (:func:`words_for_step`)."""

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise UsageError(f"unknown source {self.source!r} (choose from {', '.join(SOURCES)})")
        if self.wording not in WORDINGS:
            raise UsageError(f"unknown wording {self.wording!r} (choose from {', '.join(WORDINGS)})")
        if self.said is None:
            object.__setattr__(self, "said", self.words.utterances)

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
        """What the robot says, all utterances joined with spaces."""
        return " ".join(u.text for u in self.said)


def _pick(candidates: list[Demonstration], rule: str, rng: np.random.Generator | None,
          previous: str | None) -> Demonstration:
    """One of ``candidates`` (sorted by id, not empty) by ``rule`` (module docstring)."""
    if rule == "typical":
        activity = np.array([movement_activity(d.joints, d.rate_hz) if len(d.joints) > 1 else 0.0 for d in candidates])
        distance = np.abs(activity - np.median(activity))
        return candidates[min(range(len(candidates)), key=lambda i: (distance[i], candidates[i].id))]
    fresh = [d for d in candidates if d.id != previous] or candidates
    return fresh[int(rng.integers(len(fresh)))]


def words_for_step(
    words: Demonstration, step: str, activity: Activity | None = None
) -> tuple[tuple[Utterance, ...], str]:
    """What the robot says at ``step`` with the words of ``words``, and how they are worded.

    Parameters
    ----------
    words
        A labeled demonstration whose words are to be said.
    step
        The step the robot is at.
    activity
        The activity of the steps; without it, words from another step cannot be
        restated and a neutral sentence is said.

    Returns
    -------
    utterances : tuple of Utterance
        At the words' own step, their utterances. Otherwise each utterance
        restated for ``step``: the first of its
        :func:`~assistlearn.activities.wording.restatements` with the same
        speech label under the speech rule (the repository's default lexicon
        for the activity), when every utterance has one; else one
        sentence of :data:`NEUTRAL_WORDS` for the words' speech label, from the
        first utterance's start to the last one's end. A restated or neutral
        utterance has no recorded audio.
    wording : str
        ``"as_demonstrated"``, ``"restated"`` or ``"neutral"``.
    """
    utterances = words.utterances
    if words.step == step or not utterances:
        return utterances, "as_demonstrated"
    if activity is not None and words.activity == activity.name:
        lexicon = DEFAULT_LEXICON.for_activity(activity)
        restated = [next((t for t in restatements(activity, u.text, words.step, step)
                          if label_utterance(t, lexicon) is label_utterance(u.text, lexicon)), None)
                    for u in utterances]  # fmt: skip
        if None not in restated and label_speech(restated, lexicon) is label_speech(utterances, lexicon):
            return tuple(replace(u, text=t, audio=None) for u, t in zip(utterances, restated)), "restated"
    label = words.speech_label or label_speech(utterances)
    neutral = NEUTRAL_WORDS[label]
    if activity is not None:
        neutral = [t for t in neutral if not foreign_mentions(activity, t, step)] or neutral
    start, end = min(u.start for u in utterances), max(u.end for u in utterances)
    return (Utterance(start, end, neutral[0]),), "neutral"


def choose_demonstration(
    repo: Repository,
    behavior: str,
    speech: SpeechLabel | str,
    movement: MovementLabel | str,
    *,
    step: str,
    activity: Activity | str | None = None,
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
        one activity), by :class:`~assistlearn.activities.Activity` or name;
        ``None`` for every activity's. Words from another step are restated
        for this one only when the Activity itself is given (it has the steps'
        actions and objects); otherwise they become a neutral sentence
        (:func:`words_for_step`).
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
        The words' and the gesture's demonstrations, the level used and what is said.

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
    steps = activity if isinstance(activity, Activity) else None
    name = activity.name if isinstance(activity, Activity) else activity
    said = None if previous is None else previous.words.id
    moved = None if previous is None else previous.gesture.id

    def candidates(**where) -> list[Demonstration]:
        # Each level loads only what it needs: a behavior's demonstrations are many, a step's few.
        found = repo.demonstrations(behavior=behavior, activity=name, usable=True, labeled=True, **where)
        return sorted(found, key=lambda d: d.id)

    def choice(words: Demonstration, gesture: Demonstration, source: str) -> Choice:
        return Choice(words, gesture, source, *words_for_step(words, step, steps))

    here = candidates(step=step)
    both = [d for d in here if d.speech_label is speech and d.movement_label is movement]
    if both:
        shown = _pick(both, rule, rng, said)
        return choice(shown, shown, "this_step")
    words = [d for d in here if d.speech_label is speech]
    if words:
        gestures = [d for d in here if d.movement_label is movement] or candidates(movement=movement)
        if gestures:
            return choice(_pick(words, rule, rng, said), _pick(gestures, rule, rng, moved), "composed")
    elsewhere = candidates(speech=speech, movement=movement)
    if elsewhere:
        shown = _pick(elsewhere, rule, rng, said)
        return choice(shown, shown, "other_step")
    have = sorted(f"{s.value}/{m.value}" for (b, s, m) in repo.labeled_behaviors(name) if b == behavior)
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
        Only this activity's demonstrations (``None``: every activity's); give
        the Activity, not its name, to have borrowed words restated (see
        :func:`choose_demonstration`).
    """

    repo: Repository
    rule: str = "typical"
    rng: np.random.Generator | None = None
    activity: Activity | str | None = None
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


def playable(shown: Choice | Demonstration, source: str | None = None) -> Choice:
    """``shown`` as a :class:`Choice` if the robot can play its gesture: a frame rate a skeleton tracker
    has (:func:`~assistlearn.demonstrations.record.validate_rate`; a repository may hold one stored
    before assistlearn checked it); else a :class:`DemonstrationError` naming ``source``, the gesture's
    id and ``rate_hz``."""
    choice = shown if isinstance(shown, Choice) else Choice.of(shown)
    gesture = choice.gesture

    def unplayable(message: str, field_name: str) -> DemonstrationError:
        return DemonstrationError(f"{message}; stored before assistlearn checked frame rates, the robot cannot "
                                  "play it", file=source, record=gesture.id, field=field_name)

    validate_rate(gesture.rate_hz, len(gesture.joints), unplayable)
    return choice


def display(robot: Robot, shown: Choice | Demonstration, *, tablet: bool = False, source: str | None = None) -> np.ndarray:
    """Have the robot imitate a choice (or one demonstration): its words, its gesture, then a smile.

    1. The face turns neutral (attentive, no judgment yet).
    2. The arms play the gesture's joint track at its rate (prepared by
       :func:`~assistlearn.robot.interface.prepare_trajectory`), and each
       utterance of :attr:`Choice.said` is said, in order of its start, at its
       start time in the words' demonstration, so words stay with the gesture they came with (where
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

    Raises
    ------
    DemonstrationError
        If the robot cannot play the gesture (:func:`playable`; ``source``, where it came from,
        e.g. the repository, is named).
    """
    choice = playable(shown, source)
    words, gesture = choice.words, choice.gesture
    scale = 1.0 if words is gesture else gesture.duration / words.duration
    utterances = sorted(choice.said, key=lambda u: u.start)
    robot.express(Expression.NEUTRAL)
    if tablet and utterances:
        robot.show(choice.text)
    sent = robot.play(gesture.joints, gesture.rate_hz, speech=[(u.start * scale, u.text) for u in utterances])
    robot.express(Expression.HAPPY)
    if tablet and utterances:
        robot.show("")
    return sent
