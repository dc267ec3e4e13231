#!/usr/bin/env python
"""Benchmark: the memory ``ingest audio`` needs, as a multiple of the WAV file's size.

It writes a long recording (``--minutes`` of espeak-ng speech with pauses, at
``--rate`` Hz, ``--channels`` channels of ``--bits``-bit PCM; a repeated tone burst
when espeak-ng is missing) and measures, each in a fresh process with
:mod:`tracemalloc` (NumPy reports its arrays to it), the peak memory allocated by

1. the baseline: :func:`assistlearn._files.read_bytes` of the file (what any reader
   of the whole file needs, about 1x its size);
2. :func:`assistlearn.ingest.audio.read_audio` (decoding, mixing to mono, resampling
   to 16 kHz);
3. :func:`assistlearn.ingest.audio.ingest_audio` with a stand-in recognizer that
   returns a fixed text (voice detection, segmentation, one call per utterance: the
   pipeline's own memory, without pocketsphinx's decoder).

Each peak (traced, and the growth of the process's maximum resident set size after
its imports) is printed in MB and as a ratio against the file's size and against the
baseline, all measured in this run. ``--max-ratio`` makes it exit 1 if
``ingest_audio``'s traced peak is more than that many times the file's size.

Run ``python benchmarks/bench_audio_memory.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from memory_table import check_ratio, measure, print_table

SENTENCES = ("Now fill the kettle with water.", "Maybe you could put the tea bag in the cup.",
             "Pour the water into the cup, please.")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="Peak memory of reading and ingesting a long WAV file, as ratios "
                                "against the file's size and against reading its bytes, in the same run.",
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--minutes", type=float, default=10.0, help="length of the recording")
    p.add_argument("--rate", type=int, default=44100, help="sample rate (Hz)")
    p.add_argument("--channels", type=int, default=2, help="channels")
    p.add_argument("--bits", type=int, default=16, choices=(16, 32), help="bits per PCM sample")
    p.add_argument("--max-ratio", type=float, default=None, help="exit 1 if ingest_audio's peak exceeds this x file size")
    return p.parse_args(argv)


def speech(rate: int, folder: Path) -> np.ndarray:
    """A few seconds of espeak-ng sentences with 1.5 s pauses (mono floats at ``rate``), or tone bursts."""
    pause = np.zeros(int(1.5 * rate))
    if shutil.which("espeak-ng") is None:
        t = np.arange(int(2.0 * rate)) / rate
        return np.concatenate([0.3 * np.sin(2 * np.pi * 220 * t) * np.sin(np.pi * t / 2), pause])
    from scipy.signal import resample_poly

    parts = []
    for i, text in enumerate(SENTENCES):
        path = folder / f"s{i}.wav"
        subprocess.run(["espeak-ng", "-w", str(path), text], check=True, capture_output=True)
        raw = path.read_bytes()
        pcm = np.frombuffer(raw[raw.find(b"data") + 8:], dtype="<i2") / 32768.0  # espeak-ng: 22050 Hz mono
        parts += [resample_poly(pcm, rate, 22050), pause]
    return np.concatenate(parts)


def write_long_wav(path: Path, minutes: float, rate: int, channels: int, bits: int) -> None:
    """Tile the speech to ``minutes``, written block by block (this process never holds it all)."""
    import struct

    block = speech(rate, path.parent)
    frames = int(minutes * 60 * rate)
    width = bits // 8
    with path.open("wb") as out:
        size = frames * width * channels
        fmt = struct.pack("<HHIIHH", 1, channels, rate, rate * width * channels, width * channels, bits)
        out.write(b"RIFF" + struct.pack("<I", 36 + size) + b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt
                  + b"data" + struct.pack("<I", size))
        scale = 2 ** (bits - 1) - 1
        ints = (block * scale).round().astype(f"<i{width}")
        written = 0
        while written < frames:
            part = ints[: frames - written]
            out.write(np.repeat(part[:, None], channels, axis=1).tobytes())
            written += len(part)


MEASURE = """
import json, resource, sys, tracemalloc
import numpy as np
import scipy.signal, webrtcvad
from assistlearn._files import read_bytes
from assistlearn.errors import AudioError
from assistlearn.ingest.audio import ingest_audio, read_audio

class Echo:
    def transcribe(self, audio_16k):
        return "fill the kettle"

path, what = sys.argv[1], sys.argv[2]
run = {"baseline": lambda: read_bytes(path, error=AudioError),
       "read_audio": lambda: read_audio(path),
       "ingest_audio": lambda: ingest_audio(path, recognizer=Echo())}[what]
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KB, after the imports
tracemalloc.start()
result = run()
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss) * 1024
extra = {"utterances": [[u.start, u.end] for u in result]} if what == "ingest_audio" else {}
print(json.dumps({"peak": peak, "rss": grown, **extra}))
"""


def main(argv=None) -> int:
    args = parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-audio-") as tmp:
        path = Path(tmp) / "long.wav"
        write_long_wav(path, args.minutes, args.rate, args.channels, args.bits)
        size = path.stat().st_size
        print(f"{path.name}: {args.minutes:g} min, {args.rate} Hz, {args.channels} channels, {args.bits}-bit: "
              f"{size / 2**20:.1f} MB")
        found = {what: measure(MEASURE, str(path), what) for what in ("baseline", "read_audio", "ingest_audio")}
        print_table(found, size)
        print(f"ingest_audio: {len(found['ingest_audio']['utterances'])} utterances")
    return check_ratio("ingest_audio", found["ingest_audio"]["peak"] / size, args.max_ratio)


if __name__ == "__main__":
    sys.exit(main())
