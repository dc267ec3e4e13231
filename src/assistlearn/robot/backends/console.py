"""A robot that writes what it would do, one readable line per command."""

from __future__ import annotations

import os
import shutil
import sys
from typing import TextIO

import numpy as np

from ..._text import hanging, plural, printable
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
    at its farthest; a motion slowed for the speed limit says so. A command
    longer than the width wraps under its text, words whole::

        [arms] 162 frames over 5.4 s, peak left shoulder 1.2 rad (was 5.3 s:
               slowed to 2 rad/s)

    Parameters
    ----------
    stream
        Where to write (default standard output).
    timestamps
        Start every command with the robot time of the command, ``"  1.40 s "``.
    width
        Wrap at this many columns (default: the terminal's, ``COLUMNS`` if set;
        80 when ``stream`` is not a terminal).
    **options
        :class:`~assistlearn.robot.interface.Robot`'s.
    """

    def __init__(self, stream: TextIO | None = None, *, timestamps: bool = False, width: int | None = None,
                 **options) -> None:
        super().__init__(**options)
        self.stream = sys.stdout if stream is None else stream
        self.timestamps = timestamps
        self.width = width

    def _columns(self) -> int:
        if self.width is not None:
            return self.width
        isatty = getattr(self.stream, "isatty", None)
        if os.environ.get("COLUMNS") or (isatty is not None and isatty()):
            return shutil.get_terminal_size((80, 24)).columns  # asked per command: a resized window
        return 80

    def _line(self, start: float, tag: str, text: str) -> None:
        prefix = f"{start:6.2f} s [{tag}] " if self.timestamps else f"[{tag}] "
        # A recorded utterance may hold escapes: made printable before it is wrapped.
        print(hanging(printable(text), self._columns(), len(prefix), prefix), file=self.stream)

    def _say(self, text: str, when: float, start: float) -> None:
        self._line(when, "say", text)

    def _play(self, trajectory: Trajectory, start: float) -> None:
        self._line(start, "arms", describe_motion(trajectory, self.max_velocity))

    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        self._line(start, "head", f"{kind}, {trajectory.duration:.1f} s")

    def _express(self, expression: Expression, start: float) -> None:
        self._line(start, "face", expression.value)

    def _show(self, text: str, start: float) -> None:
        self._line(start, "tablet", text or "(cleared)")

    def _close(self) -> None:
        self._line(self.clock, "end", f"{self.clock:.1f} s")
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
