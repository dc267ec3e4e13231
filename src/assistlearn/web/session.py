"""A live assistance session driven by a caregiver's clicks: ``assist``'s own loop in a background thread.

:class:`LiveSession` runs :func:`~assistlearn.robot.assist.run_session`, the loop of
``assist`` itself, so the policy is chosen, updated and saved after every completed
turn exactly as there (a closed browser tab, or a stopped server, loses no completed
turn: the policy in the repository is as after the last one). The caregiver's
clicks come in through a queue:

1. Each turn the loop's choice (:class:`~assistlearn.robot.display.Choice`) is shown on
   the page before the robot shows it: the robot's commands are held
   (:class:`HeldRobot`) until the caregiver lets it show them, or vetoes them.
2. Shown: the caregiver clicks the resident's observed state, which goes to
   :class:`~assistlearn.robot.responders.TypedUser` as if typed (the same step rule).
3. Vetoed: the robot shows nothing, the resident stays as they were, and the learner
   takes the turn as a failed try there: the reward of an undesirable state
   (:data:`VETO_REWARD`). The turn is logged with ``"vetoed": true``.

Several caregivers may have the page open. Each click says which turn it answers; the first
click to answer a turn's question (show or veto, then the state) decides it, and is kept as
an :class:`Answer` with who clicked. Any other click is refused with :class:`ClickRefused`,
which names the answer that decided, and who gave it: one while that answer is being
handled, one for a turn or a question the session has moved on from. Nothing is done with
it (it used to wait in the queue, to be dropped there without a word, or, for a turn that
had moved on, to answer the next turn's question, which its caregiver never saw).
"""

from __future__ import annotations

import queue
import secrets
import threading
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

from ..activities import Activity
from ..errors import UsageError
from ..robot.assist import run_session
from ..robot.responders import TypedUser
from ..robot.workspace import Workspace
from ..robot.display import Choice
from ..states import ActivityState, FunctioningState
from ..users import UserModel

VETO_REWARD = float(UserModel.reward_table(1).min())
"""What a vetoed turn teaches the learner: the reward of entering an undesirable state (Table 5)."""
IDLE_HOURS = 4
"""A session nobody clicks in for this long is stopped (its completed turns are kept)."""
WHY = {
    "this_step": "a demonstration of this behavior at this step, with both labels",
    "composed": "the words of a demonstration at this step with this speech label, and the gesture of one "
                "with this movement label",
    "other_step": "a demonstration with both labels given at another step (no demonstration at this one)",
}
"""Why the demonstration was chosen, for each level of :func:`~assistlearn.robot.display.choose_demonstration`."""


@dataclass(frozen=True)
class Proposal:
    """What the robot would show this turn, and why, as the caregiver sees it before it is shown."""

    turn: int
    state: dict[str, str]
    """The resident's state: ``Activity.state_names``."""
    behavior: str
    speech: str
    movement: str
    words: str
    source: str
    """The level of the choice (``this_step``, ``composed``, ``other_step``)."""
    why: str
    demonstrations: tuple[str, ...]
    """The ids of the demonstrations whose words and gesture are shown."""

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "demonstrations": list(self.demonstrations)}


QUESTIONS = {"show": "proposed", "veto": "proposed", "state": "shown"}
"""Each answer's click, and the phase whose question it answers."""
PHASES = {"starting": "starting", "proposed": "waiting for Show it or Veto",
          "shown": "waiting for the resident's state", "finished": "ended", "failed": "stopped by an error"}
"""What the session is doing in each phase, for a caregiver whose click it refused."""


@dataclass(frozen=True)
class Answer:
    """A caregiver's click that answered one question of a turn (:data:`QUESTIONS`)."""

    who: str
    """The account that clicked."""
    kind: str
    """``show``, ``veto`` or ``state``."""
    value: str = ""
    """The resident's state, for ``state``: a functioning state and an activity state."""

    def __str__(self) -> str:
        return {"show": "Show it", "veto": "Veto"}.get(self.kind) or f"the state {self.value}"


class ClickRefused(UsageError):
    """A click the session does not take: another caregiver's answered that question of the turn
    already (and may still be being handled), or the session has moved on from it. Nothing is done
    with it; the page shows the session as it is now and this message."""


class SessionStopped(Exception):
    """The caregiver stopped the session (or nobody clicked for :data:`IDLE_HOURS`)."""


class HeldRobot:
    """Takes the robot commands of :func:`~assistlearn.robot.display.display` and holds them
    until :meth:`release` sends them to the real robot (or :meth:`drop` forgets them)."""

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        self._held: list[Callable[[], Any]] = []

    def express(self, expression) -> None:
        self._held.append(lambda: self.robot.express(expression))

    def show(self, text: str) -> None:
        self._held.append(lambda: self.robot.show(text))

    def say(self, text: str) -> None:
        self._held.append(lambda: self.robot.say(text))

    def play(self, joints, rate_hz: float, *, speech=()):
        self._held.append(lambda: self.robot.play(joints, rate_hz, speech=speech))
        return joints

    def release(self) -> None:
        held, self._held = self._held, []
        for command in held:
            command()

    def drop(self) -> None:
        self._held = []


@dataclass
class LiveSession:
    """One resident's session in the browser (see the module docstring)."""

    resident: str
    account: str
    activity: Activity
    robot: str
    log: Path
    id: str = field(default_factory=lambda: secrets.token_urlsafe(12))
    started: datetime = field(default_factory=lambda: datetime.now(timezone.utc))
    phase: str = "starting"
    """``starting``, ``proposed`` (show or veto?), ``shown`` (which state?), ``finished`` or ``failed``."""
    proposal: Proposal | None = None
    choice: Choice | None = None
    turns: list[dict] = field(default_factory=list)
    error: str | None = None
    record: dict | None = None
    on_turn: Callable[[dict], None] | None = None
    """Told each completed turn after the loop has saved the policy (the audit entry)."""
    answers: dict[tuple[str, int], Answer] = field(default_factory=dict)
    """The click that answered each question, by what the session waited for then (:meth:`_waiting_for`)."""
    _clicks: queue.Queue = field(default_factory=queue.Queue)
    _changed: threading.Condition = field(default_factory=threading.Condition)
    _vetoed: bool = False

    @classmethod
    def ended(cls, log: Path, record: dict, activity: Activity) -> LiveSession:
        """A session that has ended, as the log ``run_session`` wrote at its end tells it (completed,
        or stopped before: by the caregiver, or an error); a server holds only running sessions."""
        turns = [t for t in record["turns"] if isinstance(t, dict)]
        return cls(record["user"], "", activity, str(record.get("robot") or ""), log, id=log.stem,
                   phase="finished", turns=turns, record=record)

    # -- the loop's side (its thread) ---------------------------------------------------------
    def run(self, workspace: Workspace, robot: Any, *, seed: int, max_turns: int) -> None:
        """Run the session to its end (the thread's target); every outcome is a phase."""
        held = HeldRobot(robot)
        user = _ClickedUser(self, held)
        try:
            with robot:
                self.record = run_session(workspace, self.resident, user, held, seed=seed, max_turns=max_turns,
                                          log=self.log, on_turn=self._turned, on_choice=self._proposed,
                                          on_response=self._mark)
            self._set("finished")
        except SessionStopped:
            self._set("finished")
        except Exception as exc:  # shown on the page; the turns done are saved already
            self.error = str(exc)
            self._set("failed")

    def _proposed(self, choice: Choice) -> None:
        self.choice = choice
        state = self.turns[-1]["response"] if self.turns else self.activity.state_names(
            self.activity.encode(*self.activity.start))
        self.proposal = Proposal(len(self.turns) + 1, state, choice.words.behavior, choice.words.speech_label.value,
                                 choice.gesture.movement_label.value, choice.text, choice.source, WHY[choice.source],
                                 choice.ids)
        self._set("proposed")

    def _mark(self, turn: dict) -> None:
        if self._vetoed:
            turn["vetoed"] = True  # in the log's record of this turn

    def _turned(self, turn: dict) -> None:
        with self._changed:
            self.turns.append(turn)
            self._changed.notify_all()
        if self.on_turn is not None:
            self.on_turn(turn)

    def _set(self, phase: str) -> None:
        with self._changed:
            self.phase = phase
            self._changed.notify_all()

    def next_click(self) -> tuple[str, str]:
        try:
            click = self._clicks.get(timeout=IDLE_HOURS * 3600)
        except queue.Empty:
            raise SessionStopped() from None
        if click[0] == "stop":
            raise SessionStopped()
        return click

    # -- the pages' side -------------------------------------------------------------------------
    def click(self, kind: str, value: str = "", *, who: str = "", turn: int | None = None, wait: float = 30.0) -> None:
        """Pass the caregiver ``who``'s click to the loop and wait (up to ``wait`` s) until it has acted
        on it. ``turn`` is the turn the caregiver's page showed (``None``: the session's turn now).

        Raises
        ------
        ClickRefused
            For an answer to a question another click has answered (it may still be being handled),
            or one the session is not asking (the turn or the phase has moved on).
        ValueError
            For an unknown click or state.
        """
        if kind not in (*QUESTIONS, "stop"):
            raise ValueError(f"unknown click {kind!r} (show, veto, state or stop)")
        if kind == "state":
            parts = value.split()
            if len(parts) != 2:
                raise ValueError("a state is a functioning state and an activity state")
            FunctioningState.parse(parts[0]), ActivityState.parse(parts[1])
        with self._changed:  # the loop changes the phase under this lock: a check here holds until the put
            before = self._waiting_for()
            if kind == "stop":
                if self.phase in ("finished", "failed"):
                    return
            else:
                asked, answer = (QUESTIONS[kind], before[1] if turn is None else turn), Answer(who, kind, value)
                if asked != before or asked in self.answers:
                    raise self._refused(answer, asked)
                self.answers[asked] = answer
            self._clicks.put((kind, value))
            self._changed.wait_for(lambda: self._waiting_for() != before, timeout=wait)

    def _refused(self, click: Answer, asked: tuple[str, int]) -> ClickRefused:
        """Why ``click``, an answer to the question ``asked``, is not taken (called holding the lock)."""
        phase, turn = self._waiting_for()
        now = f"the session is at turn {turn}, {PHASES[phase]}"
        answer, yours = self.answers.get(asked), f"your click ({click}) was not used"
        if answer is None:
            return ClickRefused(f"{yours}: the session is not asking it of turn {asked[1]} ({now})")
        by = f"turn {asked[1]} was answered already by {answer.who or 'another caregiver'} ({answer})"
        if asked == (phase, turn):
            return ClickRefused(f"{by}, which is being handled: {yours}")
        return ClickRefused(f"{by}: {yours}; {now}")

    def _waiting_for(self) -> tuple[str, int]:
        """What the session waits for now: its phase, and the turn it is at."""
        return self.phase, 0 if self.proposal is None else self.proposal.turn

    def wait_started(self, timeout: float = 120.0) -> None:
        with self._changed:
            self._changed.wait_for(lambda: self.phase != "starting", timeout=timeout)


class _ClickedUser(TypedUser):
    """:class:`TypedUser` whose lines are the caregiver's clicks; a veto is answered before it asks."""

    def __init__(self, live: LiveSession, held: HeldRobot) -> None:
        super().__init__(live.activity, ask=self._ask, tell=lambda text: None)
        self.live, self.held = live, held

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        kind, _ = self.live.next_click()
        while kind not in ("show", "veto"):
            kind, _ = self.live.next_click()
        self.live._vetoed = kind == "veto"
        if self.live._vetoed:
            self.held.drop()
            return state, VETO_REWARD, False
        self.held.release()
        self.live._set("shown")
        return super().respond(state, action)

    def _ask(self, prompt: str) -> str:
        kind, value = self.live.next_click()
        while kind != "state":
            kind, value = self.live.next_click()
        return value
