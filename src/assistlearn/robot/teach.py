"""The teaching loop of the paper's study: demonstrate, the robot replicates, accept or redo.

For each behavior the activity asks caregivers to demonstrate (Table 1 and
"remind"), the recorded sessions for it (the ingestion format, see
:mod:`assistlearn.ingest.session`) are offered one by one: the robot replays the
recording, and the caregiver accepts it, asks for the next recording of the same
behavior (redo), or skips the behavior. Accepted demonstrations are labeled and
imported into the repository in one transaction at the end; the summary names the
behaviors that still lack a demonstration and, per behavior, the steps at which
the repository has none (:func:`demonstration_gaps`): there the robot can only
show a demonstration given at another step, whose words may name another step's
objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .._text import listing, plural
from ..activities import Activity
from ..demonstrations.record import Demonstration
from ..errors import DemonstrationError
from ..ingest.recognize import Recognizer
from ..ingest.session import read_sessions
from ..labeling import import_labeled
from ..repository import Repository
from .display import display
from .interface import Robot

CHOICES = {"a": "accept", "r": "redo", "s": "skip"}


@dataclass
class TeachingResult:
    """What a teaching run accepted, and what is still missing."""

    accepted: list[Demonstration] = field(default_factory=list)
    rejected: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    """The activity's demonstrated behaviors ("3. Instruct the senior to fill the kettle.") with none accepted."""
    gaps: dict[str, list[str]] = field(default_factory=dict)
    """Behavior id -> the steps at which it was never demonstrated (:func:`demonstration_gaps`), after the import."""


def demonstration_gaps(activity: Activity, repo: Repository) -> dict[str, list[str]]:
    """Per behavior, the steps that may call for it at which the repository has no demonstration of it.

    The steps that may call for a behavior are those at which the activity's
    assistance rules make it appropriate in some functioning state, and those
    of the scenarios it is to be demonstrated in. A demonstration counts if it
    is of this activity, usable and labeled (what the robot can show).

    Returns
    -------
    dict
        Behavior id -> step ids in activity order, for the behaviors (in
        activity order) that have such steps.
    """
    wanted: dict[str, set[str]] = {b: set() for b in activity.behavior_ids}
    for k, step in enumerate(activity.steps):
        for b in set(activity.appropriate[k].tolist()):
            wanted[activity.behavior_ids[b]].add(step.id)
    for entry in activity.demonstrations:
        wanted[entry.behavior].update(entry.scenario.steps)
    shown = {(d.behavior, d.step) for d in repo.demonstrations(activity=activity.name, usable=True, labeled=True)}
    gaps = {b: [s for s in activity.step_ids if s in steps and (b, s) not in shown] for b, steps in wanted.items()}
    return {b: steps for b, steps in gaps.items() if steps}


def _replay(robot: Robot | Callable[[Demonstration], Robot], demo: Demonstration, tell: Callable[[str], None]) -> None:
    if isinstance(robot, Robot):
        display(robot, demo)
        return
    with robot(demo) as casper:
        display(casper, demo)
    if casper.output is not None:
        tell(f"   the replay is in {casper.output}")
    for note in casper.notes:  # a long recording's GIF shows some of its frames
        tell(f"   {note}")


def _ask_choice(ask: Callable[[str], str], tell: Callable[[str], None], prompt: str) -> str:
    while True:
        answer = ask(prompt).strip().lower()[:1]
        if answer in CHOICES:
            return CHOICES[answer]
        tell("please answer a (accept), r (redo with another recording) or s (skip)")


def teach(
    activity: Activity,
    sessions: str | Path,
    repo: Repository,
    robot: Robot | Callable[[Demonstration], Robot],
    *,
    recognizer: Recognizer | None = None,
    ask: Callable[[str], str] = input,
    tell: Callable[[str], None] = print,
) -> TeachingResult:
    """Walk through the activity's demonstrated behaviors with the recorded sessions in ``sessions``.

    ``robot`` replays every recording; or, given as a function of the recording that makes a
    new robot, each replay is on a robot of its own, closed (a GIF, a bag, WAV files written:
    :attr:`~.interface.Robot.output`) before the caregiver is asked to judge it.
    """
    recorded = read_sessions(sessions, activity, recognizer)  # every file is checked before the robot moves
    taught = repo.held(d.id for d in recorded)  # and every id, before the caregiver judges anything
    if taught and len(taught) == len(recorded):
        raise DemonstrationError(f"every recording is already in the repository ({listing(taught, 3)}): nothing to "
                                 "teach; a session folder of another name (or id) is a new recording", file=sessions)
    if taught:  # a caregiver back at the folder with recordings added: those judged before are not asked again
        tell(f"already in the repository, not replayed: {listing(taught, 3)}")
        recorded = [d for d in recorded if d.id not in taught]
    result = TeachingResult()
    try:
        _judge(activity, recorded, robot, ask, tell, result)
    except EOFError:  # no one is there to answer: what was accepted is kept
        tell(f"no more answers (end of input); {plural(len(result.accepted), 'accepted recording')} kept")
    if result.accepted:
        result.accepted, _ = import_labeled(repo, result.accepted, activity=activity, source=str(sessions))
    result.gaps = demonstration_gaps(activity, repo)
    return result


def _judge(activity: Activity, recorded: list[Demonstration], robot: Robot | Callable[[Demonstration], Robot],
           ask: Callable[[str], str], tell: Callable[[str], None], result: TeachingResult) -> None:
    """Replay each demonstrated behavior's recordings until the caregiver accepts one or skips (into ``result``)."""
    for entry in activity.demonstrations:
        title = f"{entry.number}. {entry.text}"
        offers = [d for d in recorded if d.number == entry.number]
        if not offers:
            result.missing.append(title)
            continue
        tell(f"-- {title} ({len(offers)} recording{'s' if len(offers) > 1 else ''})")
        taken = None
        for demo in offers:
            tell(f"   replaying {demo.id} by {demo.demonstrator}: {demo.text or '(no speech)'}")
            _replay(robot, demo, tell)
            choice = _ask_choice(ask, tell, "   accept, redo or skip? [a/r/s] ")
            if choice == "accept":
                taken = demo
                break
            result.rejected.append(demo.id)
            if choice == "skip":
                break
        if taken is None:
            result.missing.append(title)
        else:
            result.accepted.append(taken)
