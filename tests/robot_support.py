"""Demonstrations for the robot tests: a pointing-like gesture within Casper's limits."""

from __future__ import annotations

import math

import numpy as np

from assistlearn.casper import ARM_LOWER, ARM_UPPER
from assistlearn.demonstrations.record import Demonstration, Utterance
from assistlearn.states import ActivityState, FunctioningState, MovementLabel, SpeechLabel

PI = math.pi
RATE = 30.0
"""Frames per second of the tracks here."""


def wave_track(n: int = 60, amplitude: float = 1.0, seed: int = 0) -> np.ndarray:
    """A pointing-like right-arm gesture with tracker noise, within the limits.

    At the defaults (2 s) it stays under the 2 rad/s speed limit: no slowing down.
    """
    t = np.linspace(0, 1, n)[:, None]
    rest = np.array([0.12, 0.35, 0.0] * 2)
    reach = np.array([0.0, 0.0, 0.0, 1.0, 0.4, -0.6]) * amplitude
    noise = np.random.default_rng(seed).normal(0, 0.01, (n, 6))
    return np.clip(rest + reach * np.sin(PI * t) ** 2 + noise, ARM_LOWER, ARM_UPPER)


def demo(id: str = "d1", joints: np.ndarray | None = None, **fields) -> Demonstration:
    base = dict(
        id=id, demonstrator="caregiver-1", activity="tea-making", number=3, behavior="instruct_next_step",
        step="fill_kettle", functioning=FunctioningState.FOCUSED, activity_state=ActivityState.IDLE,
        utterances=(Utterance(0.0, 1.0, "Can you fill the kettle?"), Utterance(0.9, 1.4, "It is right there.")),
        joints=wave_track() if joints is None else joints,
        speech_label=SpeechLabel.SUGGESTIVE, movement_label=MovementLabel.MEDIUM,
    )
    return Demonstration(**(base | fields))
