"""Audio recordings to utterances (paper, "Speech").

:func:`ingest_audio` reads a WAV file, splits it into utterances at silences
(:mod:`.segment`) and transcribes each (:mod:`.recognize`, pocketsphinx with a
domain language model by default). A transcript the user already has needs no
recognition (:func:`~.recognize.read_transcript`). The utterances come out
unlabeled: the labeling layer labels them suggestive, assertive or other
(:func:`~assistlearn.labeling.label_utterances`).

Reading accepts any sample rate from 1 to 384 kHz, 8/16/24/32-bit integer PCM and 32/64-bit float
WAV files, mono or with any number of channels (averaged to mono, or the loudest where they cancel).
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, replace
from math import gcd
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._budget import check_memory
from .._files import read_bytes
from .._text import plural
from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon
from ..demonstrations.record import Utterance
from ..errors import AudioError, NoSpeechError
from .recognize import PocketSphinxRecognizer, Recognizer
from .segment import longest_voiced, segment_speech, voiced_frames

if TYPE_CHECKING:
    from ..activities import Activity

RECOGNIZER_RATE = 16000
"""The sample rate of the recognizer and the voice detector."""

_PCM, _FLOAT, _EXTENSIBLE = 1, 3, 0xFFFE
_FLOAT_TYPES = {4: "<f4", 8: "<f8"}
"""A float WAV's samples by their width in bytes."""
MIN_RATE, MAX_RATE = 1000, 384_000
"""Sample rates read, in Hz. Past the highest rate recorders write, a header's rate is garbage, and
resampling from it would design a filter of 20 taps per Hz of the reduced ratio (640 GB at 4 GHz)."""
_BLOCK_FRAMES = 1 << 16
"""Frames decoded at a time (a few MB of temporary floats)."""
_RESAMPLE_FRAMES = 1 << 17
"""Frames resampled at a time by :func:`read_audio` (a few MB of temporary floats; each block
designs the filter again: under a millisecond for 44.1 kHz, 7 ms for an odd rate such as 12,345 Hz,
whose filter has 64,001 taps, about as long as resampling the block)."""


@dataclass(frozen=True, eq=False)
class Audio:
    """A mono recording: float samples in [-1, 1] at ``rate`` Hz."""

    samples: np.ndarray
    rate: int

    @property
    def duration(self) -> float:
        return len(self.samples) / self.rate


def _chunks(data: bytes, fail) -> dict[bytes, memoryview]:
    """The chunks of a RIFF/WAVE file by id (the first of each id; a second ``data`` chunk is refused),
    views of ``data`` (not copies)."""
    if len(data) == 0:
        raise fail("empty file")
    if len(data) < 12 and data[:4] == b"RIFF"[: len(data)]:
        raise fail(f"truncated header ({len(data)} bytes)")
    if data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        raise fail("not a WAV file (no RIFF/WAVE header)")
    chunks: dict[bytes, memoryview] = {}
    view = memoryview(data)
    pos = 12
    while pos + 8 <= len(data):
        cid, size = data[pos : pos + 4], struct.unpack("<I", data[pos + 4 : pos + 8])[0]
        if cid == b"data" and cid in chunks:  # which samples are the recording? Neither is dropped in silence.
            raise fail(f"a second 'data' chunk (at byte {pos}): a WAV file holds its samples in one")
        # Recorders that stop early leave the declared data size too large; keep what is there.
        chunks.setdefault(cid, view[pos + 8 : pos + 8 + size])
        pos += 8 + size + (size & 1)
    return chunks


@dataclass(frozen=True, eq=False)
class _Samples:
    """A WAV file's data chunk as it is stored (a view of the file's bytes), and how to decode it."""

    raw: memoryview
    frames: int
    channels: int
    tag: int
    width: int
    rate: int
    only: int | None = None
    """The one channel read instead of their average, where the channels cancel (:func:`_cancelling`)."""
    gain: float = 1.0
    """What float samples are multiplied by (:func:`_float_gain`)."""

    def blocks(self, first: int, last: int) -> Iterator[tuple[int, int, np.ndarray]]:
        """Frames ``first`` to ``last`` as ``(start, end, floats of shape (end - start, channels))``,
        a few MB at a time."""
        block = self.width * self.channels
        for start in range(first, last, _BLOCK_FRAMES):
            end = min(last, start + _BLOCK_FRAMES)
            part = np.frombuffer(self.raw[start * block : end * block], dtype=np.uint8)
            yield start, end, _decode(part, self.tag, self.width, self.gain).reshape(end - start, self.channels)

    def mono(self, first: int = 0, last: int | None = None) -> np.ndarray:
        """Frames ``first`` to ``last`` as mono floats, decoded block by block into one array: decoding
        them at once made float64 copies of every channel (about 8 times the file's size in all).
        Each frame is computed as it was, so the samples are the same to the bit."""
        last = self.frames if last is None else last
        out = np.empty(last - first, dtype=np.float64)
        for start, end, x in self.blocks(first, last):
            out[start - first : end - first] = x.mean(axis=1) if self.only is None else x[:, self.only]
        return out


CANCELLING = 0.01
"""Below this share of the channels' mean power in their average, the channels cancel (:func:`_cancelling`)."""
_CANCEL_BLOCKS = 64
"""Blocks of :data:`_BLOCK_FRAMES` (95 s at 44.1 kHz in all) spread over a recording that tell whether its
channels cancel: a wiring's, the same throughout; reading every block made 10 minutes of stereo read
in 3.9 s of CPU instead of 2.2."""


def _float_gain(wav: _Samples) -> float:
    """1 over the largest finite sample of a float recording that goes past 1, else 1.

    Float WAV has room above full scale (a mix's peaks), and a program that wrote 16-bit numbers as
    floats unscaled (``scipy.io.wavfile.write`` of ``int16`` samples made float) gives +-32768:
    clipped to [-1, 1], such speech was a square wave, heard as other words ("Now fill the kettle
    with water" as "That is mind"). Scaled, it is the recording as it sounds."""
    if wav.tag != _FLOAT:
        return 1.0
    peak, step = 0.0, _BLOCK_FRAMES * wav.channels * wav.width
    for start in range(0, wav.frames * wav.channels * wav.width, step):  # as stored: decoding clips
        x = np.abs(np.frombuffer(wav.raw[start : start + step], dtype=_FLOAT_TYPES[wav.width]))
        x = x[np.isfinite(x)]
        peak = max(peak, float(x.max()) if x.size else 0.0)
    return 1.0 / peak if peak > 1.0 else 1.0


def _cancelling(wav: _Samples) -> int | None:
    """The loudest channel, if the channels' average holds less than :data:`CANCELLING` of their mean
    power; else None (the average is the recording). A microphone wired in reverse polarity, or a
    stereo pair one of whose channels is the other inverted, averages to silence: such a recording
    was "no speech found", or a session of it "no speech recorded", with every word on either channel."""
    if wav.channels < 2:
        return None
    power, mixed = np.zeros(wav.channels), 0.0
    starts = range(0, wav.frames, _BLOCK_FRAMES)
    for start in starts[:: -(-len(starts) // _CANCEL_BLOCKS)]:
        for _, _, x in wav.blocks(start, min(wav.frames, start + _BLOCK_FRAMES)):
            power += np.einsum("ij,ij->j", x, x)
            mean = x.mean(axis=1)
            mixed += float(mean @ mean)
    return int(np.argmax(power)) if mixed < CANCELLING * power.mean() else None


def read_wav(path: str | Path) -> Audio:
    """Read a WAV file as mono float samples at its own sample rate.

    Python 3.11's :mod:`wave` rejects WAVE_FORMAT_EXTENSIBLE, which sox and many
    recorders write for 24-bit and multichannel files, so the RIFF chunks are
    read here directly.

    Raises
    ------
    AudioError
        Naming the file, if it is empty, not a WAV file, truncated, compressed,
        or holds no samples.
    TooLargeError
        Naming the file, if its samples would need more than half this machine's memory.
    """
    wav = _read_samples(path)
    return Audio(wav.mono(), wav.rate)


def _read_samples(path: str | Path, to_rate: int | None = None) -> _Samples:
    """:func:`read_wav`'s file, read and checked (:func:`_checked_samples`), not yet decoded, with what
    decoding needs of the whole: the float gain and the channel read where they cancel."""
    wav = _checked_samples(path, to_rate)
    wav = replace(wav, gain=_float_gain(wav))
    return replace(wav, only=_cancelling(wav))


def _checked_samples(path: str | Path, to_rate: int | None = None) -> _Samples:
    """The file's header and samples, checked, nothing decoded; one too large to decode at ``to_rate`` Hz
    (its own if None) in half this machine's memory is refused (:func:`_check_decodable`)."""
    path = Path(path)

    def fail(problem: str) -> AudioError:
        return AudioError(problem, file=path)

    data = read_bytes(path, error=AudioError)  # a regular file within the size limit
    chunks = _chunks(data, fail)
    fmt = chunks.get(b"fmt ")
    if fmt is None or len(fmt) < 16:
        raise fail("truncated or missing 'fmt ' chunk")
    tag, channels, rate, _, block, bits = struct.unpack("<HHIIHH", fmt[:16])
    if tag == _EXTENSIBLE and len(fmt) >= 26:
        tag = struct.unpack("<H", fmt[24:26])[0]  # the first two bytes of the sub-format GUID
    if b"data" not in chunks:
        raise fail("truncated: no 'data' chunk")
    if channels < 1 or not MIN_RATE <= rate <= MAX_RATE:
        raise fail(f"implausible header ({plural(channels, 'channel')}, {rate} Hz)")
    width = (bits + 7) // 8
    if (tag, width) not in {(_PCM, 1), (_PCM, 2), (_PCM, 3), (_PCM, 4), (_FLOAT, 4), (_FLOAT, 8)}:
        kind = {_PCM: "integer PCM", _FLOAT: "float"}.get(tag, f"format code {tag}")
        raise fail(f"unsupported encoding: {bits}-bit {kind} (use 8/16/24/32-bit PCM or float)")
    block = width * channels  # some writers get the header's block align wrong
    raw = chunks[b"data"]
    frames = len(raw) // block
    if frames == 0:
        raise fail("no audio samples")
    wav = _Samples(raw, frames, channels, tag, width, rate)
    _check_decodable(wav, len(data), rate if to_rate is None else to_rate, path)
    return wav


def _check_decodable(wav: _Samples, file_bytes: int, rate: int, path: Path) -> None:
    """Refuse a recording whose decoded samples (float64 at ``rate``, beside the file's bytes) need
    more than half this machine's memory: the 512 MB a file may have hold 149 hours of 8-bit audio
    at 1 kHz, 69 GB at 16 kHz, which ended in a ``MemoryError`` traceback, or the kernel killing
    the process, after minutes of decoding."""
    frames = -(-wav.frames * rate // wav.rate)  # resample_poly's length
    check_memory(file_bytes + 8 * frames,
                 f"decoded at {rate:,} Hz, its {wav.frames / wav.rate / 3600:,.1f} h of audio need about {{need}}",
                 "cut it into shorter recordings (sox FILE.wav PART.wav trim START LENGTH)", file=path)


def _decode(raw: np.ndarray, tag: int, width: int, gain: float = 1.0) -> np.ndarray:
    """Little-endian sample bytes to floats in [-1, 1]; float samples times ``gain`` first, a NaN or
    an infinity silence (a full-scale click, as it was, drowned the speech around it)."""
    if tag == _FLOAT:
        x = raw.view(_FLOAT_TYPES[width]).astype(np.float64)
        if gain != 1.0:
            x *= gain
        return np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0).clip(-1.0, 1.0)  # not a number: silence
    if width == 1:  # 8-bit WAV is unsigned
        return (raw.astype(np.float64) - 128.0) / 128.0
    if width == 3:
        b = raw.reshape(-1, 3).astype(np.int32)
        ints = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        ints = np.where(ints >= 1 << 23, ints - (1 << 24), ints)
        return ints / float(1 << 23)
    return raw.view("<i2" if width == 2 else "<i4").astype(np.float64) / float(1 << (8 * width - 1))


def resample(samples: np.ndarray, rate: int, target: int = RECOGNIZER_RATE) -> np.ndarray:
    """Resample with a polyphase filter (:func:`scipy.signal.resample_poly`)."""
    if rate == target:
        return np.asarray(samples, dtype=np.float64)
    from scipy.signal import resample_poly

    g = gcd(int(rate), int(target))
    return resample_poly(np.asarray(samples, dtype=np.float64), target // g, rate // g)


def check_audio(path: str | Path, rate: int = RECOGNIZER_RATE) -> None:
    """What :func:`read_audio` refuses of ``path`` (not a WAV file, truncated, an encoding not read, too
    long to decode at ``rate`` in memory), found from its header without decoding it: a batch of
    recordings is checked whole before any is recognized."""
    _checked_samples(path, rate)


def read_audio(path: str | Path, rate: int = RECOGNIZER_RATE) -> Audio:
    """:func:`read_wav`, resampled to ``rate`` (:func:`resample`) block by block as it is decoded:
    the whole recording at its own rate and at ``rate``, both as float64, took 12 times an 8 kHz
    16-bit file (the file, 4 times it decoded, 8 times it at 16 kHz); now the file and the result.
    The samples are those of :func:`resample` of the whole, to the bit."""
    wav = _read_samples(path, rate)
    if wav.rate == rate:
        return Audio(wav.mono(), rate)
    g = gcd(wav.rate, rate)
    up, down = rate // g, wav.rate // g
    n_out = -(-wav.frames * up // down)  # resample_poly's length
    # Each output sample is a dot product of the filter (10 * max(up, down) taps either side, at the
    # rate upsampled by `up`) with the input around it: a block of input with that much on each side
    # gives its output samples exactly as the whole does. Blocks start at multiples of `down` frames,
    # where an output sample falls on an input frame.
    context = down * (-(-((10 * max(up, down) + down) // up + 4) // down))
    step = down * max(1, _RESAMPLE_FRAMES // down)
    out = np.empty(n_out, dtype=np.float64)
    for first in range(0, wav.frames, step):
        start, end = max(0, first - context), min(wav.frames, first + step + context)
        part = resample(wav.mono(start, end), wav.rate, rate)
        o0, o1, shift = first * up // down, min(n_out, -(-(first + step) * up // down)), start * up // down
        out[o0:o1] = part[o0 - shift : o1 - shift]
    return Audio(out, rate)


def ingest_audio(
    path: str | Path,
    *,
    activity: Activity | None = None,
    recognizer: Recognizer | None = None,
    lexicon: SpeechLexicon | None = None,
    min_silence: float = 1.0,
    aggressiveness: int = 2,
    padding: float = 0.2,
    min_duration: float = 0.2,
) -> list[Utterance]:
    """Segment and transcribe the speech of a WAV recording.

    Parameters
    ----------
    path
        The WAV file.
    activity
        The activity spoken about: its steps shape the default recognizer's
        language model, and their verbs join the lexicon.
    recognizer
        Anything with ``transcribe(audio_16k) -> str``; by default a
        :class:`~assistlearn.ingest.recognize.PocketSphinxRecognizer` for the
        activity and lexicon.
    lexicon
        The default recognizer's word lists;
        :data:`~assistlearn.activities.lexicon.DEFAULT_LEXICON` if None.
    min_silence
        Seconds of silence between utterances (the paper's 1 s).
    aggressiveness, padding, min_duration
        Voice detection settings, see :func:`~assistlearn.ingest.segment.segment_speech`.

    Returns
    -------
    list of Utterance
        In time order, each naming ``path`` as its audio. A segment in which
        nothing was recognized is left out.

    Raises
    ------
    AudioError
        If the file cannot be read as WAV or holds no speech.
    TooLargeError
        If its samples at 16 kHz would need more than half this machine's memory.
    """
    audio = read_audio(path)
    voiced = voiced_frames(audio.samples, audio.rate, aggressiveness=aggressiveness)
    segments = segment_speech(
        audio.samples, audio.rate, min_silence=min_silence, padding=padding, min_duration=min_duration,
        voiced=voiced,
    )  # fmt: skip
    if not segments:
        raise NoSpeechError(f"no speech found (longest voiced stretch {longest_voiced(voiced):.1f} s)", file=path)
    if recognizer is None:
        lexicon = DEFAULT_LEXICON if lexicon is None else lexicon
        recognizer = PocketSphinxRecognizer(activity, lexicon if activity is None else lexicon.for_activity(activity))
    out = []
    for seg in segments:
        text = recognizer.transcribe(audio.samples[int(seg.start * audio.rate) : int(seg.end * audio.rate)])
        if text.strip():
            out.append(Utterance(seg.start, seg.end, text, str(path)))
    return out
