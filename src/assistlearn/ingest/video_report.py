"""What MediaPipe saw of each arm joint in a video, and what to do about what it did not see.

:func:`.video.pose_from_frames` returns a :class:`VideoPoses`: the poses written
to the skeleton CSV, and per frame and arm joint a :class:`JointStatus` and
MediaPipe's ``visibility``. Its :meth:`~VideoPoses.report` gives, per joint, the
share of frames in which it was seen, estimated (MediaPipe's guess kept for a
joint it could not see) and lost, with advice on filming or on the settings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from .retarget import ARM_SKELETON_JOINTS

__all__ = ["ARM_JOINTS", "SHOULDERS", "FramePose", "JointStatus", "VideoPoses"]

Position = tuple[float, float, float]
FramePose = dict[str, "Position | None"]

ARM_JOINTS = ARM_SKELETON_JOINTS
"""The six joints reported on (the retargeting's)."""
SHOULDERS = ("left_shoulder", "right_shoulder")
"""Joints that must be seen: they set the body frame of both arms."""


class JointStatus(Enum):
    """How MediaPipe saw an arm joint in one frame."""

    SEEN = "seen"
    """Visibility at least ``min_visibility``: a measured position."""
    OCCLUDED = "occluded"
    """In the picture but less visible: hidden (behind an object, the other arm) or blurred."""
    OFF_FRAME = "off_frame"
    """Outside the picture (MediaPipe still places it, from the rest of the body)."""
    NO_PERSON = "no_person"
    """No person detected in the frame."""


_ESTIMABLE = (JointStatus.OCCLUDED.value, JointStatus.OFF_FRAME.value)


def _percent(share: float) -> str:
    return f"{share:.0%}"


@dataclass(frozen=True, eq=False)
class VideoPoses:
    """The skeleton joints of a video's frames, with how well each arm joint was seen."""

    poses: tuple[FramePose, ...] = field(repr=False)
    """Per frame ``{joint: (x, y, z) or None}`` for :data:`.video.VIDEO_JOINTS`; None is written as missing."""
    status: np.ndarray = field(repr=False)
    """``(n, 6)`` :class:`JointStatus` values (strings), columns :data:`ARM_JOINTS`."""
    visibility: np.ndarray = field(repr=False)
    """``(n, 6)`` MediaPipe's visibility, 0-1, NaN in frames with no person."""
    min_visibility: float
    keep_estimated: bool
    """Whether elbows and wrists MediaPipe could not see keep its estimate (else they are missing)."""

    @property
    def n_frames(self) -> int:
        return len(self.poses)

    def _shares(self, joint: str) -> dict[str, float]:
        k = ARM_JOINTS.index(joint)
        n = max(self.n_frames, 1)
        status = self.status[:, k] if self.n_frames else np.array([], dtype=str)
        written = np.array([p.get(joint) is not None for p in self.poses], dtype=bool)
        estimable = np.isin(status, _ESTIMABLE)
        return {
            "seen": float((status == JointStatus.SEEN.value).sum() / n),
            "estimated": float((written & estimable).sum() / n),
            "lost": float((~written).sum() / n),
            "occluded": float((status == JointStatus.OCCLUDED.value).sum() / n),
            "off_frame": float((status == JointStatus.OFF_FRAME.value).sum() / n),
        }

    def report(self) -> dict[str, Any]:
        """Per arm joint the share of frames seen, estimated and lost (and occluded, off the picture), and advice."""
        no_person = int((self.status[:, 0] == JointStatus.NO_PERSON.value).sum()) if self.n_frames else 0
        return {
            "n_frames": self.n_frames,
            "no_person_frames": no_person,
            "settings": {"min_visibility": self.min_visibility, "keep_estimated": self.keep_estimated},
            "joints": {joint: self._shares(joint) for joint in ARM_JOINTS},
            "advice": self.advice(),
        }

    def advice(self) -> list[str]:
        """What was not seen, and what to do: film differently, or change ``min_visibility``/``keep_estimated``."""
        if not self.n_frames:
            return []
        shares = {joint: self._shares(joint) for joint in ARM_JOINTS}
        v = f"{self.min_visibility:g}"
        out = []
        no_person = float((self.status[:, 0] == JointStatus.NO_PERSON.value).mean())
        if no_person:
            out.append(f"no person found in {_percent(no_person)} of frames: keep the demonstrator in the picture, "
                       "facing the camera")
        shoulders = max(shares[j]["lost"] for j in SHOULDERS) - no_person
        if shoulders > 1e-12:
            out.append(f"the shoulders were not clearly seen (visibility below {v}) in {_percent(shoulders)} of "
                       "frames, which are lost: film the demonstrator from the front, both shoulders in the picture, "
                       "or lower min_visibility (--min-visibility)")
        limbs = [j for j in ARM_JOINTS if j not in SHOULDERS]
        estimated = [f"{j} {_percent(shares[j]['estimated'])}" for j in limbs if shares[j]["estimated"]]
        if estimated:
            off = max(shares[j]["off_frame"] for j in limbs)
            hidden = max(shares[j]["occluded"] for j in limbs)
            where = []
            if off:
                where.append(f"off the picture in up to {_percent(off)} of frames: step back or aim the camera lower")
            if hidden:
                where.append(f"hidden in up to {_percent(hidden)}: keep them clear of objects")
            out.append(f"MediaPipe could not see (visibility below {v}) and estimated {', '.join(estimated)} of "
                       f"frames; those arm angles are its guess: film the hands in the picture ({'; '.join(where)}), "
                       "or count them as lost (keep_estimated=False, --drop-estimated)")
        dropped = {j: shares[j]["lost"] - no_person for j in limbs}
        lost = [f"{j} {_percent(share)}" for j, share in dropped.items() if share > 1e-12]
        if lost:
            out.append(f"lost (visibility below {v}): {', '.join(lost)} of frames: film the hands in the picture, "
                       "lower min_visibility (--min-visibility), or keep MediaPipe's estimates "
                       "(keep_estimated=True, --keep-estimated)")
        return out
