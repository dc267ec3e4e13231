"""Demonstration records, their JSON Lines format, and the simulated demonstration study."""

from .record import ARM_JOINTS, ARMS, FRAME_RATE_HZ, JOINT_NAMES, Demonstration, Utterance

__all__ = ["ARMS", "ARM_JOINTS", "FRAME_RATE_HZ", "JOINT_NAMES", "Demonstration", "Utterance"]
