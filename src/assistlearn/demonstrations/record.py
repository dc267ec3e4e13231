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

from ..errors import DemonstrationError
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel

ARMS = ("left", "right")
ARM_JOINTS = ("shoulder", "elbow_pitch", "elbow_yaw")
JOINT_NAMES = tuple(f"{arm}_{joint}" for arm in ARMS for joint in ARM_JOINTS)
"""Columns of :attr:`Demonstration.joints`: both 3-DOF arms of Casper, radians."""
FRAME_RATE_HZ = 30.0
"""The skeleton tracker's rate in the paper."""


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
    def from_dict(cls, data: dict[str, Any], *, file: str | None = None, record: int | str | None = None) -> Demonstration:
        """Build a demonstration from :meth:`to_dict` output, checking values.

        Raises
        ------
        DemonstrationError
            Naming ``file``, ``record`` and the field that is wrong.
        """

        def fail(message: str, field_name: str) -> DemonstrationError:
            return DemonstrationError(message, file=file, record=record, field=field_name)

        try:
            sc = data["scenario"]
            functioning = FunctioningState.parse(sc["functioning"])
        except KeyError as exc:
            raise fail("missing required field", f"scenario.{exc.args[0]}" if "scenario" in data else "scenario") from None
        except ValueError as exc:
            raise fail(str(exc), "scenario.functioning") from None
        try:
            activity_state = ActivityState.parse(sc["activity"])
        except KeyError:
            raise fail("missing required field", "scenario.activity") from None
        except ValueError as exc:
            raise fail(str(exc), "scenario.activity") from None
        names = data.get("joint_names", list(JOINT_NAMES))
        if list(names) != list(JOINT_NAMES):
            raise fail(f"expected joint names {list(JOINT_NAMES)}, got {names}", "joint_names")
        joints = validate_joints(data.get("joints"), fail)
        labels = data.get("labels") or {}
        try:
            speech = None if labels.get("speech") is None else SpeechLabel.parse(labels["speech"])
        except ValueError as exc:
            raise fail(str(exc), "labels.speech") from None
        try:
            movement = None if labels.get("movement") is None else MovementLabel.parse(labels["movement"])
        except ValueError as exc:
            raise fail(str(exc), "labels.movement") from None
        utterances = []
        for i, u in enumerate(data.get("utterances", ())):
            start, end = u.get("start"), u.get("end")
            if not isinstance(u.get("text"), str):
                raise fail("expected a string", f"utterances.{i}.text")
            for key, value in (("start", start), ("end", end)):
                if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                    raise fail(f"expected a finite number of seconds, got {value!r}", f"utterances.{i}.{key}")
            if end < start:
                raise fail(f"end {end} is before start {start}", f"utterances.{i}.end")
            utterances.append(Utterance(float(start), float(end), u["text"], u.get("audio")))
        return cls(
            id=str(data["id"]),
            demonstrator=str(data["demonstrator"]),
            activity=str(data["activity"]),
            number=int(data["number"]),
            behavior=str(data["behavior"]),
            step=str(sc["step"]),
            functioning=functioning,
            activity_state=activity_state,
            utterances=tuple(utterances),
            joints=joints,
            rate_hz=float(data.get("rate_hz", FRAME_RATE_HZ)),
            usable=bool(data.get("usable", True)),
            unusable_reason=data.get("unusable_reason"),
            speech_label=speech,
            movement_label=movement,
        )


def validate_joints(value: Any, fail) -> np.ndarray:
    """Check a joint-angle track: a non-empty ``(n_frames, 6)`` array of finite radians."""
    try:
        joints = np.asarray(value, dtype=np.float64)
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
