"""Helpers for the audio ingestion tests (``test_ingest_audio*.py``): WAV files written by hand,
silence, a stand-in recognizer, and the held-out utterances.

A plain module, not a test file.
"""

from __future__ import annotations

import struct
import subprocess
from pathlib import Path

import numpy as np

from assistlearn.activities import load_activity
from assistlearn.labeling import DEFAULT_LEXICON

TEA = load_activity("tea-making")
LEX = DEFAULT_LEXICON.for_activity(TEA)
HELDOUT = Path(__file__).parent / "data" / "heldout_utterances.txt"
RECOGNITION = Path(__file__).parent / "data" / "recognition_utterances.txt"
"""Utterances for measuring recognition (word error rate, label agreement), written apart from the phrase banks."""


def write_wav(path: Path, samples: np.ndarray, rate: int, bits: int = 16, *, float_: bool = False,
              extensible: bool = False) -> Path:  # fmt: skip
    """Write float samples (frames x channels, or 1-D) as PCM or float WAV, by hand for any format."""
    x = np.atleast_2d(np.asarray(samples, dtype=np.float64).T).T
    channels = x.shape[1]
    tag, width = (3 if float_ else 1), bits // 8
    if float_:
        raw = x.astype("<f4").tobytes()
    elif bits == 8:
        raw = (np.clip(x, -1, 1) * 127 + 128).round().astype(np.uint8).tobytes()
    else:  # little-endian int32, keeping the low `width` bytes of each
        ints = (np.clip(x, -1, 1) * (2 ** (bits - 1) - 1)).round().astype("<i4")
        raw = ints.reshape(-1, 1).view(np.uint8)[:, :width].tobytes()
    fmt = struct.pack("<HHIIHH", 0xFFFE if extensible else tag, channels, rate, rate * width * channels,
                      width * channels, bits)  # fmt: skip
    if extensible:
        guid = struct.pack("<H", tag) + b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"
        fmt += struct.pack("<HHI", 22, bits, 0) + guid
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", len(raw)) + raw
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)
    return path


def silence(seconds: float, rate: int) -> np.ndarray:
    return np.zeros(int(round(seconds * rate)))


def synthesize(text: str, path: Path, voice: str = "en-us", speed: int = 150) -> Path:
    """espeak-ng's rendering of ``text`` with ``voice`` at ``speed`` words per minute, as a WAV file."""
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(speed), "-w", str(path), text], check=True,
                   capture_output=True)  # fmt: skip
    return path


def data_lines(path: Path) -> list[str]:
    """The lines of a test data file without blank and ``#`` lines."""
    lines = (line.strip() for line in path.read_text(encoding="utf-8").splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def heldout_lines() -> list[str]:
    return data_lines(HELDOUT)


class Echo:
    """A recognizer that hears a fixed text, to test the pipeline without an engine."""

    def __init__(self, text: str = "") -> None:
        self.text = text
        self.calls = 0

    def transcribe(self, audio_16k: np.ndarray) -> str:
        self.calls += 1
        return self.text
