"""The closed assistance loop: state -> CART + personalized policy -> robot -> user's new state.

One session is one run of the activity. Each turn the current state goes to the
user's policy (Q-learning with UCB over the labeled variants that the CART
proposes, :mod:`assistlearn.agents`), the chosen labeled behavior is displayed by
imitating demonstrations that carry those labels and fit the step
(:func:`~assistlearn.robot.display.choose_demonstration`), and the next state
comes from the simulated user (:class:`~assistlearn.users.AssistanceEnv`) or from
a person who types it (:class:`TypedUser`). The policy keeps learning; it is
written to the repository after every completed turn, in one transaction
(:func:`~assistlearn.agents.stored.save_agent`), so an interrupted session leaves
it as it was after the last completed turn, and the next session resumes
exactly there.

The working folder holds ``behaviors.db`` (the behavior repository, with the
users' policies) and ``cart.skops``; on first use, when it has none, the default
repository is built from the simulated study and the CART trained on it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from .._files import exclusive_lock, file_stem, private_folder, write_json
from ..activities import Activity
from ..agents.candidates import CandidateSpec, available_actions
from ..agents.base import TabularAgent
from ..agents.learners import DEFAULT_LEARNER, LearnerConfig, learner_config, learner_name, make_agent
from ..agents.stored import load_stored_agent, save_agent
from ..lfd import CARTPolicy, state_features
from ..lfd.proposer import CARTProposer
from ..repository import PolicyInfo, Repository
from ..states import ActivityState, FunctioningState
from ..users import AssistanceEnv, UserModel
from .display import Choice, DemonstrationChooser, display
from .interface import Robot


class User(Protocol):
    """Where the user's next state comes from."""

    def reset(self, episode: int = 0) -> int:
        """The start state of the user's ``episode``-th episode (0-based, over all sessions)."""

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        """``(next state, reward, activity finished)``."""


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

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        self.env.state = state
        nxt, reward, terminated, _, _ = self.env.step(action)
        return nxt, reward, terminated


class TypedUser:
    """A person at the keyboard types the user's new functioning and activity state.

    ``ask(prompt) -> str`` reads a line (``input`` by default). An unknown name
    gets a clear message and the question again. The step advances as the
    activity says: when the user is focused and completed the step.
    """

    def __init__(self, activity: Activity, ask: Callable[[str], str] = input, tell: Callable[[str], None] = print) -> None:
        self.activity = activity
        self.ask = ask
        self.tell = tell
        self.reward = UserModel.reward_table(activity.n_steps)

    def reset(self, episode: int = 0) -> int:
        return self.activity.encode(*self.activity.start)

    def _read(self) -> tuple[FunctioningState, ActivityState]:
        while True:
            text = self.ask("user state (functioning activity, e.g. 'focused completed'): ").strip().lower()
            parts = text.replace(",", " ").split()
            try:
                if len(parts) != 2:
                    raise ValueError("type two names: a functioning state and an activity state")
                return FunctioningState.parse(parts[0]), ActivityState.parse(parts[1])
            except ValueError as exc:
                self.tell(f"not understood: {exc}")

    def respond(self, state: int, action: int) -> tuple[int, float, bool]:
        k, _, _ = self.activity.decode(state)
        f, ac = self._read()
        success = f is FunctioningState.FOCUSED and ac is ActivityState.COMPLETED
        done = success and k == self.activity.terminal_step
        k2 = k + 1 if success and not done else k
        return self.activity.encode(k2, f, ac), float(self.reward[k, f.index, ac.index]), done


@dataclass
class Workspace:
    """The assistance folder: the repository (with the users' policies) and the tree."""

    folder: Path
    activity: Activity
    learner: LearnerConfig = field(default_factory=lambda: learner_config(DEFAULT_LEARNER))
    """The learner of a user's new policy (a stored policy keeps its own): the pooled learner by
    default, which meets far fewer undesirable user states than the paper's (docs/personalization.md)."""
    notes: list[str] = field(default_factory=list)

    @property
    def repository(self) -> Path:
        return self.folder / "behaviors.db"

    def prepare(self, seed: int = 0) -> tuple[Repository, CARTPolicy]:
        """Open the repository and the CART, building both on first use (and saying so)."""
        private_folder(self.folder)  # the repository, residents' policies and session logs
        # One process at a time builds (the others wait, then find it built): a repository
        # replaced under a session that has it open would lose that session's turns.
        with exclusive_lock(self.folder / ".locks" / "prepare.lock", "the working folder is being prepared", wait=True):
            for stale in self.folder.glob("behaviors.db.building*"):  # from a killed first run
                stale.unlink(missing_ok=True)
            if not self.repository.exists():
                self._build_repository(seed)
            return self._open(seed)

    def _build_repository(self, seed: int) -> None:
        from ..demonstrations.study import StudyConfig, simulate_study
        from ..labeling import import_labeled

        demos = simulate_study(self.activity, StudyConfig(seed=seed))
        building = self.folder / f"behaviors.db.building-{os.getpid()}"
        try:
            with Repository(building) as repo:
                import_labeled(repo, demos, activity=self.activity, source="simulated study")
            os.replace(building, self.repository)
        finally:
            building.unlink(missing_ok=True)
        self.notes.append(f"built the default behavior repository from the simulated study: {self.repository}")

    def _open(self, seed: int) -> tuple[Repository, CARTPolicy]:
        repo = Repository(self.repository, create=False)
        cart_path = self.folder / "cart.skops"
        if cart_path.exists():
            cart = CARTPolicy.load(cart_path)
        else:
            X, y = state_features(self.activity, repo.demonstrations(activity=self.activity.name, usable=True))
            cart = CARTPolicy.for_activity(self.activity, random_state=seed).fit(X, y)
            cart.save(cart_path)
            repo.add_model("cart", "cart", str(cart_path))
            self.notes.append(f"trained the CART on the repository: {cart_path}")
        return repo, cart

    def session_lock(self, user: str):
        """The lock of ``user``'s sessions of this activity, held for a whole session: a second
        session at the same time is refused (:class:`~assistlearn.errors.InUseError`), so the
        stored policy counts every completed turn of both (never last writer wins)."""
        name = f"{file_stem(user)}.{file_stem(self.activity.name)}.lock"
        return exclusive_lock(self.folder / ".locks" / name,
                              f"a session of {user} for {self.activity.name} is running in {self.folder}")

    def agent(self, user: str, repo: Repository, cart: CARTPolicy, seed: int) -> tuple[TabularAgent, PolicyInfo | None]:
        """The user's stored policy for this activity and what is known of it, or a new one (and ``None``)."""
        stored = load_stored_agent(repo, user, self.activity.name)
        if stored is not None:
            agent, info = stored
            if agent.config != self.learner:
                self.notes.append(f"{user}'s stored policy keeps its own learner ({learner_name(agent.config)})")
            return stored
        available = available_actions(self.activity, repo.labeled_behaviors(activity=self.activity.name))
        self.notes.append(f"started a new policy for {user} (learner {learner_name(self.learner)})")
        spec = CandidateSpec.from_proposer(self.activity, CARTProposer(cart), available)
        return make_agent(spec, self.learner, seed=seed), None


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
) -> dict:
    """Run one session; returns (and writes to ``log``) the session record with every turn.

    ``on_choice`` is told each turn's choice before the robot shows it (the web app's live
    session shows it to the caregiver, who may veto it). An interrupted session (Ctrl-C,
    or any error) still writes the turns it completed, with ``"interrupted": true``,
    before the exception goes on.
    """
    with workspace.session_lock(user_name):
        return _run_session(workspace, user_name, user, robot, seed=seed, max_turns=max_turns, log=log, on_turn=on_turn,
                            on_choice=on_choice)


def _run_session(workspace: Workspace, user_name: str, user: User, robot: Robot, *, seed: int, max_turns: int,
                 log: Path | None, on_turn: Callable[[dict], None] | None,
                 on_choice: Callable[[Choice], None] | None = None) -> dict:
    repo, cart = workspace.prepare(seed)
    activity = workspace.activity
    record = None
    try:
        agent, info = workspace.agent(user_name, repo, cart, seed)
        turns_before, sessions = (0, 0) if info is None else (info.turns, info.sessions)
        chooser = DemonstrationChooser(repo, rule="varied", rng=np.random.default_rng(seed), activity=activity)
        # One session is one episode of the user's: the sessions before it number it.
        state = user.reset(sessions)
        turns, total, done = [], 0.0, False
        record = {"user": user_name, "activity": activity.name, "seed": seed, "episodes_before": agent.episodes,
                  "user_episode": sessions, "turns": turns}
        while not done and len(turns) < max_turns:
            action = agent.act(state)
            labeled = activity.action_names(action)
            step = activity.step_ids[activity.decode(state)[0]]
            choice = chooser.choose(labeled["behavior"], labeled["speech"], labeled["movement"], step=step)
            if on_choice is not None:
                on_choice(choice)
            display(robot, choice)
            nxt, reward, done = user.respond(state, action)
            agent.update(state, action, reward, nxt, done)
            turn = {
                "turn": len(turns) + 1, "state": activity.state_names(state), "behavior": labeled,
                "source": choice.source, "words": choice.words.id, "gesture": choice.gesture.id,
                "wording": choice.wording, "utterance": choice.text, "response": activity.state_names(nxt), "reward": reward,
            }
            turns.append(turn)
            total += reward
            if done:
                agent.episodes += 1
            if len(turns) == 1:
                sessions += 1
            # After every completed turn, in one transaction: an interruption keeps the last one.
            save_agent(repo, user_name, activity.name, agent, turns=turns_before + len(turns), sessions=sessions)
            if on_turn is not None:
                on_turn(turn)
            state = nxt
    except BaseException:
        if record is not None:
            record["interrupted"] = True
        raise
    finally:
        repo.close()
        if record is not None:
            record.setdefault("interrupted", False)
            record.update({"completed": done, "n_turns": len(turns), "total_reward": total, "notes": list(workspace.notes),
                           "policy": {"repository": repo.location, "turns": turns_before + len(turns), "sessions": sessions}})
            if log is not None:
                write_json(log, record, private=True)
    return record
