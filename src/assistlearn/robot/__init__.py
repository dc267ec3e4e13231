"""The robot side: Casper's model, one interface, four backends, and displaying a behavior.

- :mod:`.model`: joints, limits, segment lengths, forward kinematics, facial expressions;
- :mod:`.interface`: the :class:`Robot` interface and :func:`prepare_trajectory`;
- :mod:`.backends`: ``console``, ``audio`` (espeak-ng), ``sim`` (animated GIF),
  ``rosbag`` (ROS 2 bag), by name with :func:`make_robot`;
- :mod:`.display`: whose words and whose gesture to imitate (:class:`Choice`), and :func:`display`.
"""

from __future__ import annotations

from typing import Any

from .backends import BACKENDS, make_robot
from .display import Choice, DemonstrationChooser, choose_demonstration, display
from .interface import Robot, RobotError, Trajectory, prepare_trajectory, speaking_time
from .model import (
    ARM_JOINT_NAMES,
    JOINT_LIMITS,
    NECK_JOINT_NAMES,
    ROBOT_JOINT_NAMES,
    Expression,
    arm_directions,
    arm_points,
)

__all__ = [
    "ARM_JOINT_NAMES",
    "BACKENDS",
    "JOINT_LIMITS",
    "NECK_JOINT_NAMES",
    "ROBOT_JOINT_NAMES",
    "AudioRobot",
    "Choice",
    "ConsoleRobot",
    "DemonstrationChooser",
    "Expression",
    "Robot",
    "RobotError",
    "RosbagRobot",
    "SimRobot",
    "Trajectory",
    "arm_directions",
    "arm_points",
    "choose_demonstration",
    "display",
    "make_robot",
    "prepare_trajectory",
    "speaking_time",
]


def __getattr__(name: str) -> Any:
    # The backend classes load on first use (matplotlib, rosbags).
    from . import backends

    return getattr(backends, name)
