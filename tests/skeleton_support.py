"""Skeleton frames in the sensor frame built from arm directions, and skeleton CSVs of them, shared by
the retargeting, skeleton CSV and skeleton ingestion tests."""

from __future__ import annotations

import math

import numpy as np

PI = math.pi
# Directions in the sensor frame (x to the sensor's right, y up, z away from it) for a
# demonstrator facing the sensor: their front is -z, their left is +x.
DOWN, UP = np.array([0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.0])
FORWARD, BACK = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])
LEFT, RIGHT = np.array([1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])
TORSO = np.array([0.1, 0.2, 2.0])


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def frame_from_positions(torso, left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow, right_hand):
    """One tracker frame as ``{joint: position}``."""
    names = ("torso", "left_shoulder", "left_elbow", "left_hand", "right_shoulder", "right_elbow", "right_hand")
    values = (torso, left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow, right_hand)
    return {n: np.asarray(v, dtype=np.float64) for n, v in zip(names, values)}


def pose(left=(DOWN, DOWN), right=(DOWN, DOWN), torso=TORSO, lengths=(0.3, 0.25), half_width=0.18, turn=0.0):
    """A frame from (upper arm, forearm) directions per arm, turned by ``turn`` rad about the vertical."""
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    torso = np.asarray(torso, dtype=np.float64)
    joints = []
    for side, (upper, fore) in ((1, left), (-1, right)):
        shoulder = np.array([side * half_width, 0.45, 0.0])
        elbow = shoulder + lengths[0] * unit(upper)
        joints += [shoulder, elbow, elbow + lengths[1] * unit(fore)]
    return frame_from_positions(torso, *(torso + rot @ p for p in joints))


def write_csv(path, frames, *, times=None, extra=True, shuffle=None, header="frame,joint,x,y,z"):
    """A long-format CSV of ``frames`` (a list of frame dicts; None = frame not written)."""
    header = header + (",time" if times is not None else "")
    lines = []
    for i, frame in enumerate(frames):
        if frame is None:
            continue
        items = dict(frame)
        if extra:
            items["head"] = items["torso"] + np.array([0.0, 0.7, 0.0])
        for joint, (x, y, z) in items.items():
            t = f",{times[i]:.6f}" if times is not None else ""
            lines.append(f"{i},{joint},{float(x)!r},{float(y)!r},{float(z)!r}{t}")
    if shuffle is not None:
        shuffle.shuffle(lines)
    path.write_text("\n".join([header, *lines]) + "\n", encoding="utf-8")
    return path


def raising(n, *, start=0.2, stop=1.4):
    """Frames raising the left arm forward at a constant rate: shoulder angle linear in time."""
    out = []
    for theta in np.linspace(start, stop, n):
        upper = np.array([0.0, -math.cos(theta), -math.sin(theta)])
        out.append(pose(left=(upper, upper + FORWARD), right=(DOWN, FORWARD)))
    return out


def stack(frames):
    return {k: np.stack([f[k] for f in frames]) for k in frames[0]}


GOOD = "frame,joint,x,y,z\n" + "".join(
    f"0,{j},{p[0]},{p[1]},{p[2]}\n" for j, p in pose().items()
)

