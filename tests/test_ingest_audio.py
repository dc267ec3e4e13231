"""Audio ingestion of spoken recordings: silence segmentation, recognition with the domain model, labels.

Speech is synthesized with espeak-ng (a real dependency, installed by the Makefile
and CI), once per session. The US English voice is used because the bundled
pocketsphinx acoustic model is US English. Reading WAV files and transcripts is
tested in ``test_ingest_audio_files.py``, the domain language model in
``test_ingest_audio_language_model.py``; their helpers are in ``audio_support``.
"""

from __future__ import annotations

import json
import subprocess
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from assistlearn.demonstrations import Utterance
from assistlearn.ingest.audio import ingest_audio, read_audio, read_wav, resample
from assistlearn.ingest.recognize import (
    PocketSphinxRecognizer,
    Recognizer,
    make_recognizer,
    punctuate,
    read_transcript,
)
from assistlearn.ingest.segment import segment_speech
from assistlearn.labeling import label_utterance, label_utterances, write_utterances
from audio_support import LEX, TEA, Echo, heldout_lines, silence, write_wav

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
def espeak(text: str, path: Path) -> Path:
    subprocess.run(["espeak-ng", *VOICE, "-w", str(path), text], check=True, capture_output=True)
    return path


def speak(text: str, path: Path) -> tuple[np.ndarray, int]:
    """espeak-ng's rendering of ``text`` and its sample rate, leading and trailing silence trimmed."""
    audio = read_wav(espeak(text, path))
    loud = np.flatnonzero(np.abs(audio.samples) > 1e-3)
    return audio.samples[loud[0] : loud[-1] + 1], audio.rate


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
    return [(text, espeak(text, tmp / f"u{i:03d}.wav")) for i, text in enumerate(heldout_lines())]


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


# -- recognition and labels ----------------------------------------------------------
def test_any_object_with_transcribe_is_a_recognizer(conversation) -> None:
    echo = Echo("Maybe try the kettle.")
    assert isinstance(echo, Recognizer) and isinstance(PocketSphinxRecognizer(TEA), Recognizer)
    records = ingest_audio(conversation["path"], activity=TEA, recognizer=echo)
    assert echo.calls == len(records) == len(CONVERSATION)
    assert all(isinstance(r, Utterance) and r.audio == str(conversation["path"]) for r in records)  # unlabeled
    assert {r.speech_label.value for r in label_utterances(records, LEX)} == {"suggestive"}
    assert ingest_audio(conversation["path"], recognizer=Echo("")) == []  # nothing heard, nothing kept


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
    records = label_utterances(ingest_audio(conversation["path"], activity=TEA, recognizer=recognizer), LEX)
    assert [r.speech_label for r in records] == [label_utterance(text, LEX) for _, _, text in conversation["truth"]]
    assert [r.speech_label.value for r in records] == ["assertive", "assertive", "suggestive", "other", "suggestive"]
    for r, (start, end, _) in zip(records, conversation["truth"]):
        assert r.start < start + 0.05 < end - 0.05 < r.end
        assert set(r.to_dict()) == {"start", "end", "text", "speech_label"} and r.text
    out = write_utterances(records, tmp_path / "out" / "speech.json")
    assert json.loads(out.read_text()) == [r.to_dict() for r in records]
    assert [u.text for u in read_transcript(out)] == [r.text for r in records]


def test_stereo_44k_recording_gives_the_same_labels(conversation, recognizer, tmp_path) -> None:
    x = resample(conversation["samples"], conversation["rate"], 44100)
    path = write_wav(tmp_path / "stereo.wav", np.stack([x, x], axis=1), 44100, 24, extensible=True)
    labels = [r.speech_label.value for r in label_utterances(ingest_audio(path, activity=TEA, recognizer=recognizer), LEX)]
    assert labels == ["assertive", "assertive", "suggestive", "other", "suggestive"]


def test_heldout_labels_from_audio_match_labels_from_text(heldout, recognizer) -> None:
    agree, confusion = 0, defaultdict(int)
    for text, path in heldout:
        heard = " ".join(r.text for r in ingest_audio(path, activity=TEA, recognizer=recognizer))
        truth, got = label_utterance(text, LEX).value, label_utterance(heard, LEX).value
        agree += truth == got
        confusion[truth, got] += 1
    assert len(heldout) >= 40
    assert agree / len(heldout) >= 0.9, dict(confusion)
