"""A robot that only speaks: espeak-ng synthesizes every utterance to a WAV file.

Casper speaks with Amazon Polly (paper, "The Casper Robot"); espeak-ng is a
local, offline stand-in. Motion, face and tablet commands are accepted and
ignored, so the same session can be run on this backend and another.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import warnings
from pathlib import Path

from ..._files import open_private, private_folder
from ..interface import Robot, RobotError, Trajectory
from ..model import Expression

PLAYERS = ("paplay", "aplay", "play")
"""Audio players tried, in order (PulseAudio, ALSA, sox)."""


class AudioRobot(Robot):
    """Write each utterance to ``out_dir/NNN-first-words.wav`` with ``espeak-ng -w``.

    Parameters
    ----------
    out_dir
        Folder for the WAV files (created if missing).
    voice
        An espeak-ng voice (``-v``), e.g. ``"en-us"``; ``None`` for its default.
    play
        Also play each file as it is written, with the first of :data:`PLAYERS`
        found; without one, a warning (once) and the files are still written.
    espeak
        The espeak-ng program.
    **options
        :class:`~assistlearn.robot.interface.Robot`'s; ``words_per_minute`` is
        also the voice's speed (``-s``).

    Attributes
    ----------
    paths
        The files written, in order; :meth:`say` returns each one.
    """

    def __init__(self, out_dir: str | Path, *, voice: str | None = None, play: bool = False,
                 espeak: str = "espeak-ng", **options) -> None:
        super().__init__(**options)
        program = shutil.which(espeak)
        if program is None:
            raise RobotError(f"{espeak} is not installed (Debian: apt-get install espeak-ng)")
        self.espeak = program
        self.out_dir = private_folder(out_dir)  # what the robot said to a resident: 0700, files 0600
        self.voice = voice
        self.play_audio = play
        self.paths: list[Path] = []
        self._player: str | None = None
        self._warned = False

    @property
    def output(self) -> Path:
        """The folder of WAV files this robot writes."""
        return self.out_dir

    def _say(self, text: str, when: float, start: float) -> Path:
        slug = "-".join(re.findall(r"[a-z0-9]+", text.lower())[:5])[:40] or "utterance"
        path = self.out_dir / f"{len(self.paths):03d}-{slug}.wav"
        command = [self.espeak, "--stdin", "-w", str(path), "-s", str(round(self.words_per_minute))]
        if self.voice:
            command += ["-v", self.voice]
        with open_private(path):  # an empty file only its owner can read; espeak-ng fills it (mode kept)
            pass
        # Text on standard input: an utterance starting with "-" is not an option.
        done = subprocess.run(command, input=text.encode("utf-8"), capture_output=True)
        if done.returncode != 0 or not path.exists() or path.stat().st_size <= 44:
            message = done.stderr.decode("utf-8", "replace").strip() or f"exit code {done.returncode}"
            raise RobotError(f"espeak-ng could not synthesize {text!r}: {message}", file=path)
        self.paths.append(path)
        if self.play_audio:
            self._play_file(path)
        return path

    def _play_file(self, path: Path) -> None:
        if self._player is None:
            self._player = next((p for p in map(shutil.which, PLAYERS) if p), "")
        if not self._player:
            if not self._warned:
                warnings.warn(f"no audio player found ({', '.join(PLAYERS)}); only writing the WAV files",
                              stacklevel=4)
                self._warned = True
            return
        quiet = ["-q"] if Path(self._player).name == "play" else []  # sox prints a progress bar
        subprocess.run([self._player, *quiet, str(path)], capture_output=True)

    # Speech only: the rest is accepted and ignored.
    def _play(self, trajectory: Trajectory, start: float) -> None:
        pass

    def _head(self, kind: str, trajectory: Trajectory, start: float) -> None:
        pass

    def _express(self, expression: Expression, start: float) -> None:
        pass

    def _show(self, text: str, start: float) -> None:
        pass

    def _close(self) -> None:
        pass
