"""Recording sessions built on disk for the tests: a skeleton track (CSV or Azure Kinect JSON),
a transcript and a scenario, as ``assistlearn ingest session`` reads them; and sessions whose skeleton
is the example ROS 2 bag (``examples/recording/``, ROS4HRI TF frames), as its folder or zipped."""

from __future__ import annotations

import csv
import json
import shutil
import zipfile
from pathlib import Path

import numpy as np


def skeleton_frames(n: int = 45, wave: float = 0.0):
    """``{joint: xyz}`` per frame: a demonstrator facing the sensor, right forearm swinging forward by ``wave`` m."""
    for f in range(n):
        swing = wave * np.sin(f / 4)
        yield {
            "torso": (0.0, 0.0, 2.0),
            "left_shoulder": (0.2, 0.3, 2.0), "left_elbow": (0.2, 0.0, 2.0), "left_hand": (0.2, -0.3, 2.0),
            "right_shoulder": (-0.2, 0.3, 2.0), "right_elbow": (-0.2, 0.0, 2.0),
            "right_hand": (-0.2, 0.0 - 0.3 * np.cos(swing), 2.0 - 0.3 * np.sin(swing)),
        }


def write_skeleton(path: Path, n: int = 45, wave: float = 0.0) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "joint", "x", "y", "z"])
        for f, joints in enumerate(skeleton_frames(n, wave)):
            for name, (x, y, z) in joints.items():
                w.writerow([f, name, x, y, z])


def write_kinect_skeleton(path: Path, n: int = 45, wave: float = 0.0) -> None:
    """The same track as Azure Kinect body tracking JSON (millimeters, y down)."""
    names = {"torso": "SPINE_NAVEL", "left_hand": "WRIST_LEFT", "right_hand": "WRIST_RIGHT"}
    names.update({f"{s}_{j}": f"{j.upper()}_{s.upper()}" for s in ("left", "right") for j in ("shoulder", "elbow")})
    frames = [{"timestamp_usec": 33_333 * f, "bodies": [{"body_id": 1, "joint_positions": [
        [1000 * x, -1000 * y, 1000 * z] for x, y, z in joints.values()]}]}
        for f, joints in enumerate(skeleton_frames(n, wave))]
    path.write_text(json.dumps({"joint_names": [names[j] for j in next(skeleton_frames(1))], "frames": frames}))


def make_session(folder: Path, *, id_: str | None = None, behavior: str = "instruct_next_step", step: str = "fill_kettle",
                 text: str | None = "Can you fill the kettle?", wave: float = 0.5) -> Path:
    folder.mkdir(parents=True)
    lines = [f"demonstrator: d{folder.name}", f"behavior: {behavior}", f"step: {step}",
             "functioning: focused", "activity: completed"] + ([f"id: {id_}"] if id_ else [])
    (folder / "scenario.yaml").write_text("\n".join(lines) + "\n")
    if text is not None:
        (folder / "transcript.txt").write_text(f"0.2 1.8 {text}\n")
    write_skeleton(folder / "skeleton.csv", wave=wave)
    return folder


EXAMPLE_BAG = Path(__file__).parents[1] / "examples" / "recording"
"""A rosbag2 folder (sqlite3 storage) of ROS4HRI TF frames: a demonstrator's right forearm swinging."""


def make_bag_session(folder: Path, *, as_file: bool = False, **options) -> Path:
    """:func:`make_session` with the example bag as its skeleton: the folder ``skeleton/``, or
    (``as_file``) its storage file alone, ``skeleton.db3``."""
    make_session(folder, **options)
    (folder / "skeleton.csv").unlink()
    if as_file:
        shutil.copy(EXAMPLE_BAG / "recording.db3", folder / "skeleton.db3")
    else:
        shutil.copytree(EXAMPLE_BAG, folder / "skeleton")
    return folder


def zip_bag(path: Path, top: str = "recording") -> Path:
    """The example bag's folder zipped as a file manager does: its files in a folder ``top``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for file in sorted(EXAMPLE_BAG.iterdir()):
            archive.write(file, f"{top}/{file.name}")
    return path
