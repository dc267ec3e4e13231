"""Speech labels by the paper's wording rules ("Speech Labeling").

The rule, applied to the sentences of an utterance (split at ``.``, ``!``, ``?``,
``;``; a title such as "Ms." does not end a sentence):

1. **suggestive** if any sentence contains a suggestive cue: propositional
   wording such as "can you", "if you want", "try", "maybe" (whole words; the
   list is :attr:`~assistlearn.activities.lexicon.SpeechLexicon.suggestive_cues`);
2. otherwise **assertive** if every sentence that carries content is imperative
   ("exclusively imperative wording");
3. otherwise **other**: questions, statements, social talk.

A sentence is *imperative* when its first word, after leading fillers ("now",
"please", "okay", "next", "then", ...), a leading comma-separated vocative or
clause ("Ms. Potts, ...", "When it boils, ..."), is a verb in base form from
:attr:`SpeechLexicon.imperative_verbs`, or "don't"/"do not" followed by one. A
verb followed by a subject pronoun ("do you", "have you") is a question, not an
imperative. A sentence made only of fillers and interjections ("Great!", "Well
done, Ms. Potts.") carries no mood and is ignored by rule 2.

Several utterances of one demonstration are labeled as one speech
(:func:`label_speech`): suggestive if any sentence of any utterance has a cue,
assertive if every content sentence of every utterance is imperative, otherwise
other. This equals combining the per-utterance labels (any suggestive ->
suggestive; all assertive -> assertive; else other), except that an utterance
made only of interjections does not turn an imperative demonstration into "other".

The word lists are :class:`~assistlearn.activities.lexicon.SpeechLexicon`'s,
which the recognizer shares. :func:`label_utterances` labels what
:mod:`assistlearn.ingest.audio` heard, and :func:`transcripts_by_label` groups
what caregivers said for the recognizer's language model.

Two readings differ from a looser everyday sense and are kept because the paper
says "exclusively imperative": "You need to fill the kettle." is *other*, not
assertive. "Let's ..." and "let us ..." are suggestive cues (a proposal), not
imperatives. Both are lexicon entries a user can change.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .._files import write_private
from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon, starts_with
from ..activities.wording import words
from ..states import SpeechLabel

if TYPE_CHECKING:
    from ..demonstrations import Demonstration, Utterance

_SENTENCE_END = re.compile(r"[.!?;]+|\n+")
_SEGMENT = re.compile(r"[,:]|\s[-\u2013\u2014]\s")


# -- the rule -----------------------------------------------------------------
def _contains(tokens: Sequence[str], phrase: tuple[str, ...]) -> bool:
    n = len(phrase)
    return any(tuple(tokens[i : i + n]) == phrase for i in range(len(tokens) - n + 1))


def _sentences(text: str, lexicon: SpeechLexicon) -> list[list[list[str]]]:
    """Sentences as lists of comma segments as lists of lowercase words."""
    text = text.replace("\u2018", "'")  # (words() reads the closing quote as an apostrophe)
    text = lexicon.title_pattern.sub(r"\1", text)
    out = []
    for sentence in _SENTENCE_END.split(text):
        segments = [words(seg) for seg in _SEGMENT.split(sentence)]
        segments = [s for s in segments if s]
        if segments:
            out.append(segments)
    return out


def _is_imperative(segments: list[list[str]], lexicon: SpeechLexicon) -> bool:
    # Skip leading segments before a comma that cannot hold the main verb: fillers,
    # a vocative ("Ms. Potts", "John"), or a leading clause ("When it boils").
    while len(segments) > 1:
        head = segments[0]
        if lexicon.leads_in(head):
            segments = segments[1:]
        elif len(head) <= 3 and not (set(head) & lexicon.verb_set):
            segments = segments[1:]
        else:
            break
    head = lexicon.strip_fillers(segments[0])
    if n := starts_with(head, lexicon.negation_phrases):
        head = lexicon.strip_fillers(head[n:])
    if not head or head[0] not in lexicon.verb_set:
        return False
    return len(head) == 1 or head[1] not in lexicon.subject_pronouns


def _analyse(text: str, lexicon: SpeechLexicon) -> tuple[bool, int, int]:
    """``(has a suggestive cue, imperative sentences, content sentences)``."""
    cue, imperative, content = False, 0, 0
    for segments in _sentences(text, lexicon):
        tokens = [w for seg in segments for w in seg]
        if any(_contains(tokens, c) for c in lexicon.cue_phrases):
            cue = True
        if all(lexicon.is_vocative_or_filler(seg) for seg in segments):
            continue  # "Great!", "Well done, Ms. Potts."
        content += 1
        imperative += _is_imperative(segments, lexicon)
    return cue, imperative, content


def _label(cue: bool, imperative: int, content: int) -> SpeechLabel:
    if cue:
        return SpeechLabel.SUGGESTIVE
    if content and imperative == content:
        return SpeechLabel.ASSERTIVE
    return SpeechLabel.OTHER


def label_utterance(text: str, lexicon: SpeechLexicon = DEFAULT_LEXICON) -> SpeechLabel:
    """Label one utterance suggestive, assertive or other (see the module docstring).

    Examples
    --------
    >>> label_utterance("Now fill the kettle with water.").value
    'assertive'
    >>> label_utterance("Maybe try turning the kettle on.").value
    'suggestive'
    >>> label_utterance("Would you like some sugar?").value
    'other'
    """
    if not isinstance(text, str):
        raise ValueError(f"expected the utterance's text as a string, got {text!r}")
    return _label(*_analyse(text, lexicon))


def label_speech(utterances: Iterable[Utterance | str], lexicon: SpeechLexicon = DEFAULT_LEXICON) -> SpeechLabel:
    """Label the whole speech of a demonstration (see the module docstring).

    Parameters
    ----------
    utterances
        :class:`~assistlearn.demonstrations.Utterance` objects or plain strings.
    lexicon
        The word lists.

    Raises
    ------
    ValueError
        If there is no utterance: a demonstration without speech has no speech label.
    """
    cue, imperative, content, n = False, 0, 0, 0
    for u in utterances:
        c, i, k = _analyse(u if isinstance(u, str) else u.text, lexicon)
        cue, imperative, content, n = cue or c, imperative + i, content + k, n + 1
    if n == 0:
        raise ValueError("no utterances to label")
    return _label(cue, imperative, content)


# -- what was heard, and what was said -------------------------------------------
@dataclass(frozen=True)
class LabeledUtterance:
    """An utterance with its speech label: what ``ingest audio`` writes, one per utterance."""

    start: float
    end: float
    text: str
    speech_label: SpeechLabel

    def to_dict(self) -> dict[str, float | str]:
        """The JSON record of ``ingest audio``'s output (readable by :func:`~assistlearn.ingest.recognize.read_transcript`)."""
        return {"start": self.start, "end": self.end, "text": self.text, "speech_label": self.speech_label.value}


def label_utterances(utterances: Iterable[Utterance], lexicon: SpeechLexicon = DEFAULT_LEXICON) -> list[LabeledUtterance]:
    """Each utterance labeled on its own (:func:`label_utterance`), in order."""
    return [LabeledUtterance(u.start, u.end, u.text, label_utterance(u.text, lexicon)) for u in utterances]


def write_utterances(utterances: Iterable[LabeledUtterance], path: str | Path) -> Path:
    """Write labeled utterances to a JSON file: a list of :meth:`LabeledUtterance.to_dict` records."""
    records = [u.to_dict() for u in utterances]
    return write_private(Path(path), json.dumps(records, indent=2, ensure_ascii=False) + "\n")


def transcripts_by_label(
    demonstrations: Iterable[Demonstration], lexicon: SpeechLexicon = DEFAULT_LEXICON
) -> dict[SpeechLabel, list[str]]:
    """What caregivers said in ``demonstrations``, each text once in order, by its own label.

    The recognizer's language model learns from them, weighted by label
    (``transcripts`` of :func:`~assistlearn.ingest.language_model.write_language_model`).
    """
    said = dict.fromkeys(u.text for d in demonstrations for u in d.utterances if u.text.strip())
    out: dict[SpeechLabel, list[str]] = {label: [] for label in SpeechLabel}
    for text in said:
        out[label_utterance(text, lexicon)].append(text)
    return out
