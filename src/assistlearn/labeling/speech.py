"""Speech labels by the paper's wording rules ("Speech Labeling").

The rule, applied to the sentences of an utterance (split at ``.``, ``!``, ``?``,
``;``; a title such as "Ms." does not end a sentence):

1. **suggestive** if any sentence contains a suggestive cue: propositional
   wording such as "can you", "if you want", "try", "maybe" (whole words; the
   list is :attr:`SpeechLexicon.suggestive_cues`);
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

Two readings differ from a looser everyday sense and are kept because the paper
says "exclusively imperative": "You need to fill the kettle." is *other*, not
assertive. "Let's ..." and "let us ..." are suggestive cues (a proposal), not
imperatives. Both are lexicon entries a user can change.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._files import load_yaml
from ..errors import AssistlearnError
from ..states import SpeechLabel

if TYPE_CHECKING:
    from ..activities import Activity
    from ..demonstrations import Utterance

_SUGGESTIVE_CUES = (
    "can you", "could you", "can we", "could we", "shall we", "would you mind", "would you like to",
    "would you want to", "do you want to", "do you wanna", "if you want", "if you like", "if you'd like",
    "if you would like", "if you wish", "if you prefer", "try", "maybe", "perhaps", "how about",
    "what about", "why don't you", "why don't we", "why not", "you could", "you might", "you may",
    "might want to", "feel free", "let's", "let us",
)  # fmt: skip
_IMPERATIVE_VERBS = (
    "add", "ask", "be", "begin", "boil", "breathe", "bring", "carry", "chat", "check", "choose", "clean",
    "close", "come", "continue", "cover", "decide", "dip", "do", "drink", "drop", "dry", "empty", "enjoy",
    "fetch", "fill", "find", "finish", "focus", "follow", "forget", "get", "give", "go", "grab", "hand",
    "hang", "have", "heat", "help", "hold", "join", "keep", "lay", "leave", "let", "lift", "listen", "look",
    "lower", "make", "measure", "mind", "mix", "move", "open", "pass", "pick", "place", "plug", "point",
    "pour", "press", "pull", "push", "put", "raise", "reach", "relax", "remember", "remove", "repeat",
    "rest", "return", "rinse", "say", "scoop", "serve", "set", "shake", "show", "sip", "sit", "slow",
    "smell", "sprinkle", "squeeze", "stand", "start", "stay", "steep", "stir", "stop", "switch", "take",
    "talk", "taste", "tell", "think", "throw", "tip", "touch", "turn", "twist", "unplug", "unscrew", "use", "wait", "walk", "wash",
    "watch", "wipe",
)  # fmt: skip
_FILLERS = (
    "now", "please", "okay", "ok", "alright", "all right", "right", "next", "then", "and then", "and",
    "so", "first", "just", "after that", "oh", "oops", "well", "um", "uh", "hey", "hi", "hello", "yes",
    "yeah", "no", "sure", "great", "good", "perfect", "nice", "excellent", "wonderful", "lovely",
    "very good", "good job", "great job", "well done", "that's it", "there you go", "thank you", "thanks",
)  # fmt: skip
_TITLES = ("mr", "mrs", "ms", "miss", "dr")
_SUBJECT_PRONOUNS = ("you", "we", "they", "i", "he", "she")
_SUBORDINATORS = ("when", "once", "after", "before", "while", "if", "as soon as", "since", "until")
_NEGATIONS = ("don't", "dont", "do not", "never")

_SENTENCE_END = re.compile(r"[.!?;]+|\n+")
_SEGMENT = re.compile(r"[,:]|\s[-\u2013\u2014]\s")
_WORD = re.compile(r"[a-z]+(?:'[a-z]+)?")


def _phrases(values: Iterable[str]) -> tuple[tuple[str, ...], ...]:
    # Longest first, so that "and then" is stripped as one filler before "and".
    return tuple(sorted({tuple(_WORD.findall(v.lower())) for v in values} - {()}, key=len, reverse=True))


@dataclass(frozen=True)
class SpeechLexicon:
    """The word lists of the speech rule (see the module docstring).

    Every list holds lowercase words or phrases; matching is on whole words.
    Build your own with :meth:`from_yaml`, :func:`dataclasses.replace`, or
    :meth:`extended`.
    """

    suggestive_cues: tuple[str, ...] = _SUGGESTIVE_CUES
    """Propositional wording: any of these anywhere makes an utterance suggestive."""
    imperative_verbs: tuple[str, ...] = _IMPERATIVE_VERBS
    """Verbs in base form that open an imperative sentence."""
    fillers: tuple[str, ...] = _FILLERS
    """Words and phrases allowed before the verb; a sentence of only these is ignored."""
    titles: tuple[str, ...] = _TITLES
    """Titles of a vocative ("Ms. Potts, ..."): their period does not end a sentence."""
    names: tuple[str, ...] = ()
    """Names of the person assisted, allowed before the verb and in ignored sentences."""
    subject_pronouns: tuple[str, ...] = _SUBJECT_PRONOUNS
    """A verb followed by one of these is a question ("do you ..."), not an imperative."""
    subordinators: tuple[str, ...] = _SUBORDINATORS
    """Openers of a leading clause that is skipped before the verb ("When it boils, pour it.")."""
    negations: tuple[str, ...] = _NEGATIONS
    """Openers of a negative imperative ("Don't put the teabag in the kettle.")."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, str) or not all(isinstance(v, str) for v in value):
                raise ValueError(f"SpeechLexicon.{f.name} must be a list of strings, got {value!r}")
            # Lists from YAML arrive as lists; the lexicon stays hashable and immutable.
            object.__setattr__(self, f.name, tuple(v.strip().lower() for v in value))

    # -- building ------------------------------------------------------------
    def extended(self, **lists: Iterable[str]) -> SpeechLexicon:
        """A copy with words added to the named lists, e.g. ``extended(names=["ms potts"])``."""
        unknown = set(lists) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown SpeechLexicon lists {sorted(unknown)}")
        merged = {
            k: tuple(dict.fromkeys((*getattr(self, k), *(v.lower() for v in words)))) for k, words in lists.items()
        }
        return replace(self, **merged)

    def for_activity(self, activity: Activity) -> SpeechLexicon:
        """A copy that also knows the first word of every step's ``action`` as a verb.

        An activity file then needs no code change: "chat while the water boils"
        makes "Chat with me." imperative.
        """
        verbs = [w[0] for w in (_WORD.findall(s.action.lower()) for s in activity.steps) if w]
        return self.extended(imperative_verbs=verbs)

    def to_dict(self) -> dict[str, list[str]]:
        """The lists as a YAML/JSON-ready dict (the format of :meth:`from_yaml`)."""
        return {k: list(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SpeechLexicon:
        """Build from :meth:`to_dict` output; missing lists keep their defaults.

        With ``extend: true`` the given lists are added to the defaults instead
        of replacing them.
        """
        data = dict(data)
        extend = bool(data.pop("extend", False))
        return cls().extended(**data) if extend else cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path) -> SpeechLexicon:
        """Load a lexicon from a YAML mapping of list names to lists of words.

        Raises
        ------
        AssistlearnError
            Naming the file and the field if it is not such a mapping.
        """
        return cls.from_dict(load_yaml(path, LEXICON_SCHEMA, error=AssistlearnError))

    # -- matching (derived once per lexicon) -----------------------------------
    @cached_property
    def _cues(self) -> tuple[tuple[str, ...], ...]:
        return _phrases(self.suggestive_cues)

    @cached_property
    def _fillers(self) -> tuple[tuple[str, ...], ...]:
        return _phrases((*self.fillers, *self.names))

    @cached_property
    def _subordinators(self) -> tuple[tuple[str, ...], ...]:
        return _phrases(self.subordinators)

    @cached_property
    def _negations(self) -> tuple[tuple[str, ...], ...]:
        return _phrases(self.negations)

    @cached_property
    def _verbs(self) -> frozenset[str]:
        return frozenset(self.imperative_verbs)

    @cached_property
    def _title_pattern(self) -> re.Pattern[str]:
        titles = "|".join(re.escape(t) for t in sorted(self.titles, key=len, reverse=True)) or "(?!)"
        return re.compile(rf"\b({titles})\.", re.IGNORECASE)


LEXICON_SCHEMA: dict = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "extend": {"type": "boolean"},
        **{f.name: {"type": "array", "items": {"type": "string"}} for f in fields(SpeechLexicon)},
    },
}
"""JSON schema of a lexicon YAML file."""

DEFAULT_LEXICON = SpeechLexicon()
"""The built-in lists."""


# -- the rule -----------------------------------------------------------------
def _starts_with(tokens: Sequence[str], phrases: Iterable[tuple[str, ...]]) -> int:
    """Length of the first phrase that ``tokens`` starts with, 0 if none."""
    for p in phrases:
        if tuple(tokens[: len(p)]) == p:
            return len(p)
    return 0


def _strip(tokens: list[str], phrases: Iterable[tuple[str, ...]]) -> list[str]:
    phrases = tuple(phrases)
    while tokens and (n := _starts_with(tokens, phrases)):
        tokens = tokens[n:]
    return tokens


def _contains(tokens: Sequence[str], phrase: tuple[str, ...]) -> bool:
    n = len(phrase)
    return any(tuple(tokens[i : i + n]) == phrase for i in range(len(tokens) - n + 1))


def _sentences(text: str, lexicon: SpeechLexicon) -> list[list[list[str]]]:
    """Sentences as lists of comma segments as lists of lowercase words."""
    text = text.replace("\u2019", "'").replace("\u2018", "'")
    text = lexicon._title_pattern.sub(r"\1", text)
    out = []
    for sentence in _SENTENCE_END.split(text):
        segments = [_WORD.findall(seg.lower()) for seg in _SEGMENT.split(sentence)]
        segments = [s for s in segments if s]
        if segments:
            out.append(segments)
    return out


def _is_vocative_or_filler(segment: list[str], lexicon: SpeechLexicon) -> bool:
    rest = _strip(segment, lexicon._fillers)
    return not rest or rest[0] in lexicon.titles


def _is_imperative(segments: list[list[str]], lexicon: SpeechLexicon) -> bool:
    # Skip leading segments before a comma that cannot hold the main verb: fillers,
    # a vocative ("Ms. Potts", "John"), or a leading clause ("When it boils").
    while len(segments) > 1:
        head = segments[0]
        if _is_vocative_or_filler(head, lexicon) or _starts_with(head, lexicon._subordinators):
            segments = segments[1:]
        elif len(head) <= 3 and not (set(head) & lexicon._verbs):
            segments = segments[1:]
        else:
            break
    words = _strip(list(segments[0]), lexicon._fillers)
    if n := _starts_with(words, lexicon._negations):
        words = _strip(words[n:], lexicon._fillers)
    if not words or words[0] not in lexicon._verbs:
        return False
    return len(words) == 1 or words[1] not in lexicon.subject_pronouns


def _analyse(text: str, lexicon: SpeechLexicon) -> tuple[bool, int, int]:
    """``(has a suggestive cue, imperative sentences, content sentences)``."""
    cue, imperative, content = False, 0, 0
    for segments in _sentences(text, lexicon):
        words = [w for seg in segments for w in seg]
        if any(_contains(words, c) for c in lexicon._cues):
            cue = True
        if all(_is_vocative_or_filler(seg, lexicon) for seg in segments):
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
