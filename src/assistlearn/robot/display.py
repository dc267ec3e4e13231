"""Showing a learned behavior: which demonstration to imitate, and how the robot displays it.

A labeled behavior ``(behavior, speech, movement)`` chosen by the learned
policies stands for every usable demonstration carrying those labels in the
repository. :func:`choose_demonstration` picks one of them by a rule:

- ``"typical"``: the one whose movement activity (Eqs 4-5,
  :func:`~assistlearn.labeling.movement_activity`) is closest to the median of
  the group, ties broken by the smaller id. Always the same one: a
  predictable robot for a user who finds change confusing.
- ``"varied"``: one uniformly at random with the given ``numpy.random.Generator``,
  never the one shown last time (``previous``) when there is another: the
  robot does not repeat itself word for word. :class:`DemonstrationChooser`
  remembers ``previous`` per labeled behavior.

:func:`display` then has the robot imitate it (paper, Fig. 6: Casper replays
the demonstrator's speech and gesture).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..demonstrations.record import Demonstration
from ..errors import RepositoryError
from ..labeling import movement_activity
from ..repository.store import Repository
from ..states import MovementLabel, SpeechLabel
from .interface import Robot
from .model import Expression

RULES = ("typical", "varied")


def choose_demonstration(
    repo: Repository,
    behavior: str,
    speech: SpeechLabel | str,
    movement: MovementLabel | str,
    *,
    rng: np.random.Generator | None = None,
    rule: str = "typical",
    previous: str | None = None,
    step: str | None = None,
) -> Demonstration:
    """The demonstration to imitate for a labeled behavior (module docstring).

    Parameters
    ----------
    repo
        The behavior repository; only usable demonstrations are considered.
    behavior, speech, movement
        The labeled behavior.
    rng
        The random source of ``"varied"`` (required for it, unused by ``"typical"``).
    rule
        ``"typical"`` or ``"varied"``.
    previous
        Id of the demonstration shown last time for this labeled behavior:
        ``"varied"`` leaves it out unless it is the only one.
    step
        The activity step the robot is at: demonstrations given at this step are
        preferred when there are any ("instruct next step" at the kettle names the
        kettle); otherwise any step's.

    Raises
    ------
    RepositoryError
        If no usable demonstration has these labels; the message names the
        labels this behavior does have.
    ValueError
        For an unknown rule or label, or ``"varied"`` without ``rng``.
    """
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r} (choose from {', '.join(RULES)})")
    if rule == "varied" and not isinstance(rng, np.random.Generator):
        raise ValueError(f"rule 'varied' needs a numpy.random.Generator as rng, got {rng!r}")
    speech, movement = SpeechLabel.parse(speech), MovementLabel.parse(movement)
    group = sorted(repo.demonstrations(behavior=behavior, speech=speech, movement=movement, usable=True),
                   key=lambda d: d.id)
    if not group:
        have = sorted(f"{s.value}/{m.value}" for (b, s, m) in repo.labeled_behaviors() if b == behavior)
        offer = f"; it has {', '.join(have)}" if have else "; it has no labeled usable demonstrations"
        raise RepositoryError(
            f"no usable demonstration of behavior {behavior!r} with speech {speech.value!r} and movement "
            f"{movement.value!r}{offer}", file=repo.location)
    group = [d for d in group if d.step == step] or group
    if rule == "typical":
        activity = np.array([movement_activity(d.joints) if len(d.joints) > 1 else 0.0 for d in group])
        distance = np.abs(activity - np.median(activity))
        return group[min(range(len(group)), key=lambda i: (distance[i], group[i].id))]
    candidates = [d for d in group if d.id != previous] or group
    return candidates[int(rng.integers(len(candidates)))]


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
    """

    repo: Repository
    rule: str = "typical"
    rng: np.random.Generator | None = None
    last: dict[tuple[str, SpeechLabel, MovementLabel], str] = field(default_factory=dict)
    """Labeled behavior -> id of the demonstration chosen last for it."""

    def choose(
        self, behavior: str, speech: SpeechLabel | str, movement: MovementLabel | str, step: str | None = None
    ) -> Demonstration:
        key = (behavior, SpeechLabel.parse(speech), MovementLabel.parse(movement))
        demo = choose_demonstration(
            self.repo, *key, rng=self.rng, rule=self.rule, previous=self.last.get(key), step=step
        )
        self.last[key] = demo.id
        return demo


def display(robot: Robot, demonstration: Demonstration, *, tablet: bool = False) -> np.ndarray:
    """Have the robot imitate a demonstration: its words, its gesture, then a smile.

    1. The face turns neutral (attentive, no judgment yet).
    2. The arms play the demonstration's joint track at its rate (prepared by
       :func:`~assistlearn.robot.interface.prepare_trajectory`), and each
       utterance is said, in order of its start, at its start time in the
       demonstration, so words stay with the gesture they came with (where the
       motion is slowed down for the speed limit, they move with the pose
       they came with). With ``tablet`` the words are also shown on the chest
       tablet.
    3. When the gesture and the words have started, the face turns happy
       (encouragement), and the tablet is cleared.

    Returns
    -------
    numpy.ndarray
        The arm trajectory sent (``Robot.play``'s result).
    """
    utterances = sorted(demonstration.utterances, key=lambda u: u.start)
    robot.express(Expression.NEUTRAL)
    if tablet and utterances:
        robot.show(demonstration.text)
    sent = robot.play(demonstration.joints, demonstration.rate_hz, speech=[(u.start, u.text) for u in utterances])
    robot.express(Expression.HAPPY)
    if tablet and utterances:
        robot.show("")
    return sent
