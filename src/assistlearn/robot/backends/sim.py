"""A simulated Casper drawn frame by frame into an animated GIF: a front and a side view.

Nothing is drawn until :meth:`SimRobot.close`: the commands are kept on the
robot's timeline, then every frame is rendered with matplotlib (Agg, one bare
``Figure``, no pyplot state: :mod:`.sim_canvas`) and written with Pillow.

Frames
------
One GIF frame per frame of every arm or head trajectory, at that trajectory's
rate; where the robot waits (a speech cue after a motion, speech going on at
the end) the pose is held at ``rate_hz``; after the last command the final
pose (and face) is held ``linger`` seconds more. A time label in the corner
makes every frame differ from the one before (Pillow merges identical frames).
GIF frame durations are whole 10-ms steps, so 30 Hz plays at about 33 Hz.
A timeline of more than :attr:`SimRobot.MAX_FRAMES` frames (a long demonstration,
a long session) is sampled evenly to that many, each shown until the next, so the
GIF still plays in the robot's time; rendering takes bounded time and memory
whatever the length, and ``robot.notes`` and the time label say so.

Views (the layout constants are class attributes)
-------------------------------------------------
A ``WIDTH x HEIGHT`` pixel image: the front view in the left panel, the side
view in the right one, each ``PANEL`` pixels square at ``SCALE`` pixels per
meter, horizontal ``-HALF_WIDTH_M .. HALF_WIDTH_M`` and vertical ``0 ..
PANEL / SCALE`` meters above the floor, their bottom ``BOTTOM`` pixels above the
image's. The front view looks at the robot's face (its left arm on the image's
right: horizontal = robot ``y``); the side view looks from the robot's right
(forward to the image's right: horizontal = robot ``x``). The speech is a
caption under the views.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field
from itertools import accumulate
from pathlib import Path

import numpy as np

from ..._files import open_private
from ..interface import Robot, RobotError, Trajectory
from ..model import ARM_JOINT_NAMES, NECK_JOINT_NAMES, Expression
from .sim_canvas import HAND_COLORS, VIEWS, Canvas, SimFrame

__all__ = ["HAND_COLORS", "MAX_DELAY_MS", "VIEWS", "SimFrame", "SimRobot"]

MAX_DELAY_MS = 655_350
"""The longest a GIF frame can last: its delay is 16 bits of hundredths of a second."""


@dataclass(frozen=True, eq=False)
class _Run:
    """GIF frames in a row on the timeline: a trajectory's (``kind`` ``"arms"`` or ``"head"``), or
    the pose held (``kind`` ``""``), from ``start`` at ``rate_hz``."""

    start: float
    rate_hz: float
    count: int
    arms: np.ndarray = field(repr=False)
    """The arms' pose when the run starts."""
    neck: np.ndarray = field(repr=False)
    kind: str = ""
    joints: np.ndarray | None = field(default=None, repr=False)

    def frame(self, i: int) -> tuple[float, float, np.ndarray, np.ndarray]:
        """Time, period, arms and neck of the run's frame ``i``."""
        arms = self.joints[i] if self.kind == "arms" else self.arms
        neck = self.joints[i] if self.kind == "head" else self.neck
        return self.start + i / self.rate_hz, 1 / self.rate_hz, arms, neck


class SimRobot(Robot):
    """Render the session to an animated GIF on :meth:`close` (module docstring).

    Parameters
    ----------
    path
        The GIF to write.
    rate_hz
        Frame rate of held poses.
    linger
        Seconds the final pose is held after the last command.
    **options
        :class:`~assistlearn.robot.interface.Robot`'s.

    Attributes
    ----------
    frames
        :class:`SimFrame` per GIF frame, filled in by :meth:`close`.
    """

    MAX_FRAMES = 900
    """The most frames a GIF gets (30 s at 30 Hz; Pillow holds them all, 256 kB each, until it
    writes): a longer timeline is sampled evenly, each frame shown until the next, and
    :attr:`~assistlearn.robot.interface.Robot.notes` says so, as the GIF's time label does."""
    WIDTH, HEIGHT, PANEL, BOTTOM = 640, 400, 320, 50
    SCALE = 200.0
    """Pixels per meter."""
    HALF_WIDTH_M = 0.8
    DPI = 100

    def __init__(self, path: str | Path = "robot.gif", *, rate_hz: float = 30.0, linger: float = 0.5,
                 **options) -> None:
        super().__init__(**options)
        if not rate_hz > 0 or not linger >= 0:
            raise ValueError(f"rate_hz must be positive and linger non-negative, got {rate_hz!r}, {linger!r}")
        self.path = Path(path)
        if self.path.is_dir():  # found before a frame is drawn, not when the GIF is written over it
            raise RobotError("is a folder: give the GIF's file name", file=self.path)
        self.rate_hz = float(rate_hz)
        self.linger = float(linger)
        self.frames: list[SimFrame] = []
        self._segments: list[tuple[str, float, Trajectory]] = []
        self._speech: list[tuple[float, float, str]] = []
        self._faces: list[tuple[float, Expression]] = [(0.0, Expression.NEUTRAL)]
        self._tablet: list[tuple[float, str]] = [(0.0, "")]

    # -- the projection the views use -----------------------------------------------------
    @classmethod
    def to_pixels(cls, points: np.ndarray, view: str) -> np.ndarray:
        """Image pixels ``(..., 2)`` (column, row) of robot-frame points ``(..., 3)`` in a view."""
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r} (choose from {', '.join(VIEWS)})")
        p = np.asarray(points, dtype=np.float64)
        horizontal = p[..., 1] if view == "front" else p[..., 0]
        left = 0 if view == "front" else cls.PANEL
        column = left + (horizontal + cls.HALF_WIDTH_M) * cls.SCALE
        row = cls.HEIGHT - (cls.BOTTOM + p[..., 2] * cls.SCALE)
        return np.stack([column, row], axis=-1)

    @property
    def output(self) -> Path:
        """The GIF this robot writes."""
        return self.path

    # -- hooks: keep the timeline ---------------------------------------------------------
    def _say(self, text: str, when: float, start: float) -> None:
        self._speech.append((start, self.speech_until, text))

    def _play(self, trajectory: Trajectory, start: float) -> None:
        self._segments.append(("arms", start, trajectory))

    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        self._segments.append(("head", start, trajectory))

    def _express(self, expression: Expression, start: float) -> None:
        self._faces.append((start, expression))

    def _show(self, text: str, start: float) -> None:
        self._tablet.append((start, text))

    def _close(self) -> None:
        self.render()

    # -- rendering ---------------------------------------------------------------------
    def render(self) -> Path:
        """Draw the timeline's frames (at most :attr:`MAX_FRAMES`, sampled evenly) and write the GIF; returns its path."""
        runs = self._timeline()
        ends = list(accumulate(r.count for r in runs))
        total = ends[-1]
        n = min(total, self.MAX_FRAMES)
        picked = range(total) if n == total else [j * (total - 1) // (n - 1) for j in range(n)]
        plan = []  # (time, period, arms, neck) per GIF frame
        for k in picked:
            r = bisect_right(ends, k)
            plan.append(runs[r].frame(k - (ends[r] - runs[r].count)))
        if n < total:  # each shown frame lasts until the next: the GIF plays in the robot's time
            plan = [(t, max(plan[j + 1][0] - t, period) if j + 1 < n else period, arms, neck)
                    for j, (t, period, arms, neck) in enumerate(plan)]
            self.notes.append(f"{self.path}: the robot's {total:,} frames are more than a GIF holds here: it shows "
                              f"{n:,} of them, sampled evenly (one in {total / n:.3g})")
        durations = [min(MAX_DELAY_MS, max(10, round(1000 * period))) for _, period, _, _ in plan]
        canvas = Canvas(self, "" if n == total else f"  (1 in {total / n:.3g} frames)")
        self.frames = []

        def images():  # drawn as Pillow takes them: ours are not all held at once
            for time, _, arms, neck in plan:
                frame, image = canvas.draw(time, arms, neck, self._state_at(time))
                self.frames.append(frame)
                yield image

        drawn = images()
        with open_private(self.path) as out:  # a resident's session: 0600
            next(drawn).save(out, format="GIF", save_all=True, append_images=drawn, duration=durations, loop=0)
        return self.path

    def _timeline(self) -> list[_Run]:
        """The GIF's frames before sampling, as runs: each trajectory's frames at its rate; between
        them and after the last command, the pose held at ``rate_hz`` (at least one frame in all)."""
        runs: list[_Run] = []
        arms, neck = np.zeros(len(ARM_JOINT_NAMES)), np.zeros(len(NECK_JOINT_NAMES))
        t = 0.0
        for kind, start, traj in self._segments:
            runs.append(_Run(t, self.rate_hz, max(0, round((start - t) * self.rate_hz)), arms, neck))
            runs.append(_Run(start, traj.rate_hz, traj.n_frames, arms, neck, kind, traj.joints))
            arms, neck = (traj.joints[-1], neck) if kind == "arms" else (arms, traj.joints[-1])
            t = start + traj.duration
        held = round((max(self.clock, self.speech_until) + self.linger - t) * self.rate_hz)
        runs.append(_Run(t, self.rate_hz, max(held, 0 if any(r.count for r in runs) else 1), arms, neck))
        return runs

    def _state_at(self, time: float) -> tuple[Expression, str, str]:
        eps = 1e-9
        face = [e for s, e in self._faces if s <= time + eps][-1]
        tablet = [x for s, x in self._tablet if s <= time + eps][-1]
        caption = next((text for s, e, text in reversed(self._speech) if s <= time + eps < e), "")
        return face, caption, tablet
