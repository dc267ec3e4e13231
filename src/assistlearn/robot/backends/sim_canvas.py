"""How the simulated Casper of :mod:`.sim` is drawn: its front and side views in one figure
(matplotlib's Agg, one bare ``Figure``, no pyplot state), the body drawn once and the moving parts
(arms, face, tablet, caption, time label) over it per frame, each frame mapped to one GIF palette.

The views and their layout are the ones :mod:`.sim` describes; the layout's constants are the
robot's (:class:`Layout`, :class:`~.sim.SimRobot`'s class attributes).
"""

from __future__ import annotations

import textwrap
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from PIL import Image

from ..model import HEAD_CENTER_M, HEAD_RADIUS_M, SHOULDER_HEIGHT_M, Expression, arm_points, face_direction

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


class Layout(Protocol):
    """Where the views are in the image (:class:`~.sim.SimRobot`'s class attributes)."""

    WIDTH: int
    HEIGHT: int
    PANEL: int
    BOTTOM: int
    SCALE: float
    HALF_WIDTH_M: float
    DPI: int


@contextmanager
def _missing_glyphs_quiet():
    """A character the font lacks (an emoji) is left out of the frame, not warned of every frame in 130 columns."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Glyph .* missing from", UserWarning)
        yield


class Canvas:
    """The figure and its artists, updated per frame, at the robot's ``layout``."""

    def __init__(self, layout: Layout, note: str = "") -> None:
        r = layout
        self.layout = r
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
        r = self.layout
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
        return np.stack([display[..., 0], self.layout.HEIGHT - display[..., 1]], axis=-1)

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
