"""A Gymnasium environment of one user doing one activity with the robot's help."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..activities import Activity, load_activity
from .drift import build_phases, phase_at
from .model import UserModel
from .profile import Profile, load_profile
from .step import user_step


def cumulative(p: np.ndarray) -> np.ndarray:
    """Row-wise CDFs whose last entry is exactly 1 (zero-probability tails stay 1)."""
    c = np.cumsum(p, axis=-1)
    return c / c[..., -1:]


def step_cdf(model: UserModel) -> np.ndarray:
    """``step_next`` as CDFs for :func:`~assistlearn.users.step.user_step`; the terminal row
    (no next step) gets a uniform placeholder it never draws from."""
    return cumulative(np.where(model.step_next.sum(1, keepdims=True) > 0, model.step_next, 1.0))


class AssistanceEnv(gym.Env):
    """One user with a cognitive model doing one activity; the agent is the robot.

    ## Description
    At each turn the robot displays a labeled behavior ``(behavior, speech label,
    movement label)``. The user's functioning state then changes by ``T_fnc``, the
    activity state by ``T_ac``, and the activity advances when the user is
    focused and completed the step (past optional steps the user declines).

    ## Action Space
    ``Discrete(n_behaviors * 9)``: every labeled behavior, encoded by
    :meth:`Activity.encode_action` (81 for tea-making). Which of them the robot has
    learned from demonstration is the agent's business (an action mask), not the
    world's.

    ## Observation Space
    ``Discrete(n_steps * 5 * 5)``: the state ``(step, functioning, activity)`` encoded
    by :meth:`Activity.encode` (300 for tea-making). ``info`` carries the decoded
    names.

    ## Starting State
    The activity file's ``start`` (tea-making: invite, focused, idle).

    ## Reward
    Table 5 of the paper: -0.4 on entering repeating, incorrect or declining, or
    idle while not focused; +1.0 on completing the last step focused; 0 otherwise.

    ## Episode End
    Terminated when the last step is completed by a focused user. Truncated by the
    registration's ``max_episode_steps`` (a safety limit, not part of the task).

    ## Arguments
    ``activity`` (name or YAML file), ``user`` (bundled profile name, YAML file or
    :class:`Profile`), ``compliance`` (overrides the profile's; the paper runs 1.0
    and 0.9), ``render_mode`` ("ansi" returns a text line per turn),
    ``episode_offset`` (the user's episode number of the first reset, for a
    drifting user who already had that many episodes).

    A drifting user (a profile with ``drift``) changes between resets: each
    ``reset`` starts the user's episode ``episode_offset + earlier resets``
    (``user_episode``) and switches ``model`` to that episode's phase (``phases``).
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        activity: str | Path | Activity = "tea-making",
        user: str | Path | Profile = "user1",
        compliance: float | None = None,
        render_mode: str | None = None,
        episode_offset: int = 0,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        if isinstance(episode_offset, bool) or not isinstance(episode_offset, (int, np.integer)) or episode_offset < 0:
            raise ValueError(f"episode_offset must be an integer >= 0, got {episode_offset!r}")
        self.activity = activity if isinstance(activity, Activity) else load_activity(activity)
        self.phases = build_phases(self.activity, load_profile(user), compliance)
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(self.activity.n_states)
        self.action_space = spaces.Discrete(self.activity.n_actions)
        # Built once per phase, as in Gymnasium's toy-text environments; reset only
        # switches between them and step only samples.
        self._phase_tables = [
            (
                m,
                cumulative(m.T_fnc),
                cumulative(m.T_ac),
                step_cdf(m),
            )
            for m in (phase.model for phase in self.phases)
        ]
        self.episode_offset = int(episode_offset)
        self._resets = 0
        # Until the first reset, the model of the first episode.
        self.user_episode = self.episode_offset
        self.model, self._cdf_fnc, self._cdf_ac, self._cdf_step = self._phase_tables[phase_at(self.phases, self.user_episode)]
        self._reward = UserModel.reward_table(self.activity.n_steps)
        self._start = self.activity.encode(*self.activity.start)
        self.state = self._start
        self._last: str = ""

    @property
    def compliance(self) -> float:
        return self.model.profile.compliance

    def _info(self, state: int) -> dict[str, Any]:
        return self.activity.state_names(state)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        # One uniform per reset keeps the random stream aligned with the batched
        # trainer even though the start state is fixed.
        self.np_random.random()
        # A new episode of the user: a drifting user may be in a new phase.
        self.user_episode = self.episode_offset + self._resets
        self._resets += 1
        self.model, self._cdf_fnc, self._cdf_ac, self._cdf_step = self._phase_tables[phase_at(self.phases, self.user_episode)]
        self.state = self._start
        self._last = f"start: {self._info(self.state)}"
        return self.state, self._info(self.state)

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        u = self.np_random.random(3)
        self.state, reward, terminated = user_step(
            self._cdf_fnc, self._cdf_ac, self._cdf_step, self._reward, self.state, int(action), u[0], u[1], u[2]
        )
        self.state, reward, terminated = int(self.state), float(reward), bool(terminated)
        info = self._info(self.state)
        info["undesirable"] = reward < 0
        if self.render_mode == "ansi":
            self._last = f"{self.activity.action_names(int(action))} -> {info} r={reward:+.1f}"
        return self.state, reward, terminated, False, info

    def render(self) -> str | None:
        if self.render_mode == "ansi":
            return self._last + "\n"
        return None
