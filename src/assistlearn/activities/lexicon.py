"""The word lists of caregivers' speech about an activity (:class:`SpeechLexicon`).

Two stages read them: the recognizer (:mod:`assistlearn.ingest`) builds its
language model around them and punctuates what it hears by them, and the speech
rule (:mod:`assistlearn.labeling.speech`) labels sentences by them. So they live
here, with the activity whose step verbs they take (:meth:`SpeechLexicon.for_activity`),
below both; the rule itself stays in the labeling layer.

Besides the lists, the lexicon answers the questions both stages ask of a run of
words: does it start with one of these phrases (:func:`starts_with`), what is left
after the leading fillers and names (:meth:`SpeechLexicon.strip_fillers`), is it
only fillers or a vocative (:meth:`SpeechLexicon.is_vocative_or_filler`), and does
it lead in before the main clause (:meth:`SpeechLexicon.leads_in`: "Okay, ...",
"Ms. Potts, ...", "When it boils, ...").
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
from .wording import words

if TYPE_CHECKING:
    from .model import Activity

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


def _phrases(values: Iterable[str]) -> tuple[tuple[str, ...], ...]:
    # Longest first, so that "and then" is stripped as one filler before "and".
    return tuple(sorted({tuple(words(v)) for v in values} - {()}, key=len, reverse=True))


@dataclass(frozen=True)
class SpeechLexicon:
    """The word lists of the speech rule (:mod:`assistlearn.labeling.speech`) and the recognizer.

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
            k: tuple(dict.fromkeys((*getattr(self, k), *(v.lower() for v in more)))) for k, more in lists.items()
        }
        return replace(self, **merged)

    def for_activity(self, activity: Activity) -> SpeechLexicon:
        """A copy that also knows the first word of every step's ``action`` as a verb.

        An activity file then needs no code change: "chat while the water boils"
        makes "Chat with me." imperative.
        """
        verbs = [w[0] for w in (words(s.action) for s in activity.steps) if w]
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
    def cue_phrases(self) -> tuple[tuple[str, ...], ...]:
        """The suggestive cues as word tuples, longest first."""
        return _phrases(self.suggestive_cues)

    @cached_property
    def filler_phrases(self) -> tuple[tuple[str, ...], ...]:
        """The fillers and names as word tuples, longest first."""
        return _phrases((*self.fillers, *self.names))

    @cached_property
    def subordinator_phrases(self) -> tuple[tuple[str, ...], ...]:
        """The openers of a leading clause as word tuples, longest first."""
        return _phrases(self.subordinators)

    @cached_property
    def negation_phrases(self) -> tuple[tuple[str, ...], ...]:
        """The openers of a negative imperative as word tuples, longest first."""
        return _phrases(self.negations)

    @cached_property
    def verb_set(self) -> frozenset[str]:
        """The imperative verbs, for membership tests."""
        return frozenset(self.imperative_verbs)

    @cached_property
    def title_pattern(self) -> re.Pattern[str]:
        """A title followed by its period ("Ms."), whose period does not end a sentence."""
        titles = "|".join(re.escape(t) for t in sorted(self.titles, key=len, reverse=True)) or "(?!)"
        return re.compile(rf"\b({titles})\.", re.IGNORECASE)

    def strip_fillers(self, tokens: Sequence[str]) -> list[str]:
        """``tokens`` without their leading fillers and names."""
        tokens = list(tokens)
        while tokens and (n := starts_with(tokens, self.filler_phrases)):
            tokens = tokens[n:]
        return tokens

    def is_vocative_or_filler(self, tokens: Sequence[str]) -> bool:
        """Are the words only fillers and names, or a vocative ("Ms. Potts")?"""
        rest = self.strip_fillers(tokens)
        return not rest or rest[0] in self.titles

    def leads_in(self, tokens: Sequence[str]) -> bool:
        """Do the words lead in before the main clause: fillers, a vocative, or a "when ..." clause?"""
        return self.is_vocative_or_filler(tokens) or bool(starts_with(tokens, self.subordinator_phrases))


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


def starts_with(tokens: Sequence[str], phrases: Iterable[tuple[str, ...]]) -> int:
    """Length of the first phrase that ``tokens`` starts with, 0 if none."""
    for p in phrases:
        if tuple(tokens[: len(p)]) == p:
            return len(p)
    return 0
