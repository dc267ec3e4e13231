"""Gymnasium registration (runs on ``import assistlearn``; cheap: entry points are strings)."""

from __future__ import annotations

import gymnasium as gym

MAX_EPISODE_STEPS = 10_000
"""Safety limit of an episode. An untrained RL-only robot needs hundreds to
thousands of turns for its first tea (the paper: 676 and 1,203 on average)."""


def register_envs() -> None:
    for env_id, kwargs in (
        ("assistlearn/TeaMaking-v0", {"activity": "tea-making"}),
        ("assistlearn/Assistance-v0", {}),
    ):
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="assistlearn.users.env:AssistanceEnv",
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs=kwargs,
            )
