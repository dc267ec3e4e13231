"""What a robot backend must do, and the trajectory preparation every backend shares.

A :class:`Robot` takes commands in order on its own clock (``Robot.clock``,
seconds from its start):

- ``say(text)`` starts speaking and returns at once: speech runs alongside
  what follows, and utterances queue one after another (each is assumed to
  take :func:`speaking_time`);
- ``play(joints, rate_hz, speech=...)`` moves the arms and returns when the
  motion is over; ``speech`` cues start utterances at given moments of the
  motion, so that words stay with the gesture they were demonstrated with;
- ``nod()`` and ``shake()`` move the head and return when done;
- ``express(expression)`` (the LED face) and ``show(text)`` (the chest tablet)
  take no time;
- ``close()`` waits for the speech to end and finishes the output.

The public methods check their arguments, prepare trajectories with
:func:`prepare_trajectory` and keep the clock; a backend implements the
``_say``, ``_play``, ``_head``, ``_express``, ``_show`` and ``_close`` hooks,
each told when (robot time) the command starts.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AssistlearnError
from .model import (
    ARM_JOINT_NAMES,
    ARM_LOWER,
    ARM_UPPER,
    NECK_JOINT_NAMES,
    NECK_LOWER,
    NECK_UPPER,
    Expression,
    nod_trajectory,
    shake_trajectory,
)

MAX_VELOCITY_RAD_S = 2.0
"""Default joint speed limit: brisk, but slow enough to be safe near a senior."""
SMOOTH_WINDOW = 7
"""Default Savitzky-Golay window, frames (0.23 s at 30 Hz)."""
SMOOTH_POLYORDER = 2
WORDS_PER_MINUTE = 150.0
"""Assumed speaking rate for scheduling speech (a calm, clear voice)."""
HEAD_RATE_HZ = 30.0
"""Sampling rate of the nod and shake trajectories."""


class RobotError(AssistlearnError):
    """A robot backend cannot do its work: a missing program, an output that exists, a closed robot."""


def prepare_trajectory(
    joints: Any,
    rate_hz: float,
    *,
    lower: np.ndarray = ARM_LOWER,
    upper: np.ndarray = ARM_UPPER,
    max_velocity: float = MAX_VELOCITY_RAD_S,
    window: int = SMOOTH_WINDOW,
    polyorder: int = SMOOTH_POLYORDER,
    return_timing: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """A joint trajectory the robot can follow: within limits, smooth, not too fast.

    Three steps, in this order:

    1. **Clamp** every angle to ``[lower, upper]``.
    2. **Smooth** each joint with a Savitzky-Golay filter (``window`` frames,
       polynomial order ``polyorder``; a shorter odd window for a short track,
       none if ``window`` is 1 or the track is shorter than ``polyorder + 2``).
       It removes tracker jitter but keeps the peaks of a pointing gesture better
       than a moving average. The filter moves the end frames a little, so a
       correction puts the first and the last frame back exactly, fading
       linearly to nothing over one window from each end (it does not spread an
       end frame's jitter over the whole gesture); the result is clamped again.
    3. **Limit the speed** by slowing down, not by cutting corners: a step
       between two frames in which a joint would move faster than
       ``max_velocity`` rad/s is given the time that joint needs (all joints
       together, so their coordination is kept); the other steps keep their
       frame period. The retimed path is resampled linearly at ``rate_hz``. The
       path and both ends are kept; only the fast parts take longer. (Linear
       resampling of a piecewise-linear path within the limit cannot exceed it.)

    Parameters
    ----------
    joints
        Shape ``(n_frames, n_joints)``, radians, finite; ``n_joints`` as the limits.
    rate_hz
        Frames per second.
    lower, upper
        Joint limits (default: the arms').
    max_velocity
        Radians per second, positive (``inf`` for no limit).
    window, polyorder
        The smoothing filter; ``window`` odd and positive, ``polyorder`` below it.
    return_timing
        Also return when each input frame is reached in the result.

    Returns
    -------
    numpy.ndarray
        Shape ``(m, n_joints)`` with ``m >= n_frames`` (``m > n_frames`` only if slowed).
    numpy.ndarray
        With ``return_timing``: ``(n_frames,)`` seconds from the start of the
        result at which each input frame's pose is reached (``i / rate_hz`` if
        not slowed).

    Raises
    ------
    ValueError
        For a track of the wrong shape, non-finite angles or bad settings.
    """
    lower, upper = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    q = np.array(joints, dtype=np.float64)
    if q.ndim != 2 or q.shape[0] == 0 or q.shape[1] != len(lower):
        raise ValueError(f"expected joint angles of shape (n_frames >= 1, {len(lower)}), got {q.shape}")
    if not np.isfinite(q).all():
        raise ValueError("joint angles must be finite")
    if isinstance(rate_hz, bool) or not (isinstance(rate_hz, numbers.Real) and math.isfinite(rate_hz)
                                         and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number, got {rate_hz!r}")
    if not max_velocity > 0:
        raise ValueError(f"max_velocity must be positive, got {max_velocity!r}")
    if not (isinstance(window, int) and window >= 1 and window % 2 == 1):
        raise ValueError(f"window must be an odd positive number of frames, got {window!r}")
    if not (isinstance(polyorder, int) and polyorder >= 0 and (window == 1 or polyorder < window)):
        raise ValueError(f"polyorder must be in 0..window-1, got {polyorder!r}")

    q = np.clip(q, lower, upper)
    n = len(q)
    w = min(window, n if n % 2 else n - 1)  # the longest odd window the track holds
    if w >= 3 and w > polyorder + 1:
        from scipy.signal import savgol_filter  # here: its import takes 0.8 s, which the web app need not pay

        smooth = savgol_filter(q, w, polyorder, axis=0, mode="interp")
        # Put the ends back, fading the correction out over one window from each end.
        i = np.arange(n, dtype=np.float64)[:, None]
        smooth += np.maximum(0.0, 1.0 - i / w) * (q[0] - smooth[0])
        smooth += np.maximum(0.0, 1.0 - (n - 1 - i) / w) * (q[-1] - smooth[-1])
        smooth[[0, -1]] = q[[0, -1]]  # exactly, not to rounding
        q = np.clip(smooth, lower, upper)

    frame_times = np.arange(n) / rate_hz
    if n > 1 and math.isfinite(max_velocity):
        step = np.abs(np.diff(q, axis=0)).max(axis=1)
        if step.max() * rate_hz > max_velocity:
            # Each step takes a frame period, or as long as its fastest joint needs.
            warped = np.concatenate([[0.0], np.cumsum(np.maximum(1.0 / rate_hz, step / max_velocity))])
            m = math.ceil(warped[-1] * rate_hz) + 1  # frames no further apart than the period
            at = np.linspace(0.0, warped[-1], m)
            q = np.stack([np.interp(at, warped, q[:, j]) for j in range(q.shape[1])], axis=1)
            frame_times = warped * ((m - 1) / rate_hz / warped[-1])
    return (q, frame_times) if return_timing else q


def speaking_time(text: str, words_per_minute: float = WORDS_PER_MINUTE) -> float:
    """Seconds an utterance is assumed to take: its words at ``words_per_minute``, at least 0.5 s."""
    return max(0.5, len(text.split()) * 60.0 / words_per_minute)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A prepared trajectory as a backend receives it."""

    joints: np.ndarray = field(repr=False)
    """``(n_frames, len(names))`` radians, within the limits."""
    rate_hz: float
    names: tuple[str, ...]
    """Joint names of the columns."""
    requested_frames: int
    """Frames of the trajectory as given, before any slowing down."""

    @property
    def n_frames(self) -> int:
        return len(self.joints)

    @property
    def duration(self) -> float:
        """Seconds: each frame lasts one frame period (as :attr:`~assistlearn.demonstrations.Demonstration.duration`)."""
        return self.n_frames / self.rate_hz

    @property
    def times(self) -> np.ndarray:
        """Seconds of each frame from the trajectory's start."""
        return np.arange(self.n_frames) / self.rate_hz

    @property
    def slowed(self) -> bool:
        return self.n_frames > self.requested_frames


SpeechCue = tuple[float, str]
"""``(seconds from the start of a motion, text)``: an utterance that starts during it."""


class Robot(ABC):
    """A robot that speaks, gestures, nods, shakes, shows a face and a tablet (module docstring).

    Parameters
    ----------
    max_velocity
        Joint speed limit, rad/s, for :func:`prepare_trajectory`.
    smooth_window
        Savitzky-Golay window, frames (odd; 1 for none).
    words_per_minute
        Speaking rate assumed for scheduling speech.
    """

    def __init__(self, *, max_velocity: float = MAX_VELOCITY_RAD_S, smooth_window: int = SMOOTH_WINDOW,
                 words_per_minute: float = WORDS_PER_MINUTE) -> None:
        if not max_velocity > 0:
            raise ValueError(f"max_velocity must be positive, got {max_velocity!r}")
        if not (isinstance(smooth_window, int) and smooth_window >= 1 and smooth_window % 2 == 1):
            raise ValueError(f"smooth_window must be an odd positive number of frames, got {smooth_window!r}")
        if not words_per_minute > 0:
            raise ValueError(f"words_per_minute must be positive, got {words_per_minute!r}")
        self.max_velocity = float(max_velocity)
        self.smooth_window = smooth_window
        self.words_per_minute = float(words_per_minute)
        self.clock = 0.0
        """Robot time, seconds: when the next command starts."""
        self.speech_until = 0.0
        """When the queued speech ends (estimated with :func:`speaking_time`)."""
        self.expression = Expression.NEUTRAL
        self.closed = False
        self.notes: list[str] = []
        """What the backend left out of its output, for the user (a long GIF's frames sampled)."""

    @property
    def output(self) -> Path | None:
        """Where the backend writes what the robot did (a GIF, a bag, a folder of WAV files), or
        ``None`` (it writes nothing: the console)."""
        return None

    # -- commands -------------------------------------------------------------------
    def say(self, text: str) -> Any:
        """Start saying ``text`` now (after any speech still queued); returns what the backend gives."""
        self._check_open()
        return self._cue(_text(text), self.clock)

    def play(self, joints: Any, rate_hz: float, *, speech: Sequence[SpeechCue] = ()) -> np.ndarray:
        """Move the arms along ``joints`` and return the trajectory sent (after preparation).

        Parameters
        ----------
        joints
            ``(n_frames, 6)`` radians, columns :data:`~assistlearn.robot.model.ARM_JOINT_NAMES`.
        rate_hz
            Frames per second.
        speech
            ``(t, text)`` pairs: say ``text`` ``t`` seconds into the motion as
            given. If the motion is slowed down for the speed limit, the cue
            moves with the pose it came with. A cue after the motion's end
            keeps the robot waiting until it.
        """
        self._check_open()
        cues = sorted(((_cue_time(t), _text(s)) for t, s in speech), key=lambda c: c[0])
        traj, frame_times = self._prepare(joints, rate_hz, ARM_JOINT_NAMES, ARM_LOWER, ARM_UPPER)
        start = self.clock
        self._play(traj, start)
        last = (len(frame_times) - 1) / rate_hz
        # A cue keeps its place in the motion; after the motion's end, its distance from the end.
        at = [start + (float(np.interp(t * rate_hz, np.arange(len(frame_times)), frame_times)) if t <= last
                       else frame_times[-1] + t - last) for t, _ in cues]
        for when, (_, text) in zip(at, cues):
            self._cue(text, when)
        self.clock = max([start + traj.duration, *at])
        return traj.joints

    def nod(self) -> np.ndarray:
        """Nod twice (:func:`~assistlearn.robot.model.nod_trajectory`); returns the neck trajectory."""
        return self._move_head("nod", nod_trajectory(HEAD_RATE_HZ))

    def shake(self) -> np.ndarray:
        """Shake the head twice (:func:`~assistlearn.robot.model.shake_trajectory`)."""
        return self._move_head("shake", shake_trajectory(HEAD_RATE_HZ))

    def express(self, expression: Expression | str) -> None:
        """Show a facial expression (a member or value of :class:`~assistlearn.robot.model.Expression`)."""
        self._check_open()
        self.expression = Expression.parse(expression)
        self._express(self.expression, self.clock)

    def show(self, text: str) -> None:
        """Show ``text`` on the chest tablet (an empty string clears it)."""
        self._check_open()
        if not isinstance(text, str):
            raise ValueError(f"tablet text must be a string, got {text!r}")
        self._show(text, self.clock)

    def close(self) -> None:
        """Wait for the speech to end and finish the output; closing twice does nothing."""
        if self.closed:
            return
        self.clock = max(self.clock, self.speech_until)
        self.closed = True
        self._close()

    def __enter__(self) -> Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- shared steps -----------------------------------------------------------------
    def _check_open(self) -> None:
        if self.closed:
            raise RobotError(f"{type(self).__name__} is closed")

    def _cue(self, text: str, when: float) -> Any:
        start = max(when, self.speech_until)
        self.speech_until = start + speaking_time(text, self.words_per_minute)
        return self._say(text, when, start)

    def _prepare(self, joints: Any, rate_hz: float, names: tuple[str, ...], lower: np.ndarray,
                 upper: np.ndarray) -> tuple[Trajectory, np.ndarray]:
        q, frame_times = prepare_trajectory(joints, rate_hz, lower=lower, upper=upper,
                                            max_velocity=self.max_velocity, window=self.smooth_window,
                                            return_timing=True)
        return Trajectory(q, float(rate_hz), names, len(frame_times)), frame_times

    def _move_head(self, kind: str, neck: np.ndarray) -> np.ndarray:
        self._check_open()
        traj, _ = self._prepare(neck, HEAD_RATE_HZ, NECK_JOINT_NAMES, NECK_LOWER, NECK_UPPER)
        self._head(kind, traj, self.clock)
        self.clock += traj.duration
        return traj.joints

    # -- backend hooks ------------------------------------------------------------------
    @abstractmethod
    def _say(self, text: str, when: float, start: float) -> Any:
        """Speak ``text``: commanded at ``when``, heard from ``start`` (after queued speech)."""

    @abstractmethod
    def _play(self, trajectory: Trajectory, start: float) -> None:
        """Move the arms along a prepared trajectory from ``start``."""

    @abstractmethod
    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        """Move the neck (``kind`` ``"nod"`` or ``"shake"``) along a prepared trajectory."""

    @abstractmethod
    def _express(self, expression: Expression, start: float) -> None:
        """Show a facial expression."""

    @abstractmethod
    def _show(self, text: str, start: float) -> None:
        """Show text on the tablet."""

    @abstractmethod
    def _close(self) -> None:
        """Finish the output (``self.clock`` is the end of the session)."""


def _text(text: Any) -> str:
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"an utterance must be a non-empty string, got {text!r}")
    return text


def _cue_time(t: Any) -> float:
    if isinstance(t, bool) or not isinstance(t, (int, float, np.floating, np.integer)) or not math.isfinite(t) \
            or t < 0:
        raise ValueError(f"a speech cue's time must be a finite, non-negative number of seconds, got {t!r}")
    return float(t)
