"""Audio ingestion's input files: WAV formats and resampling, files that are not usable audio,
and transcripts the user already has (text and JSON).

The WAV files are written by hand (``audio_support.write_wav``), so no speech engine is needed.
"""

from __future__ import annotations

import os
import struct
import wave
from pathlib import Path

import numpy as np
import pytest

from assistlearn.demonstrations import Utterance
from assistlearn.errors import AudioError, TooLargeError
from assistlearn.ingest.audio import ingest_audio, read_audio, read_wav, resample
from assistlearn.ingest.recognize import read_transcript
from assistlearn.labeling import LabeledUtterance, label_utterances, write_utterances
from assistlearn.states import SpeechLabel
from audio_support import LEX, TEA, Echo, silence, write_wav


# -- reading WAV files ---------------------------------------------------------------
@pytest.mark.parametrize(
    "bits, float_, extensible, tol",
    [(8, False, False, 1 / 100), (16, False, False, 1e-4), (24, False, False, 1e-6), (24, False, True, 1e-6),
     (32, False, False, 1e-8), (32, True, False, 1e-6), (16, False, True, 1e-4)],
)  # fmt: skip
def test_read_wav_decodes_every_sample_format(tmp_path, bits, float_, extensible, tol) -> None:
    rate = 11025
    t = np.arange(rate // 10) / rate
    x = 0.5 * np.sin(2 * np.pi * 440 * t)
    audio = read_wav(write_wav(tmp_path / "x.wav", x, rate, bits, float_=float_, extensible=extensible))
    assert audio.rate == rate
    np.testing.assert_allclose(audio.samples, x, atol=tol)


def test_read_wav_averages_channels_and_agrees_with_the_wave_module(tmp_path) -> None:
    rate = 8000
    x = np.linspace(-0.5, 0.5, 800)
    stereo = np.stack([x, x / 2], axis=1)
    path = write_wav(tmp_path / "s.wav", stereo, rate)
    with wave.open(str(path)) as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getnframes()) == (2, 2, 800)
    np.testing.assert_allclose(read_wav(path).samples, 0.75 * x, atol=1e-4)


@pytest.mark.parametrize("channels", [2, 3])
def test_channels_that_cancel_when_averaged_are_read_as_the_loudest(tmp_path, channels) -> None:
    # A microphone wired in reverse polarity: the average of the channels is silence, and the
    # recording was "no speech found" with every word on either channel.
    rate = 16000
    x = 0.5 * np.sin(2 * np.pi * 220 * np.arange(rate) / rate)
    columns = [x, -0.9 * x] + [-0.1 * x] * (channels - 2)
    path = write_wav(tmp_path / "inverted.wav", np.stack(columns, axis=1), rate)
    np.testing.assert_allclose(read_wav(path).samples, x, atol=1e-4)
    np.testing.assert_allclose(read_audio(path).samples, x, atol=1e-4)
    weak = write_wav(tmp_path / "weak.wav", np.stack([x, -0.5 * x], axis=1), rate)  # a quarter of the power: kept
    np.testing.assert_allclose(read_wav(weak).samples, 0.25 * x, atol=1e-4)


def test_float_samples_past_full_scale_are_scaled_not_clipped(tmp_path) -> None:
    # 16-bit numbers written as floats unscaled (scipy.io.wavfile.write of int16 samples made float):
    # clipped to [-1, 1], speech was a square wave, "Now fill the kettle with water" heard as "That is mind".
    rate = 16000
    x = 0.5 * np.sin(2 * np.pi * 220 * np.arange(rate) / rate)
    loud = 32768 * x
    loud[[10, 20, 30]] = [np.nan, np.inf, -np.inf]  # not numbers: silence, and no part of the peak
    path = write_wav(tmp_path / "loud.wav", loud, rate, 32, float_=True)
    want = np.where(np.isfinite(loud), x / np.nanmax(np.abs(x[np.isfinite(loud)])), 0.0)
    np.testing.assert_allclose(read_wav(path).samples, want, atol=1e-6)
    hot = write_wav(tmp_path / "hot.wav", 0.9 * x, rate, 32, float_=True)  # within full scale: as it is
    np.testing.assert_allclose(read_wav(hot).samples, 0.9 * x, atol=1e-7)


def test_resample_keeps_duration_and_pitch() -> None:
    rate = 44100
    x = np.sin(2 * np.pi * 1000 * np.arange(rate) / rate)
    y = resample(x, rate, 16000)
    assert len(y) == 16000
    spectrum = np.abs(np.fft.rfft(y))
    assert np.argmax(spectrum) == 1000  # 1 Hz bins over one second


# -- bad inputs ----------------------------------------------------------------------
def _one_line(e: pytest.ExceptionInfo, path: Path) -> str:
    message = str(e.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def test_random_bytes_are_not_a_wav_file(tmp_path) -> None:
    path = tmp_path / "noise.wav"
    path.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(AudioError) as e:
        ingest_audio(path, activity=TEA)
    assert "not a WAV file" in _one_line(e, path)


@pytest.mark.parametrize("keep, problem", [(0, "empty file"), (8, "truncated header"), (30, "truncated"),
                                           (44, "no audio samples")])  # fmt: skip
def test_empty_and_truncated_files(tmp_path, keep, problem) -> None:
    good = write_wav(tmp_path / "good.wav", np.zeros(1000), 16000)
    path = tmp_path / "bad.wav"
    path.write_bytes(good.read_bytes()[:keep])
    with pytest.raises(AudioError) as e:
        read_wav(path)
    assert problem in _one_line(e, path)


def test_missing_file_and_compressed_wav(tmp_path) -> None:
    with pytest.raises(AudioError, match="cannot read"):
        read_wav(tmp_path / "absent.wav")
    path = write_wav(tmp_path / "a.wav", np.zeros(100), 8000)
    data = bytearray(path.read_bytes())
    data[20:22] = struct.pack("<H", 6)  # A-law
    path.write_bytes(bytes(data))
    with pytest.raises(AudioError, match="unsupported encoding"):
        read_wav(path)


def test_a_second_data_chunk_is_refused_not_dropped(tmp_path) -> None:
    """Two ``data`` chunks: only the first was read, the second utterance dropped without a word."""
    path = write_wav(tmp_path / "two.wav", np.full(1000, 0.25), 16000)
    data = bytearray(path.read_bytes())
    first = data.index(b"data")
    data += data[first:]  # the same chunk again after the first
    data[4:8] = struct.pack("<I", len(data) - 8)
    path.write_bytes(bytes(data))
    with pytest.raises(AudioError) as e:
        read_wav(path)
    second = first + 8 + 2000
    assert _one_line(e, path) == f"{path}: a second 'data' chunk (at byte {second}): a WAV file holds its samples in one"


@pytest.mark.parametrize("rate", [999, 384_001, 4_294_967_291])
def test_a_header_rate_no_recorder_writes_is_refused_before_resampling(tmp_path, rate) -> None:
    path = tmp_path / "odd.wav"
    data = bytearray(write_wav(path, np.zeros(1000), 16000).read_bytes())
    data[24:28] = struct.pack("<I", rate)  # the fmt chunk's sample rate
    path.write_bytes(bytes(data))
    with pytest.raises(AudioError) as e:  # was numpy's MemoryError (640 GiB) from resample_poly
        ingest_audio(path, activity=TEA, recognizer=Echo())
    assert _one_line(e, path) == f"{path}: implausible header (1 channel, {rate} Hz)"


def test_a_recording_too_long_to_decode_in_memory_is_refused_before_decoding(tmp_path, monkeypatch) -> None:
    # At 1 kHz, 8 bits, each byte of the file is 16 float64 samples at 16 kHz (128 bytes): the
    # 512 MB a file may have would need 82 GB, a MemoryError traceback or the kernel's kill.
    # Here the machine has 64 MiB, and 5 minutes of such audio (300 kB) need about 39 MB.
    real = os.sysconf
    monkeypatch.setattr(os, "sysconf", lambda name: {"SC_PHYS_PAGES": 16384, "SC_PAGE_SIZE": 4096}.get(name)
                        or real(name))
    path = write_wav(tmp_path / "long.wav", np.zeros(300_000), 1000, 8)
    with pytest.raises(TooLargeError) as e:
        ingest_audio(path, activity=TEA, recognizer=Echo())
    assert _one_line(e, path) == (f"{path}: decoded at 16,000 Hz, its 0.1 h of audio need about 0.0 GB, more than "
                                  "half this machine's 0.1 GB of memory: cut it into shorter recordings "
                                  "(sox FILE.wav PART.wav trim START LENGTH)")
    short = write_wav(tmp_path / "short.wav", np.zeros(60_000), 1000, 8)  # 1 minute: 8 MB
    assert len(read_audio(short).samples) == 960_000 and len(read_wav(path).samples) == 300_000


def test_silence_has_no_speech(tmp_path) -> None:
    path = write_wav(tmp_path / "quiet.wav", silence(3.0, 16000), 16000)
    with pytest.raises(AudioError) as e:
        ingest_audio(path, activity=TEA, recognizer=Echo())
    assert _one_line(e, path) == f"{path}: no speech found (longest voiced stretch 0.0 s)"


# -- transcripts the user already has ------------------------------------------------
def test_text_transcript_is_labeled_without_audio(tmp_path) -> None:
    path = tmp_path / "t.txt"
    path.write_text("# start end text\n0.0 1.5 Fill the kettle.\n\n2.5\t4.0\tMaybe add some milk?\n"
                    "5 6.2 How are you today?\n")  # fmt: skip
    said = read_transcript(path)
    assert said[1] == Utterance(2.5, 4.0, "Maybe add some milk?")
    records = label_utterances(said, LEX)
    assert [r.speech_label.value for r in records] == ["assertive", "suggestive", "other"]
    assert records[1] == LabeledUtterance(2.5, 4.0, "Maybe add some milk?", SpeechLabel.SUGGESTIVE)
    assert records[1].to_dict() == {"start": 2.5, "end": 4.0, "text": "Maybe add some milk?", "speech_label": "suggestive"}


@pytest.mark.parametrize("content, where", [
    ("0 1 Fill it.\n1 2\n", "line 2: expected 'start end text'"),
    ("0 1 Fill it.\n\nabc 2 Stir.\n", "line 3: start and end must be seconds"),
    ("3 1 Fill it.\n", "line 1: times must satisfy 0 <= start <= end"),
    # A form feed, vertical tab or U+2028 inside a line is not a line break (as in an editor).
    ("0 1 Would you\x0c like\u2028 tea?\r\n1 2\n", "line 2: expected 'start end text'"),
    ("0 1 Fill it.\n0 2 " + "a" * 5_001 + "\n", "line 2: an utterance of 5,001 characters"),
])  # fmt: skip
def test_malformed_text_transcript_names_the_line(tmp_path, content, where) -> None:
    path = tmp_path / "t.txt"
    path.write_text(content)
    with pytest.raises(AudioError) as e:
        read_transcript(path)
    assert _one_line(e, path).startswith(f"{path}: {where}")


@pytest.mark.parametrize("data, where", [
    ('[{"start": 0, "end": 1, "text": "Fill it."}, {"start": 0, "text": "x"}]', "record 1: field 'end'"),
    ('{"utterances": [{"start": 0, "end": 1, "text": 5}]}', "record 0: field 'text'"),
    ('[1]', "record 0: expected an object"),
    ('{"a": 1}', "expected a list of utterances"),
    ('[{"start": 0,', "line 1: invalid JSON"),
    ('[{"start": 0, "end": 1, "text": "' + "a" * 5_001 + '"}]', "record 0: field 'text': an utterance of 5,001"),
    # The field at fault: a start that is no time is the start's (it named 'end').
    ('[{"start": NaN, "end": 1, "text": "hi"}]', "record 0: field 'start': times must satisfy"),
    ('[{"start": -1, "end": 1, "text": "hi"}]', "record 0: field 'start': times must satisfy"),
    ('[{"start": 0, "end": 1, "text": "hi"}, {"start": 2, "end": 1, "text": "hi"}]', "record 1: field 'end': times"),
    # A key the format does not have is refused, as in the project's other files (it was dropped unseen).
    ('[{"start": 0, "end": 1, "text": "hi", "speaker": "a"}]', "record 0: field 'speaker': unknown field"),
    ('{"utterances": [{"start": 0, "end": 1, "text": "hi"}], "language": "en"}', ": field 'language': unknown field"),
])  # fmt: skip
def test_malformed_json_transcript_names_the_record(tmp_path, data, where) -> None:
    path = tmp_path / "t.json"
    path.write_text(data)
    with pytest.raises(AudioError) as e:
        read_transcript(path)
    assert where in _one_line(e, path)


def test_a_json_transcript_of_ingest_audio_reads_back_with_its_speech_labels(tmp_path) -> None:
    # speech_label is the one key beyond start, end and text: `ingest audio` writes it.
    records = [LabeledUtterance(0.0, 1.5, "Fill the kettle.", SpeechLabel.ASSERTIVE)]
    path = write_utterances(records, tmp_path / "heard.json")
    assert read_transcript(path) == [Utterance(0.0, 1.5, "Fill the kettle.")]
