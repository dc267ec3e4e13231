"""Movement activity labels from arm joint angles (paper, "Gesture Labeling", Eqs 4-5).

Reading of the paper's notation: Eq. 4 collects, for every arm ``a``, every
joint ``p`` of that arm and every frame ``t``, the change ``|theta^{t-1}_{a,p} -
theta^t_{a,p}|``; Eq. 5 averages them, "the average change in all arm angles
... over the entire interaction". So the movement activity of a demonstration is

    l_ma = 1 / ((T - 1) J)  sum_{t=1}^{T-1} sum_{j=1}^{J} |theta_j^t - theta_j^{t-1}|

over ``J = 6`` arm joints (both arms' shoulder, elbow pitch, elbow yaw) and ``T``
frames, in radians per frame of the paper's 30 Hz Kinect: a track recorded at another
rate is scaled by ``rate / 30``, so that one movement at one speed has one activity
whatever the recorder's rate (per frame, a 60 Hz track of a swing read half as active
as the same swing at 30 Hz). At 30 Hz, the rate of the simulated study and of the
paper, nothing changes. Eq. 5's ``J`` ("the sum of all arm joints") is read
as the count of joint-frame changes, so that the value is a mean and does not
grow with the length of a demonstration. It is linear in the motion: scaling a
track's motion by ``k`` scales its activity by ``k``.

The paper does not say where "high", "medium" and "low" begin; it reports the
split it got (Table 4: 11.59% high, 48.07% medium, 40.34% low). Here the cut
points are :class:`MovementThresholds`, by default the tertiles of the usable
demonstrations in the repository (a third each), so that every movement level
has demonstrations to imitate. ``PAPER_QUANTILES`` gives the paper's split
instead, and cut points can be set by hand in radians per frame.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..demonstrations.record import FRAME_RATE_HZ
from ..states import MovementLabel

TERTILES = (1 / 3, 2 / 3)
"""Default quantiles of the cut points: a third of the demonstrations per level."""
PAPER_QUANTILES = (0.4034, 0.4034 + 0.4807)
"""Quantiles that reproduce Table 4's split (40.34% low, 48.07% medium, 11.59% high)."""

SETTLED_PER_LEVEL = 5
"""Demonstrations each movement level needs before a repository keeps its cut points
(:func:`settled`): each cut point then has at least five demonstrations on either side.
Cut points of fewer, or of movements that hardly differ (still recordings, one web upload,
a first teaching run of one recording per behavior), would label every later movement
high, or none medium."""


def _is_finite_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and math.isfinite(v)


def movement_activity(joints: Any, rate_hz: float = FRAME_RATE_HZ) -> float:
    """Mean absolute frame-to-frame change of all arm joint angles (Eqs 4-5), at 30 Hz.

    Parameters
    ----------
    joints
        Array-like of shape ``(n_frames, n_joints)`` in radians; ``n_frames >= 2``.
    rate_hz
        The track's frame rate (a demonstration's ``rate_hz``).

    Returns
    -------
    float
        Radians per frame of 30 Hz (:data:`~assistlearn.demonstrations.record.FRAME_RATE_HZ`;
        multiply by 30 for radians per second).

    Raises
    ------
    ValueError
        If the track is not 2-D, has fewer than 2 frames, or is not finite.
    """
    a = np.asarray(joints, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] < 2 or a.shape[1] < 1:
        raise ValueError(f"expected joint angles of shape (n_frames >= 2, n_joints), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("joint angles must be finite")
    return float(np.abs(np.diff(a, axis=0)).mean() * (rate_hz / FRAME_RATE_HZ))


@dataclass(frozen=True)
class MovementThresholds:
    """Cut points of the movement levels, in radians per frame.

    A value ``v`` is low if ``v <= low``, high if ``v > high``, otherwise medium.
    """

    low: float
    """The largest value labeled low."""
    high: float
    """The largest value labeled medium; anything above is high."""

    def __post_init__(self) -> None:
        for name in ("low", "high"):
            v = getattr(self, name)
            if not _is_finite_number(v):
                raise ValueError(f"MovementThresholds.{name} must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not 0.0 <= self.low <= self.high:
            raise ValueError(f"expected 0 <= low <= high, got low={self.low}, high={self.high}")

    @classmethod
    def from_values(cls, values: Iterable[float], quantiles: tuple[float, float] = TERTILES) -> MovementThresholds:
        """Cut points at two quantiles of movement activities (linear interpolation).

        Parameters
        ----------
        values
            Movement activities of the repository's demonstrations, e.g. from
            :func:`movement_activity`.
        quantiles
            ``(q_low, q_high)`` with ``0 < q_low <= q_high < 1``: the shares of
            demonstrations at or below the low and the medium cut point.
            :data:`TERTILES` by default; :data:`PAPER_QUANTILES` for Table 4's split.

        Raises
        ------
        ValueError
            If there is no value, a value is not finite or negative, or the
            quantiles are out of order.
        """
        v = np.asarray(list(values), dtype=np.float64)
        if v.size == 0:
            raise ValueError("no movement values to compute thresholds from")
        if not np.isfinite(v).all() or (v < 0).any():
            raise ValueError("movement values must be finite and non-negative")
        q_low, q_high = quantiles
        if not 0.0 < q_low <= q_high < 1.0:
            raise ValueError(f"expected quantiles 0 < q_low <= q_high < 1, got {quantiles!r}")
        low, high = np.quantile(v, [q_low, q_high])
        return cls(float(low), float(high))

    def to_dict(self) -> dict[str, float]:
        """``{"low": ..., "high": ...}``."""
        return {"low": self.low, "high": self.high}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MovementThresholds:
        """Inverse of :meth:`to_dict`; ``ValueError`` if a cut point is missing or bad."""
        try:
            return cls(data["low"], data["high"])
        except (KeyError, TypeError):
            raise ValueError(f"expected a mapping with 'low' and 'high', got {data!r}") from None


def settled(labels: Iterable[MovementLabel | None]) -> bool:
    """Whether cut points that gave ``labels`` (of a repository's demonstrations) are to be kept:
    every level holds at least :data:`SETTLED_PER_LEVEL` of them."""
    counts = Counter(label for label in labels if label is not None)
    return all(counts[level] >= SETTLED_PER_LEVEL for level in MovementLabel)


def label_movement(value: float, thresholds: MovementThresholds) -> MovementLabel:
    """The movement level of a movement activity value.

    Raises
    ------
    ValueError
        If ``value`` is not a finite number.
    """
    if not _is_finite_number(value):
        raise ValueError(f"expected a finite movement activity, got {value!r}")
    if value <= thresholds.low:
        return MovementLabel.LOW
    if value > thresholds.high:
        return MovementLabel.HIGH
    return MovementLabel.MEDIUM
