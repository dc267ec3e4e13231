"""The domain language model the recognizer uses: a distribution over its vocabulary,
pronunciations, n-grams, and held-out sentences that no template produces.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from assistlearn.activities.lexicon import DEFAULT_LEXICON
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.ingest.language_model import (
    _GENERAL_COMMANDS,
    _GENERAL_PROPOSALS,
    _GENERAL_TALK,
    EOS,
    domain_sentences,
    ngram_counts,
    pronounce,
    read_dictionary,
    tokenize,
    write_language_model,
)
from assistlearn.labeling import label_utterance, transcripts_by_label
from assistlearn.states import SpeechLabel
from audio_support import LEX, TEA, heldout_lines
from words_support import OWN_PHRASES, load_dressing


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
    files = write_language_model(tmp_path, transcripts={SpeechLabel.OTHER: ["qzxv the teabag"]})
    assert "qzxv" in files.dropped and "qzxv" not in files.vocabulary and "qzxv" not in files.lm.read_text()
    assert "teabag" in tea_model.vocabulary and "teabag" in files.vocabulary
    prons = read_dictionary()
    assert pronounce("teabag", prons) == (f"{prons['tea'][0]} {prons['bag'][0]}",)
    dict_words = {line.split()[0].split("(")[0] for line in files.dictionary.read_text().splitlines()}
    assert dict_words == set(files.vocabulary)


def test_transcripts_are_given_by_label() -> None:
    with pytest.raises(ValueError, match="transcripts must map speech labels"):
        write_language_model("unused", transcripts=["Fill the kettle."])


@pytest.mark.parametrize("lexicon", [DEFAULT_LEXICON, LEX], ids=["default", "tea-making"])
def test_the_general_talk_carries_the_label_it_is_written_to_carry(lexicon) -> None:
    # The language model does not run the speech rule (it is a layer below it): its general
    # talk is written by label, and the rule agrees with how it is written.
    for label, lines in ((SpeechLabel.ASSERTIVE, _GENERAL_COMMANDS), (SpeechLabel.SUGGESTIVE, _GENERAL_PROPOSALS),
                         (SpeechLabel.OTHER, _GENERAL_TALK)):
        assert [s for s in lines if label_utterance(s, lexicon) is not label] == []


def test_dropped_words_break_the_ngrams() -> None:
    counts = ngram_counts([["fill", None, "kettle"]], 3)
    assert ("fill", "kettle") not in counts[1] and ("<s>", "fill") in counts[1] and ("kettle",) in counts[0]


def test_heldout_sentences_are_in_no_template() -> None:
    sentences = {s for group in domain_sentences(TEA, LEX).values() for s in group}
    assert not [t for t in heldout_lines() if " ".join(tokenize(t)) in sentences]


def test_the_model_of_another_activity_knows_its_words(tmp_path) -> None:
    # The dressing activity, asked about its jumper in its own words ("The jumper is on the bed."): the
    # model of its file alone knows its steps' words and its own phrases'; taught its simulated study's transcripts, as
    # `teach` and `ingest session` teach it from their repository, every word its caregivers said.
    activity = load_dressing(tmp_path, OWN_PHRASES)
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    demos = simulate_study(activity, StudyConfig(seed=0))
    said = {w for d in demos for u in d.utterances for w in tokenize(u.text)}
    steps = {w for s in activity.steps for w in tokenize(" ".join((s.action, *s.objects)))}
    plain = write_language_model(tmp_path / "plain", activity, lexicon)
    taught = write_language_model(tmp_path / "taught", activity, lexicon,
                                  transcripts=transcripts_by_label(demos, lexicon))  # fmt: skip
    assert steps - set(plain.vocabulary) == set() and {"bed", "wardrobe", "jumper"} <= said
    assert {"bed", "weather", "cold"} <= set(plain.vocabulary)  # only in the file's own phrases
    assert said - set(taught.vocabulary) == set()
