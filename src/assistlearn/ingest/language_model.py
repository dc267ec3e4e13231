"""A domain language model for recognizing caregiver speech about one activity.

A general English model transcribes the few words that decide a speech label
("maybe", "can you", "try", the opening verb) poorly, above all for synthetic
voices. The recognizer therefore uses a small n-gram model of the activity's own
talk, built in three steps:

1. **Sentences** (:func:`domain_sentences`): slot templates that combine the
   labeling lexicon (suggestive cues, imperative verbs, fillers, names) with the
   activity file's step actions and objects (and each step's verb with each of
   its objects, "make some tea"), and activity-independent talk (greetings,
   praise, social questions), and the activity file's own wording of its behaviors
   (``behaviors[].phrases``, by speech label), filled at each step the behavior is
   demonstrated at (:func:`~assistlearn.activities.wording.activity_phrases`), so
   that a model without a repository knows the words only they hold ("Is the jumper
   on the bed?"); to them :func:`write_language_model` adds what caregivers actually
   said, the ``transcripts`` by speech label (:func:`~assistlearn.labeling.transcripts_by_label`
   of a behavior repository's demonstrations). The model recombines their pieces, so it
   also recognizes sentences that no template spells out. Nothing comes from the simulator's built-in
   phrase banks. Each label's sentences get a weight (:func:`label_balance`) so
   that the model expects commands, proposals and other talk about equally often.
   Every template, and every line of the general talk, is written to carry one
   label; the model needs no more than that, so this layer does not run the
   speech rule (the labeling layer above labels the transcripts).
2. **Vocabulary**: every word needs a pronunciation in the bundled CMU
   dictionary. A missing compound of two dictionary words ("teabag" -> "tea" +
   "bag") gets the joined pronunciation; any other unknown word is dropped, and
   no n-gram spans the place where it was.
3. **Model** (:func:`arpa_text`): a backoff trigram model with absolute
   discounting and Kneser-Ney lower orders (:func:`continuation_counts`), as
   ARPA text; the unigrams are add-one smoothed, so any vocabulary word can
   follow any other.

:func:`write_language_model` writes the ARPA file and a dictionary of just the
vocabulary (far faster to load than the full dictionary) for pocketsphinx.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from .._files import write_private
from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon
from ..activities.wording import activity_phrases, gerund, said_objects
from ..activities.wording import words as tokenize
from ..errors import require
from ..states import SpeechLabel

if TYPE_CHECKING:
    from ..activities import Activity

BOS, EOS = "<s>", "</s>"

_PARTICLES = ("on", "off", "in", "out", "up", "down", "over", "back", "away", "here", "there", "now", "slowly")
_QUANTIFIERS = ("the", "your", "this", "that", "some", "a little", "a bit of", "more")
_STATES = (
    "ready", "hot", "warm", "cold", "full", "empty", "here", "there", "over there", "right here", "on", "off",
    "clean", "nice", "lovely", "too hot", "in the cupboard", "on the table", "next to you", "almost ready",
)  # fmt: skip
_PRONOUNS = ("it is", "that is", "this is", "it's", "that's", "it looks", "you are", "we are", "everything is")
_SUBJECTS = ("you", "we", "i", "i will", "we can", "you can", "we will", "i can", "you just", "we need to")
_GENERAL_COMMANDS = ("take your time", "be careful it is hot", "look over here")
_GENERAL_PROPOSALS = ("what would you like to do",)
_GENERAL_TALK = (
    "hello", "good morning", "good afternoon", "how are you", "how are you feeling", "how did you sleep",
    "how is your family", "how was your weekend", "what did you do today", "what do you think",
    "what comes next", "what do we do now", "what is next", "where did you put it", "do you remember",
    "do you need help", "are you okay", "are you tired", "are you comfortable", "is it too hot",
    "is that enough", "is that okay", "is everything alright", "you are doing well", "you are doing great",
    "you did it", "that was good", "that looks good", "that is right", "that is not right",
    "that is too much", "that is perfect", "it is hot", "it is ready", "it is almost ready", "it smells nice",
    "it is a nice day", "the weather is nice today", "it is raining outside", "i am here to help",
    "i can help you", "i will wait", "i will show you", "we are almost done", "we are nearly finished",
    "we did it together", "one more step", "only one more step", "there is no rush", "no need to hurry",
    "careful it is hot", "thank you very much", "you are welcome", "see you later",
    "i think you forgot something", "you already did that", "that goes over there", "that does not go there",
    "not that one", "the other one", "this one", "over here", "right here", "with me", "for me", "for you",
    "together", "a little more", "a little less", "yes please", "no thank you", "i see", "me too",
)  # fmt: skip
"""Activity-independent caregiver talk, by the label each is written to carry (commands, proposals, other):
the n-grams of everyday questions and praise."""


# -- sentences ------------------------------------------------------------------
def _cue_forms(cue: str, action: str, acting: str) -> tuple[str, ...]:
    """``cue`` followed by an action in the form that the cue takes."""
    first = cue.split()[0]
    if first in ("how", "what") or cue == "feel free":  # "how about stirring", "what about adding"
        return (f"{cue} {acting}",) if first != "feel" else (f"{cue} to {action}",)
    if cue in ("try", "maybe", "perhaps"):
        return (f"{cue} {action}", f"{cue} {acting}", f"{cue} to {action}", f"{cue} you could {action}")
    if first == "if":
        return (f"{cue} {action}", f"{cue} you can {action}", f"{cue} you could {action}")
    if cue in ("why not", "might want to", "would you like to", "would you want to", "do you want to"):
        return (f"{cue} {action}",)
    return (f"{cue} {action}", f"{cue} {action} now", f"{cue} {action} for me")


def domain_sentences(
    activity: Activity | None = None, lexicon: SpeechLexicon = DEFAULT_LEXICON
) -> dict[SpeechLabel, list[str]]:
    """The training sentences of the domain model (see the module docstring).

    Parameters
    ----------
    activity
        Its step ``action`` and ``objects`` fill the templates; without one, only
        the lexicon and the general talk are used.
    lexicon
        The labeling word lists; pass ``lexicon.for_activity(activity)`` to
        include the activity's step verbs (done by the recognizer).

    Returns
    -------
    dict
        Lowercase sentences without punctuation, in a fixed order, by the label
        their template is written to carry (the weighting of
        :func:`label_balance` needs no more than that).
    """
    steps = [] if activity is None else list(activity.steps)
    actions = [s.action.lower() for s in steps]
    objects = list(dict.fromkeys(o.lower() for s in steps for o in said_objects(s.action, s.objects)))
    objects = objects or ["one"]
    verbs = list(lexicon.imperative_verbs)
    negations = lexicon.negations or ("don't",)
    names = [*lexicon.names, *(f"{t} {n}" for t in lexicon.titles for n in lexicon.names)]
    commands, proposals, talk = list(_GENERAL_COMMANDS), list(_GENERAL_PROPOSALS), list(_GENERAL_TALK)

    # The activity's own verb-object pairs: each step's verb with each of its
    # objects, with every quantifier ("make some tea", "put the teabag").
    pairs = [(s.action.split()[0].lower(), o.lower()) for s in steps for o in s.objects]
    phrases = [f"{verb} {quant} {obj}" for verb, obj in pairs for quant in _QUANTIFIERS]

    # Commands: fillers, names and negations before an action or a verb + object.
    commands += [f"{p} {_PARTICLES[i % len(_PARTICLES)]}" for i, p in enumerate(phrases)]
    for action in actions:
        commands += [action, f"{action} please", f"{action} next", f"{action} first", f"go ahead and {action}",
                     f"remember to {action}", f"when you are ready {action}"]  # fmt: skip
        commands += [f"{f} {action}" for f in lexicon.fillers]
        commands += [f"{n} {action}" for n in names]
        commands += [f"{neg} forget to {action}" for neg in negations]
        talk += [f"it is time to {action}", f"the next step is to {action}", f"now we need to {action}",
                 f"you need to {action}", f"we are going to {action}", f"are you ready to {action}",
                 f"do you remember how to {action}", f"we still have to {action}",
                 f"i will help you {action}"]  # fmt: skip
    for i, verb in enumerate(verbs):
        for j, obj in enumerate(objects):
            particle = _PARTICLES[(i + j) % len(_PARTICLES)]
            quant = _QUANTIFIERS[(i + j) % len(_QUANTIFIERS)]
            commands += [f"{verb} the {obj}", f"{verb} {quant} {obj} {particle}"]
        commands += [f"{verb} it", f"{verb} it {_PARTICLES[i % len(_PARTICLES)]}", f"{verb} with me",
                     f"{negations[i % len(negations)]} {verb} it"]  # fmt: skip
        commands += [f"{f} {verb} it" for f in lexicon.fillers[i % 5 :: 5]]

    # Proposals: every cue before every action, and before a verb + object.
    # Each cue meets each verb with another object and quantifier, so that the
    # verbs and objects of the actions also meet in new pairs ("make some tea").
    for c, cue in enumerate(lexicon.suggestive_cues):
        for action in (*actions, *phrases[c % len(_QUANTIFIERS) :: len(_QUANTIFIERS)]):
            proposals += _cue_forms(cue, action, gerund(action))
        for i, verb in enumerate(verbs):
            obj = objects[(i + c) % len(objects)]
            quant = _QUANTIFIERS[(i + c) % len(_QUANTIFIERS)]
            for phrase in (f"{verb} the {obj}", f"{verb} {quant} {obj}"):
                proposals += _cue_forms(cue, phrase, gerund(phrase))

    # Questions and statements: openers other than a verb or a cue, so that the
    # model does not hear every sentence as a command or a proposal.
    for i, obj in enumerate(objects):
        talk += [f"do you want some {obj}", f"would you like some {obj}", f"would you like a {obj}",
                 f"would you like more {obj}", f"do you want a {obj}", f"do you like the {obj}",
                 f"do you take {obj}", f"do you need the {obj}", f"do you see the {obj}", f"where is the {obj}",
                 f"here is the {obj}", f"here is your {obj}", f"there is the {obj}", f"we need the {obj}",
                 f"you have the {obj}", f"no {obj}", f"what a lovely {obj}", f"that is a nice {obj}",
                 f"i have the {obj}"]  # fmt: skip
        for j, state in enumerate(_STATES):
            talk += [f"the {obj} is {state}", f"is the {obj} {state}", f"{_PRONOUNS[(i + j) % len(_PRONOUNS)]} {state}"]
        for j, verb in enumerate(verbs[i % 7 :: 7]):
            subject = _SUBJECTS[(i + j) % len(_SUBJECTS)]
            talk += [f"{subject} {verb} the {obj}", f"did you {verb} the {obj}", f"have you got the {obj}"]

    by_label = {SpeechLabel.ASSERTIVE: commands, SpeechLabel.SUGGESTIVE: proposals, SpeechLabel.OTHER: talk}
    if activity is not None:
        for label, texts in activity_phrases(activity, names).items():
            by_label[label] += texts
    return {label: [" ".join(w) for w in map(tokenize, texts) if w] for label, texts in by_label.items()}


def label_balance(groups: dict[SpeechLabel, list[str]]) -> dict[SpeechLabel, int]:
    """Whole-number weights that give each speech label about the same number of training sentences.

    The templates make far more proposals than statements (every cue with every
    verb); unweighted, the model would hear cue words and verbs where a
    sentence opens with "the" or "it", and the transcript's label would lean to
    suggestive and assertive.
    """
    largest = max((len(g) for g in groups.values()), default=1)
    return {label: max(1, round(largest / len(g))) if g else 1 for label, g in groups.items()}


# -- pronunciations --------------------------------------------------------------
def default_dictionary() -> Path:
    """The CMU pronouncing dictionary bundled with pocketsphinx."""
    pocketsphinx = require("pocketsphinx", None, "speech recognition")

    return Path(pocketsphinx.get_model_path()) / "en-us" / "cmudict-en-us.dict"


@lru_cache(maxsize=4)
def read_dictionary(path: str | Path | None = None) -> dict[str, tuple[str, ...]]:
    """``{word: (pronunciation, ...)}`` of a CMU-format dictionary (alternates ``word(2)`` merged)."""
    path = default_dictionary() if path is None else Path(path)
    prons: dict[str, list[str]] = defaultdict(list)
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            word, _, phones = line.partition(" ")
            if phones:
                if word.endswith(")") and "(" in word:  # "read(2)": an alternate pronunciation
                    word = word[: word.rindex("(")]
                prons[word.lower()].append(phones.strip())
    return {w: tuple(p) for w, p in prons.items()}


def pronounce(word: str, dictionary: dict[str, tuple[str, ...]]) -> tuple[str, ...]:
    """Pronunciations of ``word``; a missing compound of two known words (min. 3 letters) gets theirs joined."""
    if word in dictionary:
        return dictionary[word]
    for cut in range(3, len(word) - 2):
        head, tail = word[:cut], word[cut:]
        if head in dictionary and tail in dictionary:
            return (f"{dictionary[head][0]} {dictionary[tail][0]}",)
    return ()


# -- the n-gram model ------------------------------------------------------------
def ngram_counts(
    sentences: Iterable[Sequence[str | None]], order: int, weights: Iterable[int] | None = None
) -> list[Counter]:
    """``counts[n-1][ngram]`` for n = 1..order; ``None`` tokens (dropped words) break the n-grams.

    ``weights`` (default all 1) counts each sentence that many times.
    """
    counts = [Counter() for _ in range(order)]
    for words, weight in zip(sentences, weights if weights is not None else iter(lambda: 1, None)):
        tokens = [BOS, *words, EOS]
        for n in range(1, order + 1):
            for i in range(len(tokens) - n + 1):
                gram = tuple(tokens[i : i + n])
                if None not in gram and gram != (BOS,):
                    counts[n - 1][gram] += weight
    return counts


def continuation_counts(counts: list[Counter]) -> list[Counter]:
    """Kneser-Ney counts: below the top order, how many different words come before an n-gram.

    A word seen often but only in one place ("let's" opening a sentence) then
    gets little of the backoff mass, so the model does not put it in the middle
    of a sentence. An n-gram that opens a sentence, or follows a dropped word,
    keeps its own count.
    """
    out = [Counter() for _ in counts]
    out[-1] = Counter(counts[-1])
    for n in range(len(counts) - 1, 0, -1):
        left = Counter(gram[1:] for gram in counts[n])
        out[n - 1] = Counter({g: left.get(g) or c for g, c in counts[n - 1].items()})
    return out


def arpa_text(counts: list[Counter], vocabulary: Iterable[str], *, discount: float = 0.5) -> str:
    """A backoff n-gram model in ARPA format from :func:`ngram_counts`.

    Each seen n-gram (n > 1) keeps ``(count - discount) / count(history)``; the
    mass taken off goes to the (n-1)-gram distribution through the history's
    backoff weight, normalized over the words not seen after it. Unigrams are
    add-one smoothed over the vocabulary and ``</s>``.
    """
    if not 0.0 < discount < 1.0:
        raise ValueError(f"discount must be in (0, 1), got {discount}")
    order = len(counts)
    words = sorted(set(vocabulary) | {EOS})
    total = sum(counts[0].values()) + len(words)
    prob: list[dict[tuple[str, ...], float]] = [{(w,): (counts[0][(w,)] + 1) / total for w in words}]
    prob[0][(BOS,)] = 0.0
    history_total: list[Counter] = [Counter() for _ in range(order)]
    for n in range(2, order + 1):
        for gram, c in counts[n - 1].items():
            history_total[n - 1][gram[:-1]] += c
        prob.append({g: (c - discount) / history_total[n - 1][g[:-1]] for g, c in counts[n - 1].items()})

    def lower(gram: tuple[str, ...]) -> float:
        """P(last word | shorter history), backing off as needed."""
        p = prob[len(gram) - 1].get(gram)
        if p is not None:
            return p
        return backoff.get(gram[:-1], 1.0) * lower(gram[1:])

    backoff: dict[tuple[str, ...], float] = {}
    for n in range(2, order + 1):  # histories of length n-1, lower orders first
        seen: dict[tuple[str, ...], list[tuple[str, ...]]] = defaultdict(list)
        for gram in prob[n - 1]:
            seen[gram[:-1]].append(gram)
        for history, grams in seen.items():
            left = 1.0 - sum(prob[n - 1][g] for g in grams)
            lower_left = 1.0 - sum(lower(g[1:]) for g in grams)
            backoff[history] = left / lower_left if lower_left > 1e-12 else 1.0

    lines = ["\\data\\", *(f"ngram {n}={len(prob[n - 1])}" for n in range(1, order + 1)), ""]
    for n in range(1, order + 1):
        lines.append(f"\\{n}-grams:")
        for gram in sorted(prob[n - 1]):
            p = prob[n - 1][gram]
            logp = -99.0 if p <= 0.0 else math.log10(p)
            bow = backoff.get(gram) if n < order else None
            tail = f"\t{math.log10(bow):.4f}" if bow is not None and bow > 0.0 else ""
            lines.append(f"{logp:.4f}\t{' '.join(gram)}{tail}")
        lines.append("")
    lines.append("\\end\\")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class LanguageModelFiles:
    """Where :func:`write_language_model` put its files, and what it left out."""

    lm: Path
    """The ARPA n-gram model."""
    dictionary: Path
    """The pronunciation dictionary restricted to the model's vocabulary."""
    vocabulary: tuple[str, ...]
    dropped: tuple[str, ...]
    """Template words without a pronunciation, left out of the model."""


def write_language_model(
    directory: str | Path,
    activity: Activity | None = None,
    lexicon: SpeechLexicon = DEFAULT_LEXICON,
    *,
    order: int = 3,
    discount: float = 0.5,
    kneser_ney: bool = True,
    balance: bool = True,
    transcripts: Mapping[SpeechLabel, Iterable[str]] | None = None,
    dictionary: str | Path | None = None,
) -> LanguageModelFiles:
    """Build the domain model of an activity and write it for pocketsphinx.

    Parameters
    ----------
    directory
        Where to write ``domain.lm`` (ARPA) and ``domain.dict``.
    activity, lexicon
        See :func:`domain_sentences`.
    order
        The n-gram order (2 or 3 work well).
    discount
        Absolute discount of seen n-grams, in (0, 1).
    kneser_ney
        Use :func:`continuation_counts` for the lower orders (Kneser-Ney);
        otherwise plain counts.
    balance
        Weight the sentences by :func:`label_balance`.
    transcripts
        What caregivers said, by speech label: more training text, weighted
        with the templates of its label, e.g.
        :func:`~assistlearn.labeling.transcripts_by_label` of a repository's
        demonstrations or of a clinic's own phrases.
    dictionary
        A CMU-format dictionary; the one bundled with pocketsphinx by default.
    """
    if order < 1:
        raise ValueError(f"order must be at least 1, got {order}")
    prons = read_dictionary(dictionary)
    if transcripts is not None and not isinstance(transcripts, Mapping):
        raise ValueError(f"transcripts must map speech labels to texts (transcripts_by_label), got {transcripts!r:.60}")
    groups = domain_sentences(activity, lexicon)
    for label, texts in (transcripts or {}).items():
        groups[SpeechLabel(label)] += [" ".join(tokenize(text)) for text in texts]
    weight = label_balance(groups) if balance else dict.fromkeys(groups, 1)
    texts = [(s, weight[label]) for label, group in groups.items() for s in group]
    sentences = [s.split() for s, _ in texts]
    known = {w: pronounce(w, prons) for w in {w for s in sentences for w in s}}
    kept = [[w if known[w] else None for w in s] for s in sentences]
    vocabulary = tuple(sorted(w for w, p in known.items() if p))
    directory = Path(directory)
    lm, dict_path = directory / "domain.lm", directory / "domain.dict"
    counts = ngram_counts(kept, order, [w for _, w in texts])
    if kneser_ney:
        counts = continuation_counts(counts)
    write_private(lm, arpa_text(counts, vocabulary, discount=discount))  # words of the demonstrations: 0600
    entries = [f"{w if i == 0 else f'{w}({i + 1})'} {p}" for w in vocabulary for i, p in enumerate(known[w])]
    write_private(dict_path, "\n".join(entries) + "\n")
    return LanguageModelFiles(lm, dict_path, vocabulary, tuple(sorted(w for w, p in known.items() if not p)))
