"""Arm poses in an Azure Kinect camera's frame and the arm angles they must give, shared by the
Kinect and ROS4HRI importer tests."""

from __future__ import annotations

import math

PI = math.pi
# Directions in the camera's frame for a demonstrator facing it (their left is the camera's right).
DOWN, UP = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)
FORWARD = (0.0, 0.0, -1.0)  # towards the camera
LEFT, RIGHT = (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)  # the demonstrator's left and right

POSES = {
    # name: ((upper arm, forearm) directions, (shoulder, elbow pitch, elbow yaw))
    "arm down": ((DOWN, DOWN), (0, 0, 0)),
    "arm forward": ((FORWARD, FORWARD), (PI / 2, 0, 0)),
    "forearm forward": ((DOWN, FORWARD), (0, PI / 2, 0)),
    "straight up": ((UP, UP), (PI, 0, 0)),
    "forearm to the demonstrator's left": ((DOWN, LEFT), (0, PI / 2, PI / 2)),
    "forearm to the demonstrator's right": ((DOWN, RIGHT), (0, PI / 2, -PI / 2)),
}
