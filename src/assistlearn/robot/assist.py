"""The closed assistance loop: state -> CART + personalized policy -> robot -> user's new state.

One session is one run of the activity. Each turn the current state goes to the
user's policy (Q-learning with UCB over the labeled variants that the CART
proposes, :mod:`assistlearn.agents`), the chosen labeled behavior is displayed by
imitating demonstrations that carry those labels and fit the step
(:func:`~assistlearn.robot.display.choose_demonstration`), and the next state
comes from the simulated user or from a person who types it (:mod:`.responders`). The policy keeps learning; it is
written to the repository after every completed turn, in one transaction with the
turn's own row (:func:`~assistlearn.repository.turns.record_turn`), so an interrupted session leaves
it as it was after the last completed turn, and the next session resumes
exactly there.

The working folder, its repository (with the users' policies) and its CARTs are
:class:`~.workspace.Workspace`'s.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..agents.base import TabularAgent
from ..agents.stored import agent_bytes, agent_from_bytes
from ..agents.candidates import available_actions
from ..errors import RepositoryError, UnfinishableError
from ..repository.turns import Turn, record_turn
from ..users.optimum import OptimalSolution, said_turns, turns_fit
from .display import Choice, DemonstrationChooser, display
from .interface import Robot
from .responders import SessionEnded, User
from .session_log import SessionLog
from .workspace import Workspace


END_FIELDS = ("interrupted", "completed", "n_turns", "total_reward", "notes", "policy", "ended", "unsaved_turn")
"""The session record's fields known only at its end: its log's last line."""


SESSION_SPREAD = 2
"""Standard deviations of the best help's turns above their mean that a session's limit should leave
(:class:`BeyondMaxTurns`): on tea-making at compliances 1 to 0.05 the best help takes more turns than
that in 3.5 to 6 % of its episodes, more than its mean in 37 to 47 %."""


@dataclass(frozen=True)
class BeyondMaxTurns:
    """Even the best help may take a simulated user more turns than the session's limit
    (``--max-turns``, :data:`SESSION_SPREAD`): said before the first turn, and the session runs."""

    user: str
    activity: str
    best: OptimalSolution
    max_turns: int

    @property
    def message(self) -> str:
        mean, _ = self.best.turns
        turns = f"even with the best help {self.user} takes {said_turns(self.best.turns)} to finish {self.activity!r}"
        if mean > self.max_turns:
            return f"{turns}, more than --max-turns {self.max_turns:,}: the session will likely stop before its end"
        return f"{turns}: --max-turns {self.max_turns:,} may stop the session before its end"

    def to_dict(self) -> dict:  # as the session's start record has it (None for turns beyond a float)
        mean, std = (None if math.isinf(x) else x for x in self.best.turns)
        return {"mean": mean, "std": std, "max_turns": self.max_turns, "message": self.message}


class SessionInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a session: ``record`` is its record as its log's end line has it
    (``"interrupted": true``, the completed turns, where the policy is), for the caller to say
    what was kept. A :class:`KeyboardInterrupt`, so that what stops on Ctrl-C still stops."""

    def __init__(self, record: dict) -> None:
        super().__init__("interrupted")
        self.record = record


@contextlib.contextmanager
def _held_interrupt():
    """From the call of the ``hold()`` it gives, Ctrl-C held back until the block is done, then raised:
    a turn stored in the repository is also in the log and shown before the session stops (otherwise
    a SIGINT just after the commit left the log, and what the caregiver is told, one turn short).
    Before it (the turn's transaction waiting for the database's lock, nothing of it stored) Ctrl-C
    acts at once. Only where Python's own handler is the main thread's (a server's session thread
    never gets the signal)."""
    caught: list[int] = []
    held = False

    def hold() -> None:
        nonlocal held
        if not held and threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
            held = True

    try:
        yield hold
    finally:
        if held:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt


class _Learner:
    """The session's agent, learning each turn on the user's policy as it is stored now.

    :func:`~assistlearn.repository.turns.record_turn` hands :meth:`turn` the stored
    bytes under the policy's lock. If they are what this session wrote last, its own
    agent is the stored policy and learns in place; otherwise (another robot of the user
    learned since, or a try of this turn failed half-way) the stored bytes are loaded.
    """

    def __init__(self, agent: TabularAgent, file: str, record: str) -> None:
        self.agent, self.file, self.record = agent, file, record
        self.written: bytes | None = None
        self._pending: tuple[TabularAgent, bytes] | None = None

    def turn(self, npz: bytes | None, state: int, action: int, reward: float, next_state: int, done: bool) -> bytes:
        """The policy's bytes after learning the turn on ``npz`` (the stored bytes, ``None``: none yet)."""
        if npz is not None and npz == self.written:
            current, self.written = self.agent, None  # in place; so a retry after a failure loads the stored bytes
        else:  # a copy: of the stored policy, or of this new one (which stays as it was for a retry)
            current = agent_from_bytes(agent_bytes(self.agent) if npz is None else npz, file=self.file,
                                       record=self.record)
            if npz is not None:
                current.widen(state)  # as this robot's act widened its own copy
        current.update(state, action, reward, next_state, done)
        current.episodes += int(done)
        self._pending = (current, agent_bytes(current))
        return self._pending[1]

    def stored(self) -> None:
        """The last :meth:`turn`'s policy is stored: it is the session's agent now."""
        self.agent, self.written = self._pending


def run_session(
    workspace: Workspace,
    user_name: str,
    user: User,
    robot: Robot,
    *,
    seed: int = 0,
    max_turns: int = 500,
    log: Path | None = None,
    on_turn: Callable[[dict], None] | None = None,
    on_choice: Callable[[Choice], None] | None = None,
    on_response: Callable[[dict], None] | None = None,
    on_start: Callable[[dict], None] | None = None,
) -> dict:
    """Run one session; returns the session record with every turn, and writes it to ``log`` as it goes.

    The log (:mod:`~assistlearn.robot.session_log`) gets each completed turn as soon as the
    repository has it, so a killed process leaves in the log the turns it left in the
    repository. ``on_start`` is told the session's start record (its log's first line: the
    counters ``episodes_before`` and ``user_episode``, and ``phase`` for a drifting user,
    docs/sessions.md) before the first turn; ``on_choice`` is told each turn's choice before the robot shows it (the web
    app's live session shows it to the caregiver, who may veto it); ``on_response`` each turn's
    record before it is stored, to mark it (the web app's ``"vetoed"``); ``on_turn`` each turn
    once stored. An interrupted session (Ctrl-C, or any error) ends its log with
    ``"interrupted": true`` before the exception goes on; Ctrl-C once the session has started
    raises :class:`SessionInterrupted` with the session's record. A Ctrl-C while a turn is being
    stored is held back until the turn is in the repository, in the log and told ``on_turn``.
    A ``workspace`` its caller prepared (:meth:`~.workspace.Workspace.prepare`) serves the session
    and stays open; one that was not is prepared for the session and closed at its end.
    """
    with workspace.session_lock(user_name):
        return _run_session(workspace, user_name, user, robot, seed=seed, max_turns=max_turns, log=log, on_turn=on_turn,
                            on_choice=on_choice, on_response=on_response, on_start=on_start)


def _run_session(workspace: Workspace, user_name: str, user: User, robot: Robot, *, seed: int, max_turns: int,
                 log: Path | None, on_turn: Callable[[dict], None] | None,
                 on_choice: Callable[[Choice], None] | None, on_response: Callable[[dict], None] | None,
                 on_start: Callable[[dict], None] | None) -> dict:
    opened = not workspace.prepared  # a workspace its caller prepared stays open for its next session
    repo, cart = workspace.prepare(seed)
    activity = workspace.activity
    record, written = None, None
    try:
        agent, info = workspace.agent(user_name, repo, cart, seed)
        turns_before, sessions = (0, 0) if info is None else (info.turns, info.sessions)
        chooser = DemonstrationChooser(repo, rule="varied", rng=np.random.default_rng(seed), activity=activity)
        # One session is one episode of the user's: the sessions before it number it.
        state = user.reset(sessions)
        turns, total, done = [], 0.0, False
        learner = _Learner(agent, repo.location, f"{user_name}/{activity.name}")
        session = uuid.uuid4().hex
        record = {"user": user_name, "activity": activity.name, "session": session, "robot": workspace.robot_id,
                  "seed": seed, "episodes_before": agent.episodes, "user_episode": sessions}
        if (phase := user.phase(sessions)) is not None:  # a drifting simulated user: the phase answering now
            record["phase"] = phase.to_dict()
        available = available_actions(activity, repo.labeled_behaviors(activity=activity.name))
        try:  # what the best help can do for a simulated user: told, but the session runs
            best = user.optimum(sessions, available)
        except UnfinishableError as why:
            record["unfinishable"] = why.to_dict()
        else:
            if best is not None and not turns_fit(best.turns, max_turns, SESSION_SPREAD):
                record["beyond_max_turns"] = BeyondMaxTurns(user_name, activity.name, best, max_turns).to_dict()
        if log is not None:
            written = SessionLog(log)
            written.write("start", record)
        if on_start is not None:
            on_start(dict(record))
        record["turns"] = turns
        while not done and len(turns) < max_turns:
            action = agent.act(state)
            labeled = activity.action_names(action)
            step = activity.step_ids[activity.decode(state)[0]]
            choice = chooser.choose(labeled["behavior"], labeled["speech"], labeled["movement"], step=step)
            if on_choice is not None:
                on_choice(choice)
            display(robot, choice, source=repo.location)
            try:
                nxt, reward, done = user.respond(state, action)
            except SessionEnded as end:
                record["ended"] = str(end)  # by the person at the keyboard, before answering this turn
                break
            turn = {
                "turn": len(turns) + 1, "state": activity.state_names(state), "behavior": labeled,
                "source": choice.source, "words": choice.words.id, "gesture": choice.gesture.id,
                "wording": choice.wording, "utterance": choice.text, "response": activity.state_names(nxt), "reward": reward,
            }
            if on_response is not None:
                on_response(turn)
            # After every completed turn, in one transaction: an interruption keeps the last one.
            with _held_interrupt() as hold:  # stored, logged, counted and shown, or none of them

                def learned(npz: bytes | None) -> bytes:  # in the transaction, which holds the lock now
                    hold()
                    return learner.turn(npz, state, action, reward, nxt, done)

                try:
                    stored = record_turn(repo, user_name, activity.name, Turn(session, len(turns) + 1, state, action,
                                                                              reward, nxt, done, workspace.robot_id),
                                         learned)
                except (RepositoryError, KeyboardInterrupt):
                    record["unsaved_turn"] = turn  # completed, but the database did not take it (the log keeps it)
                    raise
                if written is not None:  # at once: a kill after the repository's commit finds the turn here too
                    written.write("turn", turn)
                learner.stored()
                agent = learner.agent
                turns.append(turn)
                total += reward
                sessions = stored.sessions
                if on_turn is not None:
                    on_turn(turn)
            state = nxt
    except KeyboardInterrupt:
        if record is None:
            raise
        record["interrupted"] = True
        raise SessionInterrupted(record) from None  # the record is complete once ``finally`` below has run
    except BaseException:
        if record is not None:
            record["interrupted"] = True
        raise
    finally:
        if opened:
            workspace.close()
        if record is not None:
            record.setdefault("interrupted", False)
            record.update({"completed": done, "n_turns": len(turns), "total_reward": total, "notes": list(workspace.notes),
                           "policy": {"repository": repo.location, "turns": stored.turns if turns else turns_before,
                                      "sessions": sessions}})
            if written is not None:
                with written:
                    written.write("end", {k: v for k, v in record.items() if k in END_FIELDS})
    return record


def stuck_at_the_end(record: dict) -> str | None:
    """Why a session that stopped at its turn limit did not finish, when its start said the user may get
    stuck (``record["unfinishable"]``) and its last turn left them there (at that step); else ``None``."""
    why = record.get("unfinishable")
    if why is None or record.get("completed") or record.get("interrupted") or "ended" in record or not record["turns"]:
        return None
    if "step" in why and record["turns"][-1]["response"]["step"] != why["step"]:
        return None
    return why["message"]
