"""How an activity's steps are spoken of, and words about one step restated for another.

A step is named by its ``action`` ("put a teabag in the cup"), the action in
-ing form (:func:`gerund`: "putting a teabag in the cup") and its ``objects``
("teabag", "box", "cup"). A word is a step's *own* when it is a word of its
action or of its objects: "cup" is invite's own ("make a cup of tea") though it
is an object of other steps.

A text *names another step* (:func:`foreign_mentions`) when it holds another
step's action or its -ing form (unless that is this step's action too), or one
of another step's objects, singular or plural, that is not this step's own.

:func:`restatements` rewrites words said at one step for another: the source
step's action becomes the target's ("Maybe you forgot to put a teabag in the
cup?" -> "Maybe you forgot to decide on milk?") and its -ing form the target's;
then the sentences that still name another step's objects are left out, or else
each of the source's objects that the target does not own becomes the target's
object in the same position (cycling; "a"/"an" follow the new word). Only
candidates that name nothing of another step are offered; when none is (a third
step's objects, source objects where the target has none), the caller says
something step-neutral instead.

A *phrase* is a sentence said about a step, written with placeholders
(:data:`PLACEHOLDERS`) that :func:`fill_phrase` fills from the step: "Can you
{action}?" -> "Can you stir the tea?". The simulated caregivers word their
utterances this way, from their own phrase banks or from the activity file's
``behaviors[].phrases``; :func:`phrase_placeholders` checks a phrase's
placeholders, so that a misspelled one in a file is told at load, and
:func:`activity_phrases` fills a file's phrases at the steps they are said at (the
recognizer's language model learns their words).
"""

from __future__ import annotations

import re
import string
from collections import defaultdict
from collections.abc import Sequence
from functools import lru_cache

from ..states import SpeechLabel
from .model import Activity, Step

_WORD = re.compile(r"[a-z]+(?:'[a-z]+)?")


def gerund(action: str) -> str:
    """The action with its first word in -ing form: "stir the tea" -> "stirring the tea"."""
    verb, _, rest = action.partition(" ")
    v = verb.lower()
    if v.endswith("ie"):
        ing = v[:-2] + "ying"
    elif v.endswith("e") and not v.endswith(("ee", "ye", "oe")):
        ing = v[:-1] + "ing"
    elif len(re.findall(r"[aeiou]+", v)) == 1 and re.search(r"[^aeiou][aeiou][^aeiouwxy]$", v):
        ing = v + v[-1] + "ing"  # one-syllable consonant-vowel-consonant: stir, put, chat
    else:
        ing = v + "ing"
    return f"{ing} {rest}".strip()


PLACEHOLDERS: dict[str, str] = {
    "action": "the step's action",
    "acting": "the action with its first word in -ing form",
    "object": "one of the step's objects (the action's last word if it has none)",
    "name": "how the person assisted is addressed",
}
"""The placeholders of a phrase, and what each is filled with (:func:`fill_phrase`)."""


def phrase_placeholders(phrase: str) -> tuple[str, ...]:
    """The placeholders ``phrase`` uses, in order.

    Raises
    ------
    ValueError
        Naming what is wrong: an unknown placeholder (say ``{objects}``), a
        format spec or a lone brace (a literal brace is written ``{{``).
    """
    try:
        parsed = list(string.Formatter().parse(phrase))
    except ValueError as e:
        raise ValueError(f"{e} in {phrase!r} (a literal brace is written {{{{ or }}}})") from None
    used = []
    for _, name, spec, conversion in parsed:
        if name is None:
            continue
        if name not in PLACEHOLDERS or spec or conversion:
            shown = "{" + name + (f"!{conversion}" if conversion else "") + (f":{spec}" if spec else "") + "}"
            raise ValueError(f"unknown placeholder {shown} in {phrase!r} (choose from "
                             f"{', '.join('{' + p + '}' for p in PLACEHOLDERS)})")  # fmt: skip
        used.append(name)
    return tuple(used)


def fill_phrase(phrase: str, action: str, obj: str, name: str) -> str:
    """``phrase`` with its placeholders (:data:`PLACEHOLDERS`) filled for a step."""
    return phrase.format(action=action, acting=gerund(action), object=obj, name=name)


def said_objects(action: str, objects: Sequence[str]) -> tuple[str, ...]:
    """What a phrase about a step may name as its ``{object}``: the step's objects, or for a step
    without any the last word of its action ("stir the tea" -> "tea")."""
    return tuple(objects) or (action.split()[-1],)


def activity_phrases(activity: Activity, names: Sequence[str] = ()) -> dict[SpeechLabel, list[str]]:
    """The activity file's own phrases (``behaviors[].phrases``) by speech label, each filled at every
    step its behavior is demonstrated at (every step for a behavior without a demonstration) with
    each of the step's objects, ``{name}`` with each of ``names`` (left out without one)."""
    at: dict[str, list[str]] = defaultdict(list)
    for entry in activity.demonstrations:
        at[entry.behavior] += [s for s in entry.scenario.steps if s not in at[entry.behavior]]
    out: dict[SpeechLabel, list[str]] = defaultdict(list)
    for behavior in activity.behaviors:
        steps = [activity.steps[activity.step_index(s)] for s in at[behavior.id]] or list(activity.steps)
        for label, phrases in behavior.phrases.items():
            for phrase in phrases:
                for step in steps:
                    for i, obj in enumerate(said_objects(step.action, step.objects)):
                        name = names[i % len(names)] if names else ""
                        out[label].append(fill_phrase(phrase, step.action, obj, name))
    return {label: list(dict.fromkeys(texts)) for label, texts in out.items()}


def words(text: str) -> list[str]:
    """Lowercase words of a text, apostrophes kept ("Don't" -> "don't")."""
    return _WORD.findall(text.lower().replace("\u2019", "'"))


def own_words(step: Step) -> frozenset[str]:
    """The words of a step's action and objects, lowercase."""
    return frozenset(words(" ".join((step.action, *step.objects))))


@lru_cache(maxsize=1024)
def _pattern(phrase: str, plural: bool = False, article: bool = False) -> re.Pattern[str]:
    """``phrase`` as whole words, any case and spacing; optionally a plural ending and a leading a/an."""
    body = r"\s+".join(re.escape(w) for w in phrase.split())
    lead = r"(?:(?P<article>\b[Aa]n?)\s+)?" if article else ""
    tail = r"(?:e?s)?" if plural else ""
    return re.compile(rf"{lead}(?<![\w'])(?P<phrase>{body}{tail})(?![\w'])", re.IGNORECASE)


def _foreign_objects(activity: Activity, step: Step) -> list[str]:
    """Other steps' objects that are not ``step``'s own words, longest first."""
    own = own_words(step)
    found = {o.lower() for s in activity.steps if s is not step for o in s.objects if not set(words(o)) <= own}
    return sorted(found, key=lambda o: (-len(o), o))


def foreign_mentions(activity: Activity, text: str, step: str | int) -> tuple[str, ...]:
    """What ``text`` names of steps other than ``step``: their actions and objects (module docstring)."""
    here = activity.steps[activity.step_index(step)]
    named = []
    for s in activity.steps:
        if s is not here and s.action.lower() != here.action.lower():
            if _pattern(s.action).search(text) or _pattern(gerund(s.action)).search(text):
                named.append(s.action)
    named += [o for o in _foreign_objects(activity, here) if _pattern(o, plural=True).search(text)]
    return tuple(dict.fromkeys(named))


def _like(matched: str, new: str) -> str:
    """``new`` with a capital first letter where ``matched`` had one."""
    return new[:1].upper() + new[1:] if matched[:1].isupper() else new


def _replace(text: str, pattern: re.Pattern[str], new: str) -> str:
    def swap(m: re.Match[str]) -> str:
        article = m.groupdict().get("article")
        word = _like(m.group("phrase"), new)
        if not article:
            return word
        an = "an" if new[:1].lower() in "aeiou" else "a"
        return f"{_like(article, an)} {word}"

    return pattern.sub(swap, text)


_SENTENCE = re.compile(r"(?<=[.!?])\s+")
_TITLE = re.compile(r"\b(?:Mr|Mrs|Ms|Miss|Dr)\.$")


def _sentences(text: str) -> list[str]:
    """The sentences of a text, with their end marks; "Ms. Potts" is not split."""
    out: list[str] = []
    for piece in _SENTENCE.split(text.strip()):
        if out and _TITLE.search(out[-1]):
            out[-1] = f"{out[-1]} {piece}"
        else:
            out.append(piece)
    return out


def restatements(activity: Activity, text: str, source: str | None, target: str | int) -> list[str]:
    """``text``, said at step ``source``, worded for step ``target``: the candidates, best first.

    Parameters
    ----------
    activity
        The activity of both steps.
    text
        The words said at ``source``.
    source
        The step id the words were said at; ``None`` or an id the activity does
        not have: nothing is substituted, the text is only checked.
    target
        The step (id or index) the words are to fit.

    Returns
    -------
    list of str
        Each naming nothing of another step (:func:`foreign_mentions`), in
        order: the text with the source's action (and its -ing form) replaced
        by the target's; the same without its sentences that still name
        another step's objects ("Don't forget to turn the faucet on. Use the
        tap." -> "Don't forget to decide on milk."); the same with the source's
        objects replaced by the target's ("Maybe you would like some sugar?" ->
        "Maybe you would like some milk?"). Only ``[text]`` at the same step
        when it names nothing of another step; empty when nothing works. The
        caller picks the first that keeps what it needs, such as the speech
        label.
    """
    here = activity.steps[activity.step_index(target)]
    there = next((s for s in activity.steps if s.id == source), None)
    if there is not None and there is not here:
        for old, new in ((there.action, here.action), (gerund(there.action), gerund(here.action))):
            if old.lower() != new.lower():
                text = _replace(text, _pattern(old), new)
    kept = [s for s in _sentences(text) if not foreign_mentions(activity, s, here.id)]
    candidates = [text, " ".join(kept)]
    if there is not None and there is not here and here.objects:
        own = own_words(here)
        for i, obj in enumerate(there.objects):
            if not set(words(obj)) <= own:
                text = _replace(text, _pattern(obj, plural=True, article=True), here.objects[i % len(here.objects)])
        candidates.append(text)
    clean = [c for c in candidates if c and not foreign_mentions(activity, c, here.id)]
    return list(dict.fromkeys(clean))
