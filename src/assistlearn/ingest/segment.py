"""Split a recording into utterances at silences (paper, "Speech").

The paper segments the demonstrator's speech "by detecting at least 1 second of
silence between utterances". Here a WebRTC voice activity detector marks each
30 ms frame voiced or not; unvoiced stretches shorter than ``min_silence`` (the
pauses between words and clauses) count as speech, and every remaining voiced
stretch is an utterance, widened by a little padding so that soft word onsets
and endings are kept. Voiced stretches shorter than ``min_duration`` (a click, a
breath) are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import require

VAD_RATES = (8000, 16000, 32000, 48000)
"""Sample rates the WebRTC detector accepts."""
_BLOCK = 1 << 16
"""Samples converted at a time by :func:`to_pcm16`."""


@dataclass(frozen=True)
class Segment:
    """One utterance's place in the recording, in seconds."""

    start: float
    end: float

    @property
    def duration(self) -> float:
        return self.end - self.start


def voiced_frames(
    samples: np.ndarray, rate: int = 16000, *, aggressiveness: int = 2, frame_ms: int = 30
) -> np.ndarray:
    """One boolean per ``frame_ms`` frame: did the detector hear speech?

    Parameters
    ----------
    samples
        Mono float samples in [-1, 1].
    rate
        Sample rate, one of :data:`VAD_RATES`.
    aggressiveness
        0 (keeps most sound as speech) to 3 (keeps the least).
    frame_ms
        10, 20 or 30.
    """
    webrtcvad = require("webrtcvad", None, "finding speech in a recording")

    if rate not in VAD_RATES:
        raise ValueError(f"the voice detector needs a sample rate in {VAD_RATES}, got {rate}")
    if aggressiveness not in (0, 1, 2, 3):
        raise ValueError(f"aggressiveness must be 0, 1, 2 or 3, got {aggressiveness}")
    if frame_ms not in (10, 20, 30):
        raise ValueError(f"frame_ms must be 10, 20 or 30, got {frame_ms}")
    vad = webrtcvad.Vad(aggressiveness)
    n = rate * frame_ms // 1000
    flags = []
    per_block = n * max(1, _BLOCK // n)  # whole frames, converted a block at a time (not a copy of it all)
    for first in range(0, len(samples) // n * n, per_block):
        pcm = to_pcm16(samples[first : min(first + per_block, len(samples) // n * n)])
        flags += [vad.is_speech(pcm[i : i + n].tobytes(), rate) for i in range(0, len(pcm), n)]
    return np.array(flags, dtype=bool)


def to_pcm16(samples: np.ndarray) -> np.ndarray:
    """Float samples in [-1, 1] as 16-bit integers (clipped), the recognizers' input format.

    Converted block by block: the whole recording at once made three float64 copies of it."""
    samples = np.asarray(samples, dtype=np.float64)
    out = np.empty(samples.shape, dtype="<i2")
    for i in range(0, len(samples), _BLOCK):
        out[i : i + _BLOCK] = (np.clip(samples[i : i + _BLOCK], -1.0, 1.0) * 32767.0).round().astype("<i2")
    return out


def runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """``[(first, stop), ...]`` of the stretches of True in a boolean array."""
    padded = np.concatenate(([False], np.asarray(flags, dtype=bool), [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def longest_voiced(flags: np.ndarray, frame_ms: int = 30) -> float:
    """Seconds of the longest run of voiced frames."""
    return max((b - a for a, b in runs(flags)), default=0) * frame_ms / 1000.0


def segment_speech(
    samples: np.ndarray,
    rate: int = 16000,
    *,
    min_silence: float = 1.0,
    aggressiveness: int = 2,
    padding: float = 0.2,
    min_duration: float = 0.2,
    frame_ms: int = 30,
    voiced: np.ndarray | None = None,
) -> list[Segment]:
    """The utterances of a recording (see the module docstring).

    Parameters
    ----------
    samples, rate, aggressiveness, frame_ms
        As for :func:`voiced_frames`.
    min_silence
        Seconds of silence that end an utterance; shorter pauses stay inside it.
    padding
        Seconds added before and after each utterance (within the recording and
        never into the next utterance).
    min_duration
        Voiced stretches shorter than this many seconds are dropped.
    voiced
        Frame flags already computed by :func:`voiced_frames` with the same
        settings, to save detecting twice.

    Returns
    -------
    list of Segment
        In time order, not overlapping.
    """
    if min_silence <= 0:
        raise ValueError(f"min_silence must be positive, got {min_silence}")
    if padding < 0 or min_duration < 0:
        raise ValueError(f"padding and min_duration must not be negative, got {padding}, {min_duration}")
    if voiced is None:
        voiced = voiced_frames(samples, rate, aggressiveness=aggressiveness, frame_ms=frame_ms)
    frame = frame_ms / 1000.0
    bridged = np.array(voiced, dtype=bool)
    for a, b in runs(~bridged):
        # A pause shorter than min_silence inside speech is part of the utterance.
        if 0 < a and b < len(bridged) and (b - a) * frame < min_silence:
            bridged[a:b] = True
    stretches = [(a * frame, b * frame) for a, b in runs(bridged) if voiced[a:b].sum() * frame >= min_duration]
    total = len(samples) / rate
    out: list[Segment] = []
    for i, (start, end) in enumerate(stretches):
        lo = max(0.0, start - padding, out[-1].end if out else 0.0)
        hi = min(total, end + padding)
        if i + 1 < len(stretches):
            hi = min(hi, (end + stretches[i + 1][0]) / 2)
        out.append(Segment(round(lo, 3), round(hi, 3)))
    return out
