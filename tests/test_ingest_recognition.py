"""Recognition with the domain model built from the activity file and caregivers' transcripts.

The model never learns from the simulator's phrase banks (its module does not
import them), learns the words of the transcripts it is given, and hears a
handful of utterances written apart from the phrase banks
(``tests/data/recognition_utterances.txt``) in two espeak-ng voices well enough
that a model without the activity file, a unigram model or pocketsphinx's
general model would fail (``docs/recognition.md`` has the full measurement,
``benchmarks/bench_recognition.py``).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.ingest.audio import ingest_audio
from assistlearn.ingest.language_model import domain_sentences, tokenize, write_language_model
from assistlearn.ingest.recognize import PocketSphinxRecognizer, word_errors
from assistlearn.labeling import DEFAULT_LEXICON, label_utterance, transcripts_by_label
from assistlearn.states import SpeechLabel
from audio_support import LEX, RECOGNITION, TEA, data_lines, synthesize
from words_support import OWN_PHRASES, load_dressing

HANDFUL = ("Would you like to make some tea?", "Could you turn on the tap for me?", "Turn the tap on.",
           "Put the teabag into your cup.", "The kettle is full now.", "I think the tea is ready.")  # fmt: skip
VOICES = (("en-us", 175), ("en-gb-x-rp", 160))


def test_the_model_does_not_import_the_simulator() -> None:
    code = ("import sys, assistlearn.ingest.recognize, assistlearn.ingest.language_model; "
            "print(sorted(m for m in sys.modules if m.startswith('assistlearn.demonstrations')))")  # fmt: skip
    loaded = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert "phrases" not in loaded and "study" not in loaded and "assistlearn.ingest" not in loaded


def test_transcripts_teach_the_model_their_words(tmp_path) -> None:
    demos = simulate_study(TEA, StudyConfig(n_demonstrators=1, seed=0))
    said = transcripts_by_label(demos, LEX)
    texts = [t for group in said.values() for t in group]
    assert texts and len(texts) == len(set(texts)) and set(texts) <= {u.text for d in demos for u in d.utterances}
    assert all(label_utterance(t, LEX) is label for label, group in said.items() for t in group)
    plain = write_language_model(tmp_path / "plain", TEA, LEX)
    taught = write_language_model(tmp_path / "taught", TEA, LEX,
                                  transcripts={SpeechLabel.OTHER: ["Tell me about your grandchildren."]})
    assert "grandchildren" not in plain.vocabulary and "grandchildren" in taught.vocabulary


def test_the_measured_utterances_are_in_no_training_sentence() -> None:
    lines = data_lines(RECOGNITION)
    sentences = {s for group in domain_sentences(TEA, LEX).values() for s in group}
    assert len(lines) >= 40 and set(HANDFUL) <= set(lines)
    assert not [t for t in lines if " ".join(tokenize(t)) in sentences]
    assert {label_utterance(t, LEX).value for t in lines} == {"suggestive", "assertive", "other"}


def test_word_errors_known_answers() -> None:
    assert word_errors("Would you like to make some tea?", "Would you like. Some tea.") == (2, 7)
    assert word_errors("fill the kettle", "fill the the kettle up") == (2, 3)
    assert word_errors("turn it on", "") == (3, 3) and word_errors("", "") == (0, 0)


@pytest.fixture(scope="module")
def heard(tmp_path_factory) -> dict[tuple[str, int], list[tuple[str, str]]]:
    """``(voice, speed) -> [(text, transcript)]`` of :data:`HANDFUL`."""
    tmp = tmp_path_factory.mktemp("recognition")
    recognizer = PocketSphinxRecognizer(TEA, LEX)
    out = {}
    for voice, speed in VOICES:
        wavs = [synthesize(t, tmp / f"{voice}-{i}.wav", voice, speed) for i, t in enumerate(HANDFUL)]
        out[voice, speed] = [(t, " ".join(r.text for r in ingest_audio(w, activity=TEA, recognizer=recognizer)))
                             for t, w in zip(HANDFUL, wavs)]  # fmt: skip
    return out


def test_a_handful_of_new_utterances_in_two_voices(heard) -> None:
    pairs = [p for voice in heard.values() for p in voice]
    errors, words = map(sum, zip(*(word_errors(t, h) for t, h in pairs)))
    agree = sum(label_utterance(t, LEX) is label_utterance(h, LEX) for t, h in pairs)
    # Measured: about 20% WER and 9 of 12 labels; without the activity file 60%, a unigram model 33%.
    assert errors / words <= 0.27, pairs
    assert agree >= 0.7 * len(pairs), pairs


def test_would_you_like_to_make_some_tea_is_a_proposal(heard) -> None:
    text, transcript = heard["en-us", 175][0]
    assert text == "Would you like to make some tea?"
    assert tokenize(transcript)[:4] == ["would", "you", "like", "to"] and "tea" in tokenize(transcript)
    assert label_utterance(transcript, LEX).value == "suggestive"


DRESSING_HANDFUL = ("Put your shirt on now.", "Would you like to wear the jumper?", "The roses in the garden are lovely.",
                    "Maybe pick a warm jumper from the wardrobe.", "Could you find your shoes?",
                    "Is the jumper on the bed?", "Pull your jumper on.")  # fmt: skip
"""Sentences about the dressing activity that neither its templates nor its transcripts hold."""


def test_another_activity_is_heard_in_its_own_words(tmp_path) -> None:
    # The model of the dressing activity's file and of its simulated study's transcripts, as `teach`
    # builds it: "bed" is only in the activity's own phrases. Measured: 17% WER, 7 of 7 labels.
    activity = load_dressing(tmp_path, OWN_PHRASES)
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    demos = simulate_study(activity, StudyConfig(seed=0))
    said = transcripts_by_label(demos, lexicon)
    assert not {t.lower() for t in DRESSING_HANDFUL} & {t.lower() for group in said.values() for t in group}
    recognizer = PocketSphinxRecognizer(activity, lexicon, transcripts=said)
    pairs = [(t, " ".join(r.text for r in ingest_audio(synthesize(t, tmp_path / f"{i}.wav", "en-us", 175),
                                                        activity=activity, recognizer=recognizer)))
             for i, t in enumerate(DRESSING_HANDFUL)]  # fmt: skip
    errors, words = map(sum, zip(*(word_errors(t, h) for t, h in pairs)))
    agree = sum(label_utterance(t, lexicon) is label_utterance(h, lexicon) for t, h in pairs)
    assert errors / words <= 0.27 and agree >= 0.8 * len(pairs), pairs
    assert "bed" in tokenize(dict(pairs)["Is the jumper on the bed?"]), pairs


def test_ingest_audio_hears_the_words_of_the_activity_s_own_phrases(tmp_path) -> None:
    # `ingest audio --activity` has no repository: "bed" and "weather" are only in the activity's
    # own phrases (behaviors[].phrases), which its model now holds; before, it could not hear them.
    from cli_support import assert_ok, run

    activity = load_dressing(tmp_path, OWN_PHRASES)
    wav = synthesize("The jumper is on the bed.", tmp_path / "said.wav", "en-us", 175)
    result = run("ingest", "audio", wav, "--activity", activity.source, "--out", tmp_path / "said.json")
    assert_ok(result)
    (heard,) = [line for line in result.stdout.splitlines() if " other " in line]  # before: "... on the buttons."
    assert "bed" in tokenize(heard), result.stdout
