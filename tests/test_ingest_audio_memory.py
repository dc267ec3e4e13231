"""Audio ingestion's memory: a long WAV is decoded block by block (about 3 times the file's size in
all, not 8), and to the bit as decoding it whole did, so the segments and transcripts are the same.

The "whole" pipeline below is the code before the change (whole-array float64 decoding, mixing and
16-bit conversion), kept here as the reference. Memory is measured with tracemalloc (NumPy
reports its arrays to it), never with a clock; ``benchmarks/bench_audio_memory.py`` measures a
ten-minute recording.
"""

from __future__ import annotations

import numpy as np
import pytest

from assistlearn.ingest import audio as audio_module
from assistlearn.ingest import recognize, segment
from assistlearn.ingest.audio import Audio, ingest_audio, read_audio, read_wav
from audio_support import LEX, TEA, silence, synthesize, write_wav
from memory_support import traced_peak


def _whole_read_wav(path, bits: int, channels: int, float_: bool = False) -> np.ndarray:
    """The samples of the whole file at once, decoded by SciPy (not by our decoder), scaled to [-1, 1]
    by full scale (8-bit is unsigned about 128; SciPy left-aligns 24-bit samples in 32 bits)."""
    from scipy.io import wavfile

    _, data = wavfile.read(path)
    data = data.reshape(-1, channels)
    if float_:
        x = np.nan_to_num(data.astype(np.float64)).clip(-1.0, 1.0)
    elif bits == 8:
        x = (data.astype(np.float64) - 128.0) / 128.0
    else:
        x = data.astype(np.float64) / float(1 << (15 if bits == 16 else 31))
    return x.mean(axis=1)


def _whole_pcm16(samples: np.ndarray) -> np.ndarray:
    return (np.clip(np.asarray(samples, dtype=np.float64), -1.0, 1.0) * 32767.0).round().astype("<i2")


def _long_speech(tmp_path, rate: int, repeats: int) -> np.ndarray:
    """espeak-ng sentences with pauses, at ``rate``, repeated: longer than a decoding block."""
    parts = []
    for i, text in enumerate(["Now fill the kettle with water.", "Maybe you could get a cup."]):
        spoken = read_audio(synthesize(text, tmp_path / f"s{i}.wav"), rate).samples
        parts += [spoken, silence(1.5, rate)]
    return np.tile(np.concatenate(parts), repeats)


@pytest.mark.parametrize("bits, channels, float_", [(16, 2, False), (24, 2, False), (8, 3, False),
                                                    (32, 1, False), (32, 2, True)])
def test_block_decoding_reads_the_samples_whole_decoding_read(tmp_path, bits, channels, float_) -> None:
    rng = np.random.default_rng(0)
    frames = 3 * audio_module._BLOCK_FRAMES + 123
    x = np.clip(rng.normal(0.0, 0.4, (frames, channels)), -1, 1)
    path = write_wav(tmp_path / "x.wav", x, 22050, bits, float_=float_)
    got = read_wav(path).samples
    assert got.dtype == np.float64 and np.array_equal(got, _whole_read_wav(path, bits, channels, float_))


def test_to_pcm16_by_blocks_is_the_whole_conversion() -> None:
    x = np.random.default_rng(1).normal(0.0, 0.7, 3 * segment._BLOCK + 7)
    assert np.array_equal(segment.to_pcm16(x), _whole_pcm16(x))


def test_a_long_recording_gives_the_segments_and_transcripts_of_whole_decoding(tmp_path, monkeypatch) -> None:
    rate = 44100
    x = _long_speech(tmp_path, rate, 3)
    path = write_wav(tmp_path / "long.wav", np.stack([x, 0.5 * x], axis=1), rate, 16)
    recognizer = recognize.PocketSphinxRecognizer(TEA, LEX)
    now = ingest_audio(path, recognizer=recognizer)
    whole = Audio(_whole_read_wav(path, 16, 2), rate)
    monkeypatch.setattr(audio_module, "read_wav", lambda p: whole)
    monkeypatch.setattr(segment, "to_pcm16", _whole_pcm16)
    monkeypatch.setattr(recognize, "to_pcm16", _whole_pcm16)
    before = ingest_audio(path, recognizer=recognizer)
    assert len(now) >= 4 and [(u.start, u.end, u.text) for u in now] == [(u.start, u.end, u.text) for u in before]


def test_reading_a_long_wav_needs_about_three_times_its_size(tmp_path) -> None:
    rate = 44100
    x = np.tile(0.3 * np.sin(np.arange(rate) * 2 * np.pi * 440 / rate), 30)  # 30 s, 44.1 kHz stereo: 5 MB
    path = write_wav(tmp_path / "long.wav", np.stack([x, x], axis=1), rate, 16)
    size = path.stat().st_size
    audio, peak = traced_peak(lambda: read_audio(path))
    assert len(audio.samples) == 30 * 16000
    assert peak < 3.5 * size, f"read_audio's peak was {peak / size:.1f} x the file's size"


@pytest.mark.parametrize("rate", [8000, 11025, 22050, 44100, 48000, 12345])
def test_resampling_block_by_block_is_resampling_the_whole(tmp_path, monkeypatch, rate) -> None:
    monkeypatch.setattr(audio_module, "_RESAMPLE_FRAMES", 1000)  # many blocks, and a short last one
    x = np.random.default_rng(rate).uniform(-1, 1, (5 * 1000 + 17, 2))
    path = write_wav(tmp_path / "x.wav", x, rate, 16)
    whole = audio_module.resample(read_wav(path).samples, rate)
    assert np.array_equal(read_audio(path).samples, whole)  # to the bit


def test_reading_8_khz_audio_needs_the_file_and_its_16_khz_samples(tmp_path) -> None:
    # Upsampled whole, it took 12 times the file: the file, its samples at 8 kHz (4 times) and at
    # 16 kHz (8 times, as float64), at once. Now the file and the 16 kHz samples, and a few blocks.
    rate = 8000
    x = 0.3 * np.sin(np.arange(600 * rate) * 2 * np.pi * 440 / rate)  # 10 minutes: 9.6 MB
    path = write_wav(tmp_path / "long.wav", x, rate, 16)
    size = path.stat().st_size
    audio, peak = traced_peak(lambda: read_audio(path))
    assert len(audio.samples) == 600 * 16000
    assert peak < 10 * size, f"read_audio's peak was {peak / size:.1f} x the file's size"
