"""A simulated Casper drawn frame by frame into an animated GIF: a front and a side view.

Nothing is drawn until :meth:`SimRobot.close`: the commands are kept on the
robot's timeline, then every frame is rendered with matplotlib (Agg, one bare
``Figure``, no pyplot state) and written with Pillow.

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

import textwrap
import warnings
from bisect import bisect_right
from contextlib import contextmanager
from dataclasses import dataclass, field
from itertools import accumulate
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from PIL import Image

from ..._files import open_private
from ..interface import Robot, Trajectory
from ..model import (
    ARM_JOINT_NAMES,
    HEAD_CENTER_M,
    HEAD_RADIUS_M,
    NECK_JOINT_NAMES,
    SHOULDER_HEIGHT_M,
    Expression,
    arm_points,
    face_direction,
)

VIEWS = ("front", "side")
ARM_COLORS = ("#3a6fc4", "#c4473a")
"""Left, right arm."""
HAND_COLORS = ("#0000ff", "#ff0000")
"""Left, right hand markers: pure, drawn without antialiasing, so they can be found in the image."""
LED_COLOR = "#0fa3e8"
BODY_COLORS = ("#c9ced6", "#59606b", "#e4e7ec")
"""Torso, outlines and base, head."""


@dataclass(frozen=True, eq=False)
class SimFrame:
    """One rendered frame: the robot's state and where its arms were drawn."""

    time: float
    """Robot time, seconds."""
    joints: np.ndarray = field(repr=False)
    """``(6,)`` arm angles."""
    neck: np.ndarray = field(repr=False)
    """``(2,)`` neck pitch and yaw."""
    expression: Expression
    caption: str
    """What the robot is saying, or ``""``."""
    tablet: str
    front: np.ndarray = field(repr=False)
    """``(2, 3, 2)``: per arm (left, right) the shoulder, elbow and hand as drawn in the
    front view, image pixels ``(column, row)``, row 0 at the top, pixel ``i`` spanning ``[i, i + 1)``."""
    side: np.ndarray = field(repr=False)
    """The same in the side view."""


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
        canvas = _Canvas(self, "" if n == total else f"  (1 in {total / n:.3g} frames)")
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


@contextmanager
def _missing_glyphs_quiet():
    """A character the font lacks (an emoji) is left out of the frame, not warned of every frame in 130 columns."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Glyph .* missing from", UserWarning)
        yield


class _Canvas:
    """The figure and its artists, updated per frame."""

    def __init__(self, robot: SimRobot, note: str = "") -> None:
        r = robot
        self.robot = r
        self.note = note
        """After the time label: that the frames are sampled."""
        self.figure = Figure(figsize=(r.WIDTH / r.DPI, r.HEIGHT / r.DPI), dpi=r.DPI, facecolor="white")
        FigureCanvasAgg(self.figure)
        self.axes = {}
        self.arms: dict[str, list] = {}
        self.hands: dict[str, list] = {}
        top = r.PANEL / r.SCALE
        for k, view in enumerate(VIEWS):
            ax = self.figure.add_axes((k * r.PANEL / r.WIDTH, r.BOTTOM / r.HEIGHT, r.PANEL / r.WIDTH,
                                       r.PANEL / r.HEIGHT))
            ax.set_xlim(-r.HALF_WIDTH_M, r.HALF_WIDTH_M)
            ax.set_ylim(0.0, top)
            ax.set_axis_off()
            title = "front" if view == "front" else "side (from its right)"
            ax.text(0.5, 1.02, title, transform=ax.transAxes, ha="center", va="bottom", fontsize=9, color="0.3")
            self.axes[view] = ax
            self._body(ax, view)
            # The side view's far arm is the left one: drawn first, under the right.
            self.arms[view] = [ax.plot([], [], "-o", color=c, lw=5, ms=5, solid_capstyle="round",
                                       zorder=5 + 2 * i)[0] for i, c in enumerate(ARM_COLORS)]
            self.hands[view] = [ax.plot([], [], "o", color=c, ms=8, mew=0, antialiased=False,
                                        zorder=6 + 2 * i)[0] for i, c in enumerate(HAND_COLORS)]
        front, side = self.axes["front"], self.axes["side"]
        self.eyes = front.plot([], [], "o", color=LED_COLOR, ms=4, zorder=4)[0]
        self.brows = [front.plot([], [], "-", color=LED_COLOR, lw=2, zorder=4)[0] for _ in range(2)]
        self.mouth = front.plot([], [], "-", color=LED_COLOR, lw=2, zorder=4)[0]
        self.visor = side.plot([], [], "-", color=LED_COLOR, lw=4, solid_capstyle="round", zorder=4)[0]
        self.tablet = front.text(0.0, 0.70, "", ha="center", va="center", fontsize=6, zorder=3)
        self.clock = self.figure.text(8 / r.WIDTH, 1 - 8 / r.HEIGHT, "", ha="left", va="top", fontsize=8,
                                      family="monospace", color="0.4")
        self.caption = self.figure.text(0.5, r.BOTTOM / 2 / r.HEIGHT, "", ha="center", va="center",
                                        fontsize=10, style="italic")
        # Blitting: the body is drawn once; per frame only these are drawn over it, in this order.
        self.moving = [self.eyes, *self.brows, self.mouth, self.visor, self.tablet, self.clock, self.caption]
        for view in VIEWS:
            self.moving += [a for pair in zip(self.arms[view], self.hands[view]) for a in pair]
        for artist in self.moving:
            artist.set_animated(True)
        with _missing_glyphs_quiet():  # an emoji in a step's words
            self.figure.canvas.draw()
        self.background = self.figure.canvas.copy_from_bbox(self.figure.bbox)
        self.palette = _palette()

    def _body(self, ax, view: str) -> None:
        half = 0.16 if view == "front" else 0.10
        gray, dark, head = BODY_COLORS
        ax.add_patch(Rectangle((-0.26, 0.0), 0.52, 0.10, fc=dark, ec="none", zorder=1))  # omnidirectional base
        ax.add_patch(Rectangle((-0.05, 0.10), 0.10, 0.26, fc=gray, ec=dark, zorder=1))
        ax.add_patch(Rectangle((-half, 0.36), 2 * half, SHOULDER_HEIGHT_M + 0.03 - 0.36, fc=gray, ec=dark,
                               zorder=1))
        ax.plot([0, 0], [SHOULDER_HEIGHT_M + 0.03, HEAD_CENTER_M[2]], color=dark, lw=6, zorder=1)
        ax.add_patch(Circle((0.0, HEAD_CENTER_M[2]), HEAD_RADIUS_M, fc=head, ec=dark, lw=1.5, zorder=2))
        if view == "front":
            ax.add_patch(Rectangle((-0.11, 0.62), 0.22, 0.16, fc="white", ec=dark, zorder=2))  # tablet
        else:
            ax.add_patch(Rectangle((half, 0.62), 0.015, 0.16, fc="white", ec=dark, zorder=2))

    def draw(self, time: float, arms: np.ndarray, neck: np.ndarray,
             state: tuple[Expression, str, str]) -> tuple[SimFrame, Image.Image]:
        r = self.robot
        expression, caption, tablet = state
        points = arm_points(arms)
        for view in VIEWS:
            k = 1 if view == "front" else 0  # horizontal: the robot's y in front, x from the side
            for i in range(2):
                self.arms[view][i].set_data(points[i, :, k], points[i, :, 2])
                self.hands[view][i].set_data(points[i, 2:, k], points[i, 2:, 2])
        self._face(expression, neck)
        self.tablet.set_text("\n".join(textwrap.wrap(tablet, 20)[:4]))
        self.caption.set_text(f"\u201c{textwrap.shorten(caption, 90)}\u201d" if caption else "")
        self.clock.set_text(f"t = {time:.2f} s{self.note}")
        canvas = self.figure.canvas
        canvas.restore_region(self.background)
        with _missing_glyphs_quiet():  # an emoji in an utterance
            for artist in self.moving:
                self.figure.draw_artist(artist)
        drawn = {view: self._drawn(view) for view in VIEWS}
        rgba = Image.frombuffer("RGBA", (r.WIDTH, r.HEIGHT), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        image = rgba.convert("RGB").quantize(palette=self.palette, dither=Image.Dither.NONE)
        frame = SimFrame(time, np.array(arms), np.array(neck), expression, caption, tablet,
                         drawn["front"], drawn["side"])
        return frame, image

    def _drawn(self, view: str) -> np.ndarray:
        """Where the arm lines' points ended up on the image, read back from matplotlib."""
        ax = self.axes[view]
        display = np.stack([ax.transData.transform(line.get_xydata()) for line in self.arms[view]])
        return np.stack([display[..., 0], self.robot.HEIGHT - display[..., 1]], axis=-1)

    def _face(self, expression: Expression, neck: np.ndarray) -> None:
        d = face_direction(neck)
        center_h = HEAD_CENTER_M[1] + HEAD_RADIUS_M * d[1]
        center_v = HEAD_CENTER_M[2] + HEAD_RADIUS_M * d[2] * 0.8
        squeeze_h, squeeze_v = np.cos(neck[1]), np.cos(neck[0])  # foreshortening as the head turns

        def place(h, v):
            return center_h + squeeze_h * np.asarray(h), center_v + squeeze_v * np.asarray(v)

        self.eyes.set_data(*place([-0.045, 0.045], [0.02, 0.02]))
        brows, mouth = _features(expression)
        for line, (h, v) in zip(self.brows, brows):
            line.set_data(*place(h, v))
        self.mouth.set_data(*place(*mouth))
        side = np.array([d[0], d[2]])
        inner, outer = 0.55 * HEAD_RADIUS_M * side, 1.0 * HEAD_RADIUS_M * side
        self.visor.set_data([inner[0], outer[0]], [HEAD_CENTER_M[2] + inner[1], HEAD_CENTER_M[2] + outer[1]])


def _palette() -> Image.Image:
    """One GIF palette for every frame: the drawing's own colors, a color cube, grays.

    Mapping each frame to it is fast and keeps the hand markers' pure colors exact.
    """
    own = [ARM_COLORS, HAND_COLORS, (LED_COLOR, *BODY_COLORS)]
    colors = [tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for group in own for c in group]
    levels = range(0, 256, 51)
    colors += [(r, g, b) for r in levels for g in levels for b in levels]  # 216
    colors += [(v, v, v) for v in range(8, 256, 8) if v % 51]
    flat = [v for rgb in colors[:256] for v in rgb]
    image = Image.new("P", (1, 1))
    image.putpalette(flat + [0] * (768 - len(flat)))
    return image


def _features(expression: Expression) -> tuple[list[tuple[list[float], list[float]]], tuple[np.ndarray, np.ndarray]]:
    """Brows (image-left, image-right) and mouth as offsets from the face's center, meters."""
    outer, inner = {  # brow heights at the outer and inner end
        Expression.NEUTRAL: (0.055, 0.055),
        Expression.HAPPY: (0.06, 0.06),
        Expression.SURPRISED: (0.078, 0.078),
        Expression.ANGRY: (0.065, 0.04),
        Expression.SAD: (0.045, 0.068),
    }[expression]
    brows = [([-0.07, -0.022], [outer, inner]), ([0.022, 0.07], [inner, outer])]
    x = np.linspace(-0.035, 0.035, 9)
    if expression is Expression.SURPRISED:
        a = np.linspace(0.0, 2 * np.pi, 17)
        mouth = (0.016 * np.cos(a), -0.055 + 0.016 * np.sin(a))
    else:
        bend = {Expression.NEUTRAL: 0.0, Expression.HAPPY: 12.0, Expression.SAD: -12.0,
                Expression.ANGRY: -7.0}[expression]
        mouth = (x, -0.055 - bend * 0.035**2 / 2 + bend * x**2)
    return brows, mouth
