"""What the browser plays: a demonstration's speech (a WAV) and the robot's replay of a gesture (a GIF).

Both come from the robot backends the commands use: the speech is the recording
when one was kept, otherwise espeak-ng's synthesis by the ``audio`` backend; the
replay is the ``sim`` backend's animation of :func:`~assistlearn.robot.display`,
the same call ``replay`` and ``assist`` make. Files are made once into the work
folder's private cache under names made from ids (:func:`~assistlearn._files.file_stem`,
never a path from the data), and each is written to a temporary name first, so a
reader never sees half a file.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import threading
from pathlib import Path

from .._files import file_stem, private_folder
from ..demonstrations.record import Demonstration
from ..robot.backends import make_robot
from ..robot.display import Choice, display

_LOCK = threading.Lock()
"""One rendering at a time: the machine is small, and two requests for one file make it once."""


def _key(*parts: str) -> str:
    return hashlib.sha256("\x00".join(parts).encode("utf-8", "surrogatepass")).hexdigest()[:12]


def kept_recording(demo: Demonstration, recordings: Path) -> Path | None:
    """The recording of the demonstration's speech, if its file is still there inside ``recordings``.

    Only the app's own recordings folder is served: a demonstration imported from a
    file could name any path on the server.
    """
    root = recordings.resolve()
    for u in demo.utterances:
        if u.audio is not None and u.audio.lower().endswith(".wav"):
            path = Path(u.audio).resolve()
            if path.is_relative_to(root) and path.is_file():
                return path
    return None


def speech(demo: Demonstration, cache: Path, recordings: Path) -> Path | None:
    """The demonstration's speech as a WAV file: its kept recording (:func:`kept_recording`), else
    synthesized; ``None`` if it says nothing."""
    recording = kept_recording(demo, recordings)
    if recording is not None:
        return recording
    if not demo.text:
        return None
    path = cache / f"{file_stem(demo.id)}-{_key(demo.text)}.wav"
    with _LOCK:
        if not path.exists():
            with tempfile.TemporaryDirectory(dir=private_folder(cache)) as tmp:
                robot = make_robot("audio", out_dir=tmp)
                with robot:
                    made = robot.say(demo.text)
                os.replace(made, path)
    return path


def replay(shown: Choice | Demonstration, cache: Path, name: str) -> Path:
    """The sim robot's animated GIF of showing ``shown`` (words and gesture), cached as ``name``."""
    choice = shown if isinstance(shown, Choice) else Choice.of(shown)
    path = cache / f"{file_stem(name)}-{_key(choice.words.id, choice.gesture.id)}.gif"
    with _LOCK:
        if not path.exists():
            fd, tmp = tempfile.mkstemp(dir=private_folder(cache), suffix=".gif")
            os.close(fd)
            try:
                with make_robot("sim", path=tmp) as robot:
                    display(robot, choice)
                os.replace(tmp, path)
            finally:
                Path(tmp).unlink(missing_ok=True)
    return path

