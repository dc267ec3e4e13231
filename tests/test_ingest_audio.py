"""Audio ingestion: WAV reading, silence segmentation, recognition with the domain model, labels.

Speech is synthesized with espeak-ng (a real dependency, installed by the Makefile
and CI), once per session. The US English voice is used because the bundled
pocketsphinx acoustic model is US English.
"""

from __future__ import annotations

import json
import math
import struct
import subprocess
import wave
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from assistlearn.activities import load_activity
from assistlearn.errors import AudioError
from assistlearn.ingest.audio import (
    ingest_audio,
    ingest_transcript,
    read_audio,
    read_wav,
    resample,
    write_utterances,
)
from assistlearn.ingest.language_model import (
    EOS,
    domain_sentences,
    ngram_counts,
    pronounce,
    read_dictionary,
    tokenize,
    write_language_model,
)
from assistlearn.ingest.recognize import (
    PocketSphinxRecognizer,
    Recognizer,
    make_recognizer,
    punctuate,
    read_transcript,
)
from assistlearn.ingest.segment import segment_speech
from assistlearn.labeling import DEFAULT_LEXICON, label_utterance

TEA = load_activity("tea-making")
LEX = DEFAULT_LEXICON.for_activity(TEA)
HELDOUT = Path(__file__).parent / "data" / "heldout_utterances.txt"
VOICE = ("-v", "en-us", "-s", "150")

# Utterances of the conversation file; an inner tuple is spoken as separate clauses
# joined by a short pause, which must not split the utterance.
CONVERSATION = (
    ("Now fill the kettle with water.",),
    ("Okay,", "now pour the water into the cup."),
    ("Maybe you could add some milk.",),
    ("Hello,", "would you like some sugar?"),
    ("Can you stir the tea", "with the spoon?"),
)
INNER_PAUSE, BETWEEN = 0.3, 1.5


# -- helpers -------------------------------------------------------------------------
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


def espeak(text: str, path: Path) -> Path:
    subprocess.run(["espeak-ng", *VOICE, "-w", str(path), text], check=True, capture_output=True)
    return path


def speak(text: str, path: Path) -> tuple[np.ndarray, int]:
    """espeak-ng's rendering of ``text`` and its sample rate, leading and trailing silence trimmed."""
    audio = read_wav(espeak(text, path))
    loud = np.flatnonzero(np.abs(audio.samples) > 1e-3)
    return audio.samples[loud[0] : loud[-1] + 1], audio.rate


def silence(seconds: float, rate: int) -> np.ndarray:
    return np.zeros(int(round(seconds * rate)))


# -- fixtures: synthesized once per session ------------------------------------------
@pytest.fixture(scope="session")
def conversation(tmp_path_factory):
    """A 22050 Hz mono WAV of :data:`CONVERSATION`, with the true start and end of each utterance."""
    tmp = tmp_path_factory.mktemp("speech")
    spoken = [[speak(c, tmp / f"c{i}_{j}.wav") for j, c in enumerate(cs)] for i, cs in enumerate(CONVERSATION)]
    rate = spoken[0][0][1]
    pieces, truth, t = [silence(0.5, rate)], [], 0.5
    for clauses, audio in zip(CONVERSATION, spoken):
        start = t
        for j, (x, _) in enumerate(audio):
            if j:
                pieces.append(silence(INNER_PAUSE, rate))
                t += INNER_PAUSE
            pieces.append(x)
            t += len(x) / rate
        truth.append((start, t, " ".join(clauses)))
        pieces.append(silence(BETWEEN, rate))
        t += BETWEEN
    samples = np.concatenate(pieces)
    return {"path": write_wav(tmp / "conversation.wav", samples, rate), "samples": samples, "rate": rate,
            "truth": truth}  # fmt: skip


@pytest.fixture(scope="session")
def recognizer() -> PocketSphinxRecognizer:
    return PocketSphinxRecognizer(TEA, LEX)


@pytest.fixture(scope="session")
def heldout(tmp_path_factory):
    """``[(text, wav path)]`` of the held-out utterances."""
    tmp = tmp_path_factory.mktemp("heldout")
    return [(text, espeak(text, tmp / f"u{i:03d}.wav")) for i, text in enumerate(_heldout_lines())]


def _heldout_lines() -> list[str]:
    lines = (line.strip() for line in HELDOUT.read_text(encoding="utf-8").splitlines())
    return [line for line in lines if line and not line.startswith("#")]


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


def test_silence_has_no_speech(tmp_path) -> None:
    path = write_wav(tmp_path / "quiet.wav", silence(3.0, 16000), 16000)
    with pytest.raises(AudioError) as e:
        ingest_audio(path, activity=TEA, recognizer=_Echo())
    assert _one_line(e, path) == f"{path}: no speech found (longest voiced stretch 0.0 s)"


# -- segmentation --------------------------------------------------------------------
def test_segments_are_the_utterances(conversation) -> None:
    audio = read_audio(conversation["path"])
    segments = segment_speech(audio.samples, audio.rate)
    assert len(segments) == len(CONVERSATION)
    for seg, (start, end, _) in zip(segments, conversation["truth"]):
        assert abs(seg.start - start) < 0.4 and abs(seg.end - end) < 0.4  # padding 0.2 s + detector lag
        assert seg.start <= start + 0.05 and seg.end >= end - 0.05  # padding keeps the edges


def test_a_shorter_min_silence_splits_at_the_inner_pauses(conversation) -> None:
    audio = read_audio(conversation["path"])
    inner = sum(len(c) - 1 for c in CONVERSATION)
    # The detector hears about 0.18 s of the 0.3 s pauses as silence.
    assert len(segment_speech(audio.samples, min_silence=0.15)) == len(CONVERSATION) + inner


@pytest.mark.parametrize(
    "rate, bits, channels, extensible",
    [(8000, 8, 1, False), (44100, 24, 2, True), (48000, 32, 2, False), (16000, 16, 1, False)],
)
def test_resampled_and_stereo_input_segments_the_same(conversation, tmp_path, rate, bits, channels, extensible):
    reference = read_audio(conversation["path"])
    x = resample(conversation["samples"], conversation["rate"], rate)
    x = np.stack([x, 0.8 * x], axis=1) if channels == 2 else x
    path = write_wav(tmp_path / "v.wav", x, rate, bits, extensible=extensible)
    audio = read_audio(path)
    assert audio.rate == 16000 and abs(audio.duration - reference.duration) < 0.01
    ref, got = segment_speech(reference.samples), segment_speech(audio.samples)
    assert len(got) == len(ref)
    for a, b in zip(ref, got):
        assert abs(a.start - b.start) <= 0.1 and abs(a.end - b.end) <= 0.1


def test_segment_arguments_are_checked() -> None:
    with pytest.raises(ValueError, match="min_silence"):
        segment_speech(np.zeros(16000), min_silence=0)
    with pytest.raises(ValueError, match="aggressiveness"):
        segment_speech(np.zeros(16000), aggressiveness=5)
    with pytest.raises(ValueError, match="sample rate"):
        segment_speech(np.zeros(16000), rate=22050)


# -- the domain language model -------------------------------------------------------
def _read_arpa(path: Path) -> tuple[dict, dict]:
    prob, bow, n = {}, {}, 0
    for line in path.read_text().splitlines():
        if line.startswith("\\") and line.endswith("-grams:"):
            n = int(line[1])
        elif n and line and not line.startswith("\\"):
            parts = line.split("\t")
            gram = tuple(parts[1].split())
            prob[gram] = 10 ** float(parts[0])
            if len(parts) > 2:
                bow[gram] = 10 ** float(parts[2])
    return prob, bow


def _p(word: str, history: tuple[str, ...], prob: dict, bow: dict) -> float:
    if (*history, word) in prob:
        return prob[(*history, word)]
    return bow.get(history, 1.0) * _p(word, history[1:], prob, bow) if history else 0.0


@pytest.fixture(scope="session")
def tea_model(tmp_path_factory):
    return write_language_model(tmp_path_factory.mktemp("lm"), TEA, LEX)


def test_the_model_is_a_distribution_over_its_vocabulary(tea_model) -> None:
    files = tea_model
    prob, bow = _read_arpa(files.lm)
    words = [*files.vocabulary, EOS]
    for history in [("<s>",), ("<s>", "can"), ("the",), ("fill", "the"), ("kettle",), ("zebra", "the")]:
        history = tuple(h for h in history if (h,) in prob)
        assert math.isclose(sum(_p(w, history, prob, bow) for w in words), 1.0, abs_tol=2e-3), history


def test_unknown_words_are_dropped_and_compounds_pronounced(tmp_path, tea_model) -> None:
    files = write_language_model(tmp_path, extra_sentences=["qzxv the teabag"])
    assert "qzxv" in files.dropped and "qzxv" not in files.vocabulary and "qzxv" not in files.lm.read_text()
    assert "teabag" in tea_model.vocabulary and "teabag" in files.vocabulary
    prons = read_dictionary()
    assert pronounce("teabag", prons) == (f"{prons['tea'][0]} {prons['bag'][0]}",)
    dict_words = {line.split()[0].split("(")[0] for line in files.dictionary.read_text().splitlines()}
    assert dict_words == set(files.vocabulary)


def test_dropped_words_break_the_ngrams() -> None:
    counts = ngram_counts([["fill", None, "kettle"]], 3)
    assert ("fill", "kettle") not in counts[1] and ("<s>", "fill") in counts[1] and ("kettle",) in counts[0]


def test_heldout_sentences_are_in_no_template() -> None:
    sentences = {s for group in domain_sentences(TEA, LEX).values() for s in group}
    assert not [t for t in _heldout_lines() if " ".join(tokenize(t)) in sentences]


# -- recognition and labels ----------------------------------------------------------
class _Echo:
    """A recognizer that hears a fixed text, to test the pipeline without an engine."""

    def __init__(self, text: str = "") -> None:
        self.text = text
        self.calls = 0

    def transcribe(self, audio_16k: np.ndarray) -> str:
        self.calls += 1
        return self.text


def test_any_object_with_transcribe_is_a_recognizer(conversation) -> None:
    echo = _Echo("Maybe try the kettle.")
    assert isinstance(echo, Recognizer) and isinstance(PocketSphinxRecognizer(TEA), Recognizer)
    records = ingest_audio(conversation["path"], activity=TEA, recognizer=echo)
    assert echo.calls == len(records) == len(CONVERSATION)
    assert {r["speech_label"] for r in records} == {"suggestive"}
    assert ingest_audio(conversation["path"], recognizer=_Echo("")) == []  # nothing heard, nothing kept


def test_make_recognizer_by_name() -> None:
    assert isinstance(make_recognizer("pocketsphinx", TEA, LEX), PocketSphinxRecognizer)
    assert make_recognizer("pocketsphinx-general").language_model == "general"
    with pytest.raises(ValueError, match="unknown recognizer"):
        make_recognizer("nope")


def test_punctuation_at_pauses() -> None:
    def timed(*clauses):
        out, t = [], 0.0
        for clause in clauses:
            for w in clause.split():
                out.append((w, t, t + 0.2))
                t += 0.2
            t += 0.5
        return out

    assert punctuate(timed("fill the kettle", "it is heavy"), LEX) == "Fill the kettle. It is heavy."
    assert punctuate(timed("when it boils", "pour it"), LEX) == "When it boils, pour it."
    assert punctuate(timed("okay", "turn it on"), LEX) == "Okay, turn it on."
    assert punctuate(timed("leave it in", "it"), LEX) == "Leave it in, it."
    assert punctuate(timed("fill the kettle", "it is heavy"), LEX, pause=None) == "Fill the kettle it is heavy."
    assert punctuate([], LEX) == ""


def test_conversation_is_ingested_with_its_labels(conversation, recognizer, tmp_path) -> None:
    records = ingest_audio(conversation["path"], activity=TEA, recognizer=recognizer)
    assert [r["speech_label"] for r in records] == [
        label_utterance(text, LEX).value for _, _, text in conversation["truth"]
    ]
    assert [r["speech_label"] for r in records] == ["assertive", "assertive", "suggestive", "other", "suggestive"]
    for r, (start, end, _) in zip(records, conversation["truth"]):
        assert r["start"] < start + 0.05 < end - 0.05 < r["end"]
        assert set(r) == {"start", "end", "text", "speech_label"} and r["text"]
    out = write_utterances(records, tmp_path / "out" / "speech.json")
    assert json.loads(out.read_text()) == records
    assert [u["text"] for u in read_transcript(out)] == [r["text"] for r in records]


def test_stereo_44k_recording_gives_the_same_labels(conversation, recognizer, tmp_path) -> None:
    x = resample(conversation["samples"], conversation["rate"], 44100)
    path = write_wav(tmp_path / "stereo.wav", np.stack([x, x], axis=1), 44100, 24, extensible=True)
    labels = [r["speech_label"] for r in ingest_audio(path, activity=TEA, recognizer=recognizer)]
    assert labels == ["assertive", "assertive", "suggestive", "other", "suggestive"]


def test_heldout_labels_from_audio_match_labels_from_text(heldout, recognizer) -> None:
    agree, confusion = 0, defaultdict(int)
    for text, path in heldout:
        heard = " ".join(r["text"] for r in ingest_audio(path, activity=TEA, recognizer=recognizer))
        truth, got = label_utterance(text, LEX).value, label_utterance(heard, LEX).value
        agree += truth == got
        confusion[truth, got] += 1
    assert len(heldout) >= 40
    assert agree / len(heldout) >= 0.9, dict(confusion)


# -- transcripts the user already has ------------------------------------------------
def test_text_transcript_is_labeled_without_audio(tmp_path) -> None:
    path = tmp_path / "t.txt"
    path.write_text("# start end text\n0.0 1.5 Fill the kettle.\n\n2.5\t4.0\tMaybe add some milk?\n"
                    "5 6.2 How are you today?\n")  # fmt: skip
    records = ingest_transcript(path, activity=TEA)
    assert [r["speech_label"] for r in records] == ["assertive", "suggestive", "other"]
    assert records[1] == {"start": 2.5, "end": 4.0, "text": "Maybe add some milk?", "speech_label": "suggestive"}


@pytest.mark.parametrize("content, where", [
    ("0 1 Fill it.\n1 2\n", "line 2: expected 'start end text'"),
    ("0 1 Fill it.\n\nabc 2 Stir.\n", "line 3: start and end must be seconds"),
    ("3 1 Fill it.\n", "line 1: times must satisfy 0 <= start <= end"),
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
])  # fmt: skip
def test_malformed_json_transcript_names_the_record(tmp_path, data, where) -> None:
    path = tmp_path / "t.json"
    path.write_text(data)
    with pytest.raises(AudioError) as e:
        read_transcript(path)
    assert where in _one_line(e, path)
