"""A robot that records its commands as a ROS 2 bag of standard messages.

Played back with ``ros2 bag play``, the bag drives a robot whose controllers
listen on these topics (``namespace`` ``/casper`` by default):

- ``/casper/arm_controller/joint_trajectory``, ``trajectory_msgs/msg/JointTrajectory``:
  one per :meth:`~Robot.play`, the six arm joints;
- ``/casper/head_controller/joint_trajectory``, the same type: one per nod or
  shake, the two neck joints;
- ``/casper/speech``, ``std_msgs/msg/String``: one per utterance;
- ``/casper/face/expression``, ``std_msgs/msg/String``: the expression's value
  (``"happy"``);
- ``/casper/tablet/text``, ``std_msgs/msg/String``: the tablet's text.

A trajectory message has one point per frame, positions only (radians, in
``joint_names`` order), ``time_from_start`` ``i / rate``, and a zero header
stamp: "start on receipt", as ``joint_trajectory_controller`` reads it. Every
message is stamped in the bag at the robot time its command starts, from
``start_time_ns``; speech at the time it is commanded (the robot's speech node
is expected to queue utterances, as :class:`~assistlearn.robot.interface.Robot`
does). The bag is rosbag2 format version 8 (``sqlite3`` or ``mcap`` storage),
the format of ROS 2 Iron, read by Iron and later (Humble's rosbag2 reads older
versions only, which ``rosbags`` does not write: see docs/robot.md for the
``ros2 bag reindex`` route); the message definitions
are from the ``rosbags`` type store of ``distro`` (these three types are the
same in Humble and Jazzy).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError
from rosbags.typesys import Stores, get_typestore

from ..._files import make_private, private_folder, read_yaml_text
from ..._syntax import parse_yaml
from ..interface import Robot, RobotError, Trajectory
from ..model import Expression

DISTROS = {"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}
STORAGES = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
STRING = "std_msgs/msg/String"
TOPICS = {
    "arms": ("arm_controller/joint_trajectory", TRAJECTORY),
    "head": ("head_controller/joint_trajectory", TRAJECTORY),
    "speech": ("speech", STRING),
    "expression": ("face/expression", STRING),
    "tablet": ("tablet/text", STRING),
}
"""What -> (topic under the namespace, message type)."""


def _replay_bag(path: Path, topics: set[str]) -> bool:
    """Whether the folder ``path`` holds only a bag of exactly ``topics``: its ``metadata.yaml`` and
    storage files, as :class:`RosbagRobot` writes them."""
    if any(p.is_symlink() or not p.is_file() or (p.name != "metadata.yaml" and p.suffix not in (".db3", ".mcap"))
           for p in path.iterdir()):
        return False
    try:
        info = parse_yaml(read_yaml_text(path / "metadata.yaml", error=RobotError))["rosbag2_bagfile_information"]
        found = {t["topic_metadata"]["name"] for t in info["topics_with_message_count"]}
    except (RobotError, yaml.YAMLError, TypeError, KeyError):
        return False
    return found == topics


class RosbagRobot(Robot):
    """Record the session as a ROS 2 bag (module docstring).

    Parameters
    ----------
    path
        The bag's folder. One there already is replaced if it is a bag this backend wrote with the
        same topics (a replay shown again, as ``teach`` does after a redo or skip); anything else
        there is refused.
    distro
        ``"jazzy"`` or ``"humble"``: the message definitions to store.
    storage
        ``"sqlite3"`` (read by every ROS 2 release) or ``"mcap"`` (Jazzy's default).
    namespace
        Prefix of every topic.
    start_time_ns
        Bag time of robot time 0, nanoseconds since the epoch; ``None`` for now.
    **options
        :class:`~assistlearn.robot.interface.Robot`'s.
    """

    def __init__(self, path: str | Path, *, distro: str = "jazzy", storage: str = "sqlite3",
                 namespace: str = "/casper", start_time_ns: int | None = None, **options) -> None:
        super().__init__(**options)
        if distro not in DISTROS:
            raise ValueError(f"unknown ROS 2 distro {distro!r} (choose from {', '.join(DISTROS)})")
        if storage not in STORAGES:
            raise ValueError(f"unknown bag storage {storage!r} (choose from {', '.join(STORAGES)})")
        self.path = Path(path)
        self.namespace = "/" + namespace.strip("/") if namespace.strip("/") else ""
        self.start_time_ns = time.time_ns() if start_time_ns is None else int(start_time_ns)
        self.typestore = get_typestore(DISTROS[distro])
        self._types = self.typestore.types
        self.topics = {what: f"{self.namespace}/{topic}" for what, (topic, _) in TOPICS.items()}
        private_folder(self.path.parent)
        if self.path.is_dir() and not self.path.is_symlink() and _replay_bag(self.path, set(self.topics.values())):
            shutil.rmtree(self.path)
        if self.path.exists() or self.path.is_symlink():
            raise RobotError("exists already, and is not a bag this robot wrote: not overwritten", file=self.path)
        try:
            self._writer = Writer(self.path, version=8, storage_plugin=STORAGES[storage])
            self._writer.open()
        except WriterError as exc:
            raise RobotError(str(exc), file=self.path) from None
        make_private(self.path)  # a resident's session: closed to others before a message is written
        self._connections = {
            what: self._writer.add_connection(self.topics[what], msgtype, typestore=self.typestore)
            for what, (_, msgtype) in TOPICS.items()
        }

    def _write(self, what: str, message, start: float) -> None:
        msgtype = TOPICS[what][1]
        stamp = self.start_time_ns + round(start * 1e9)
        self._writer.write(self._connections[what], stamp, self.typestore.serialize_cdr(message, msgtype))

    def _string(self, text: str):
        return self._types[STRING](data=text)

    def _trajectory(self, trajectory: Trajectory):
        t = self._types
        empty = np.zeros(0, dtype=np.float64)
        points = []
        for i, row in enumerate(trajectory.joints):
            ns = round(i * 1e9 / trajectory.rate_hz)
            points.append(t["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.array(row, dtype=np.float64), velocities=empty, accelerations=empty, effort=empty,
                time_from_start=t["builtin_interfaces/msg/Duration"](sec=ns // 10**9, nanosec=ns % 10**9)))
        header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
        return t[TRAJECTORY](header=header, joint_names=list(trajectory.names), points=points)

    @property
    def output(self) -> Path:
        """The bag folder this robot writes."""
        return self.path

    def _say(self, text: str, when: float, start: float) -> None:
        self._write("speech", self._string(text), when)

    def _play(self, trajectory: Trajectory, start: float) -> None:
        self._write("arms", self._trajectory(trajectory), start)

    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        self._write("head", self._trajectory(trajectory), start)

    def _express(self, expression: Expression, start: float) -> None:
        self._write("expression", self._string(expression.value), start)

    def _show(self, text: str, start: float) -> None:
        self._write("tablet", self._string(text), start)

    def _close(self) -> None:
        self._writer.close()
        make_private(self.path)
