"""Who answers the robot in an assistance session: where each turn's new state comes from.

The simulated user (:class:`SimulatedUser`, the user cognitive model as a Gymnasium
environment, :class:`~assistlearn.users.AssistanceEnv`) or a person who types the state
(:class:`TypedUser`; the web app's live session clicks it). :func:`~.assist.run_session`
takes either as a :class:`User`.
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from ..activities import Activity
from ..states import ActivityState, FunctioningState
from ..users import AssistanceEnv, PhaseInForce, UserModel, phase_at, phase_in_force
from ..users.optimum import OptimalSolution, solve


class User(Protocol):
    """Where the user's next state comes from."""

    def reset(self, episode: int = 0) -> int:
        """The start state of the user's ``episode``-th episode (0-based, over all sessions)."""

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        """``(next state, reward, activity finished)``."""

    def phase(self, episode: int) -> PhaseInForce | None:
        """The drift phase whose model answers in the user's ``episode``; ``None`` without drift."""

    def optimum(self, episode: int, available: np.ndarray) -> OptimalSolution | None:
        """The best help in the user's ``episode`` with only the ``available`` labeled behaviors
        (:func:`~assistlearn.users.optimum.solve`, whose :class:`~assistlearn.errors.UnfinishableError`
        says why it may never finish); ``None``: nobody knows (a person is no model)."""


class SimulatedUser:
    """The user cognitive model as the user (an :class:`AssistanceEnv`)."""

    def __init__(self, activity: Activity, profile, seed: int | None) -> None:
        self.activity, self.profile = activity, profile
        self.env = AssistanceEnv(activity, profile)
        self.seed = seed

    def reset(self, episode: int = 0) -> int:
        # A drifting user is in the phase of this episode of theirs.
        self.env = AssistanceEnv(self.activity, self.profile, episode_offset=episode)
        state, _ = self.env.reset(seed=self.seed)
        return state

    def phase(self, episode: int) -> PhaseInForce | None:
        return phase_in_force(self.profile, episode)

    def optimum(self, episode: int, available: np.ndarray) -> OptimalSolution:
        model = self.env.phases[phase_at(self.env.phases, episode)].model
        return solve(model, mask=np.broadcast_to(available, (self.activity.n_states, self.activity.n_actions)))

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        self.env.state = state
        nxt, reward, terminated, _, _ = self.env.step(action)
        return nxt, reward, terminated


class SessionEnded(Exception):
    """The person at the keyboard ended the session (``q``, ``quit``, or the end of input, Ctrl-D)
    before answering this turn: the session stops there, its completed turns kept."""


QUIT_WORDS = ("q", "quit", "exit")
HELP_WORDS = ("?", "help")


class TypedUser:
    """A person at the keyboard types the user's new functioning and activity state.

    ``ask(prompt) -> str`` reads a line (``input`` by default). ``?`` or an entry not
    understood lists the valid states and asks again; ``q``, ``quit`` or the end of input
    (Ctrl-D: ``ask`` raises ``EOFError``) ends the session (:class:`SessionEnded`). The step
    advances as the activity says: when the user is focused and completed the step.
    """

    PROMPT = "user state (e.g. 'focused completed'; ? lists them, q ends): "

    def __init__(self, activity: Activity, ask: Callable[[str], str] = input, tell: Callable[[str], None] = print) -> None:
        self.activity = activity
        self.ask = ask
        self.tell = tell
        self.reward = UserModel.reward_table(activity.n_steps)

    @staticmethod
    def valid_states() -> str:
        """The names a person may type, and how to end the session."""
        return (f"functioning: {', '.join(f.value for f in FunctioningState)}; "
                f"activity: {', '.join(a.value for a in ActivityState)}; q or quit (or Ctrl-D) ends the session")

    def phase(self, episode: int) -> PhaseInForce | None:
        return None  # a person's answers follow no profile's model

    def optimum(self, episode: int, available: np.ndarray) -> OptimalSolution | None:
        return None  # a person is no model: their session runs however the repository stands

    def reset(self, episode: int = 0) -> int:
        self.tell("after each behavior of the robot, type the user's state: " + self.valid_states())
        return self.activity.encode(*self.activity.start)

    def _read(self) -> tuple[FunctioningState, ActivityState]:
        while True:
            try:
                text = self.ask(self.PROMPT).strip().lower()
            except EOFError:
                raise SessionEnded("end of input") from None
            if text in QUIT_WORDS:
                raise SessionEnded(text)
            if text in HELP_WORDS:
                self.tell(self.valid_states())
                continue
            parts = text.replace(",", " ").replace("/", " ").split()  # also as the robot shows a state: focused/completed
            if len(parts) != 2:
                self.tell("not understood: type two names, a functioning state and an activity state; " + self.valid_states())
                continue
            try:
                return FunctioningState.parse(parts[0]), ActivityState.parse(parts[1])
            except ValueError as exc:  # names the choices
                self.tell(f"not understood: {exc}")

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        k, _, _ = self.activity.decode(state)
        f, ac = self._read()
        success = f is FunctioningState.FOCUSED and ac is ActivityState.COMPLETED
        done = success and k == self.activity.terminal_step
        k2 = k + 1 if success and not done else k
        return self.activity.encode(k2, f, ac), float(self.reward[k, f.index, ac.index]), done
