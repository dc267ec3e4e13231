"""A robot that writes what it would do, one readable line per command."""

from __future__ import annotations

import sys
from typing import TextIO

import numpy as np

from ..._text import plural, printable
from ..interface import Robot, Trajectory
from ..model import Expression


class ConsoleRobot(Robot):
    """Log the commands to a text stream::

        [face] neutral
        [arms] 42 frames over 1.4 s, peak right shoulder 1.2 rad
        [say] Can you fill the kettle?
        [head] nod, 1.2 s
        [tablet] Fill the kettle
        [end] 3.1 s

    The ``peak`` is the joint that moves farthest from where the motion starts,
    at its farthest; a motion slowed for the speed limit says so.

    Parameters
    ----------
    stream
        Where to write (default standard output).
    timestamps
        Start every line with the robot time of the command, ``"  1.40 s "``.
    **options
        :class:`~assistlearn.robot.interface.Robot`'s.
    """

    def __init__(self, stream: TextIO | None = None, *, timestamps: bool = False, **options) -> None:
        super().__init__(**options)
        self.stream = sys.stdout if stream is None else stream
        self.timestamps = timestamps

    def _line(self, start: float, text: str) -> None:
        prefix = f"{start:6.2f} s " if self.timestamps else ""
        print(prefix + printable(text), file=self.stream)  # a recorded utterance may hold escapes

    def _say(self, text: str, when: float, start: float) -> None:
        self._line(when, f"[say] {text}")

    def _play(self, trajectory: Trajectory, start: float) -> None:
        self._line(start, f"[arms] {describe_motion(trajectory, self.max_velocity)}")

    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        self._line(start, f"[head] {kind}, {trajectory.duration:.1f} s")

    def _express(self, expression: Expression, start: float) -> None:
        self._line(start, f"[face] {expression.value}")

    def _show(self, text: str, start: float) -> None:
        self._line(start, f"[tablet] {text}" if text else "[tablet] (cleared)")

    def _close(self) -> None:
        self._line(self.clock, f"[end] {self.clock:.1f} s")
        self.stream.flush()


def describe_motion(trajectory: Trajectory, max_velocity: float) -> str:
    """``"42 frames over 1.4 s, peak right shoulder 1.2 rad"`` (see :class:`ConsoleRobot`)."""
    q = trajectory.joints
    text = f"{plural(trajectory.n_frames, 'frame')} over {trajectory.duration:.1f} s"
    excursion = np.abs(q - q[0])
    frame, joint = np.unravel_index(np.argmax(excursion), excursion.shape)
    if excursion[frame, joint] < 1e-3:
        text += ", holding still"
    else:
        text += f", peak {trajectory.names[joint].replace('_', ' ')} {q[frame, joint]:.1f} rad"
    if trajectory.slowed:
        text += f" (was {trajectory.requested_frames / trajectory.rate_hz:.1f} s: slowed to {max_velocity:g} rad/s)"
    return text
