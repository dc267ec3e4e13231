"""The demonstration record: one caregiver showing one behavior in one scenario.

A demonstration holds what the robot needs to imitate the behavior (the
utterances and the arm motion as robot joint angles) and where it belongs (the
environment state it was demonstrated for). Labels are filled in by
:mod:`assistlearn.labeling`; they are ``None`` until then.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._text import excerpt, name_problem
from ..activities.schema import MAX_NAME
from ..casper import ARM_JOINT_LIMITS, ARM_JOINT_NAMES, ARM_JOINTS, ARMS  # ARMS, ARM_JOINTS: the package names them too
from ..errors import DemonstrationError
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel

JOINT_NAMES = ARM_JOINT_NAMES
"""Columns of :attr:`Demonstration.joints`: both 3-DOF arms of Casper (:mod:`assistlearn.casper`), radians."""
FRAME_RATE_HZ = 30.0
"""The skeleton tracker's rate in the paper."""
MIN_RATE_HZ = 1.0
"""The lowest frame rate a demonstration may have. Skeleton trackers run at 5 Hz (Azure Kinect's
slowest mode) to a few hundred (optical motion capture); below 1 Hz a gesture, which takes a
second or two, is one or two poses, and a rate that low is a unit error (frames per minute,
a period in seconds given as a rate)."""
MAX_RATE_HZ = 1000.0
"""The highest frame rate a demonstration may have: above every skeleton tracker's (motion capture
of the whole body records at most a few hundred hertz; a rate in millihertz or per millisecond
is a unit error)."""
MAX_DURATION_S = 24 * 3600.0
"""The longest a demonstration's joint track may last, seconds: one behavior takes seconds, a
recording session hours at most; a day is beyond any (and keeps every robot's timing finite:
a bag's nanoseconds, a GIF's frames)."""


@dataclass(frozen=True)
class Utterance:
    """One utterance: text with its start and end in seconds from the demonstration's start."""

    start: float
    end: float
    text: str
    audio: str | None = None
    """Path of the recorded audio, where there is one."""


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstration of a behavior (see the module docstring).

    ``joints`` is a float array of shape ``(n_frames, 6)`` in radians, columns
    :data:`JOINT_NAMES`, sampled at ``rate_hz``.
    """

    id: str
    demonstrator: str
    activity: str
    number: int
    """Which demonstrated behavior of the activity file (Table 1's number)."""
    behavior: str
    """The behavior class (Table 3) the demonstration belongs to."""
    step: str
    functioning: FunctioningState
    activity_state: ActivityState
    utterances: tuple[Utterance, ...]
    joints: np.ndarray = field(repr=False)
    rate_hz: float = FRAME_RATE_HZ
    usable: bool = True
    unusable_reason: str | None = None
    speech_label: SpeechLabel | None = None
    movement_label: MovementLabel | None = None

    @property
    def text(self) -> str:
        """All utterances joined with spaces."""
        return " ".join(u.text for u in self.utterances)

    @property
    def duration(self) -> float:
        return len(self.joints) / self.rate_hz

    def with_labels(self, speech: SpeechLabel | None, movement: MovementLabel | None) -> Demonstration:
        return replace(self, speech_label=speech, movement_label=movement)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Demonstration):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    # -- JSON ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (see ``DEMONSTRATION_SCHEMA`` in :mod:`.jsonl`)."""
        return {
            "id": self.id,
            "demonstrator": self.demonstrator,
            "activity": self.activity,
            "number": self.number,
            "behavior": self.behavior,
            "scenario": {
                "step": self.step,
                "functioning": self.functioning.value,
                "activity": self.activity_state.value,
            },
            "utterances": [
                {"start": u.start, "end": u.end, "text": u.text, **({"audio": u.audio} if u.audio else {})}
                for u in self.utterances
            ],
            "rate_hz": self.rate_hz,
            "joint_names": list(JOINT_NAMES),
            "joints": [[float(v) for v in row] for row in self.joints],
            "usable": self.usable,
            "unusable_reason": self.unusable_reason,
            "labels": {
                "speech": None if self.speech_label is None else self.speech_label.value,
                "movement": None if self.movement_label is None else self.movement_label.value,
            },
        }

    @classmethod
    def from_dict(
        cls, data: dict[str, Any], *, file: str | None = None, record: int | str | None = None
    ) -> Demonstration:
        """Build a demonstration from :meth:`to_dict` output, checking every value.

        Optional fields take their defaults: ``rate_hz`` 30, ``joint_names``
        :data:`JOINT_NAMES`, ``usable`` true, ``unusable_reason`` and ``labels``
        null, ``utterances`` none.

        Raises
        ------
        DemonstrationError
            Naming ``file``, ``record`` and the field that is missing or wrong.
        """

        def fail(message: str, field_name: str | None) -> DemonstrationError:
            return DemonstrationError(message, file=file, record=record, field=field_name)

        if not isinstance(data, dict):
            raise fail(f"expected an object, got {type(data).__name__}", None)
        sc = _mapping(data, "scenario", fail)
        names = data.get("joint_names", list(JOINT_NAMES))
        if not isinstance(names, (list, tuple)) or list(names) != list(JOINT_NAMES):
            raise fail(f"expected joint names {list(JOINT_NAMES)}, got {names!r}", "joint_names")
        if "joints" not in data:
            raise fail("missing required field", "joints")
        joints = validate_joints(data["joints"], fail)
        rate = validate_rate(data.get("rate_hz", FRAME_RATE_HZ), len(joints), fail)
        usable = data.get("usable", True)
        if not isinstance(usable, bool):
            raise fail(f"expected true or false, got {usable!r}", "usable")
        reason = data.get("unusable_reason")
        if reason is not None and not isinstance(reason, str):
            raise fail(f"expected a string or null, got {reason!r}", "unusable_reason")
        if reason is not None:
            unicode_text(reason, "unusable_reason", fail)
        labels = data.get("labels") or {}
        if not isinstance(labels, dict):
            raise fail(f"expected an object or null, got {labels!r}", "labels")
        number = data.get("number")
        if "number" not in data:
            raise fail("missing required field", "number")
        if not isinstance(number, int) or isinstance(number, bool):
            raise fail(f"expected an integer, got {number!r}", "number")
        utterances_data = data.get("utterances", [])
        if not isinstance(utterances_data, list):
            raise fail(f"expected a list, got {utterances_data!r}", "utterances")
        return cls(
            id=_string(data, "id", "id", fail),
            demonstrator=_string(data, "demonstrator", "demonstrator", fail),
            activity=_string(data, "activity", "activity", fail),
            number=number,
            behavior=_string(data, "behavior", "behavior", fail),
            step=_string(sc, "step", "scenario.step", fail),
            functioning=_vocabulary(FunctioningState, sc, "functioning", "scenario.functioning", fail),
            activity_state=_vocabulary(ActivityState, sc, "activity", "scenario.activity", fail),
            utterances=tuple(_utterance(u, i, fail) for i, u in enumerate(utterances_data)),
            joints=joints,
            rate_hz=float(rate),
            usable=usable,
            unusable_reason=reason,
            speech_label=_vocabulary(SpeechLabel, labels, "speech", "labels.speech", fail, optional=True),
            movement_label=_vocabulary(MovementLabel, labels, "movement", "labels.movement", fail, optional=True),
        )


def _is_number(value: Any) -> bool:
    # bool is an int subclass; JSON true is not a number of seconds or a frame rate.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _mapping(data: dict[str, Any], key: str, fail) -> dict[str, Any]:
    if key not in data:
        raise fail("missing required field", key)
    if not isinstance(data[key], dict):
        raise fail(f"expected an object, got {data[key]!r}", key)
    return data[key]


def unicode_text(value: str, where: str, fail) -> str:
    """``value`` if it can be stored as UTF-8 (by a file or any database); lone surrogates cannot."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise fail("the string is not valid Unicode text", where) from None
    return value


def _string(data: dict[str, Any], key: str, where: str, fail) -> str:
    if key not in data:
        raise fail("missing required field", where)
    return validate_name(data[key], where, fail)


def validate_name(value: Any, where: str, fail) -> str:
    """``value`` if it is a name or an id a demonstration may hold (its id, demonstrator, activity,
    behavior, step): 1 to :data:`MAX_NAME` characters, each printable (:func:`~assistlearn._text.name_problem`)."""
    if not isinstance(value, str) or not value:
        raise fail(f"expected a non-empty string, got {excerpt(value)}", where)
    if len(value) > MAX_NAME:
        raise fail(f"expected 1 to {MAX_NAME} characters, got {len(value)}", where)
    problem = name_problem(value)
    if problem is not None:
        raise fail(problem, where)
    return value


def _vocabulary(kind, data: dict[str, Any], key: str, where: str, fail, optional: bool = False):
    if key not in data or (optional and data[key] is None):
        if optional:
            return None
        raise fail("missing required field", where)
    try:
        return kind.parse(data[key])
    except (ValueError, TypeError) as exc:
        raise fail(str(exc), where) from None


def _utterance(u: Any, i: int, fail) -> Utterance:
    where = f"utterances.{i}"
    if not isinstance(u, dict):
        raise fail(f"expected an object, got {u!r}", where)
    text = u.get("text")
    if not isinstance(text, str):
        raise fail(f"expected a string, got {text!r}", f"{where}.text")
    unicode_text(text, f"{where}.text", fail)
    for key in ("start", "end"):
        value = u.get(key)
        if not _is_number(value) or not math.isfinite(value) or value < 0:
            raise fail(f"expected a finite, non-negative number of seconds, got {value!r}", f"{where}.{key}")
    if u["end"] < u["start"]:
        raise fail(f"end {u['end']} is before start {u['start']}", f"{where}.end")
    audio = u.get("audio")
    if audio is not None and not isinstance(audio, str):
        raise fail(f"expected a path string or null, got {audio!r}", f"{where}.audio")
    if audio is not None:
        unicode_text(audio, f"{where}.audio", fail)
    return Utterance(float(u["start"]), float(u["end"]), text, audio)


def validate_joints(value: Any, fail) -> np.ndarray:
    """Check a joint-angle track: a non-empty ``(n_frames, 6)`` array of finite radians."""
    if isinstance(value, (list, tuple)) and any(
        isinstance(v, bool) or isinstance(v, str) for row in value if isinstance(row, (list, tuple)) for v in row
    ):
        # NumPy would quietly turn true into 1.0 (and "1" into 1.0): not angles.
        raise fail("expected a list of frames of 6 numbers", "joints")
    if isinstance(value, np.ndarray) and value.dtype.kind not in "iuf":
        raise fail(f"expected numbers, got an array of {value.dtype}", "joints")
    try:
        joints = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise fail("expected a list of frames of 6 numbers", "joints") from None
    if joints.ndim != 2 or joints.shape[1] != len(JOINT_NAMES) or joints.shape[0] == 0:
        raise fail(f"expected shape (n_frames, {len(JOINT_NAMES)}), got {joints.shape}", "joints")
    bad = np.argwhere(~np.isfinite(joints))
    if len(bad):
        frame, col = bad[0]
        raise fail(f"frame {frame} has a non-finite angle", f"joints.{frame}.{JOINT_NAMES[col]}")
    joints.setflags(write=False)
    return joints


def is_real(value: Any) -> bool:
    """A real number, Python's or NumPy's (not a bool: JSON true is no number)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def validate_rate(value: Any, n_frames: int, fail) -> float:
    """Check a joint track's frame rate: a number of hertz in [:data:`MIN_RATE_HZ`, :data:`MAX_RATE_HZ`],
    the ``n_frames`` frames lasting at most :data:`MAX_DURATION_S`; ``fail(message, "rate_hz")`` builds the error."""
    if not is_real(value):
        raise fail(f"expected a frame rate in Hz, got {value!r}", "rate_hz")
    if not (math.isfinite(value) and MIN_RATE_HZ <= value <= MAX_RATE_HZ):
        raise fail(f"expected a frame rate of {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz (a skeleton tracker's), "
                   f"got {value:g}", "rate_hz")
    if n_frames / value > MAX_DURATION_S:
        raise fail(f"{n_frames} frames at {value:g} Hz last {n_frames / value / 3600:.1f} h, more than "
                   f"{MAX_DURATION_S / 3600:g} h", "rate_hz")
    return float(value)


LIMIT_TOLERANCE = 1e-6
"""Radians past a joint limit still taken as at it: angles written as text, or clipped in float32,
land a rounding error beyond it."""


def beyond_limits(joints: np.ndarray, fail) -> list[DemonstrationError]:
    """One warning per joint whose angles go beyond Casper's limits (past :data:`LIMIT_TOLERANCE`),
    naming its first such frame, made by ``fail(message, field)`` and returned, not raised.

    A warning, not an error: retargeting clamps to the limits, and the robot clamps what it is
    given before it moves (:func:`~assistlearn.robot.interface.prepare_trajectory`), so such a
    demonstration is shown clipped; but the file was not made by retargeting (another angle
    convention, degrees?), and its movement labels are measured on the angles as written."""
    out = []
    for col, name in enumerate(JOINT_NAMES):
        lo, hi = ARM_JOINT_LIMITS[name]
        angles = joints[:, col]
        bad = np.flatnonzero((angles < lo - LIMIT_TOLERANCE) | (angles > hi + LIMIT_TOLERANCE))
        if len(bad):
            frame = int(bad[0])
            more = f" (and {len(bad) - 1} more frame{'s' if len(bad) > 2 else ''})" if len(bad) > 1 else ""
            out.append(fail(f"frame {frame}: {angles[frame]:.4g} rad is beyond Casper's limits "
                            f"[{lo:.4g}, {hi:.4g}]{more}; the robot clips it", f"joints.{frame}.{name}"))
    return out
