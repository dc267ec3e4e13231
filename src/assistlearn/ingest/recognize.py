"""Speech recognizers, and transcripts the user already has.

A recognizer is anything with ``transcribe(audio_16k) -> str`` (:class:`Recognizer`);
:func:`~assistlearn.ingest.audio.ingest_audio` calls it once per utterance.
The engine here is pocketsphinx, offline and pip-installable, with a language
model built from the activity (:mod:`.language_model`); another engine (a cloud
API such as the paper's IBM Watson, Whisper, Vosk) only needs a class with that
one method, and :data:`RECOGNIZERS` gives it a name for the command line.

Recognizers return words without punctuation, but the speech rule reads
sentences ("exclusively imperative" is judged per sentence). The pocketsphinx
recognizer therefore puts a sentence end where the speaker paused for at least
``sentence_pause`` seconds, and a comma instead when the words before the pause
are only fillers or a name ("Okay, ...", "Ms. Potts, ...") or open a leading
clause ("When it boils, ..."), or when a single word follows it (:func:`punctuate`).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .._files import read_text
from .._syntax import JSONProblem, parse_json
from .._text import excerpt
from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon
from ..demonstrations.record import Utterance
from ..errors import AudioError, UsageError, require
from .language_model import default_dictionary, tokenize, write_language_model
from .segment import to_pcm16

if TYPE_CHECKING:
    from ..activities import Activity
    from ..states import SpeechLabel

FRAME_S = 0.01
"""Seconds per pocketsphinx frame (its default 100 frames per second)."""


@runtime_checkable
class Recognizer(Protocol):
    """A speech-to-text engine."""

    def transcribe(self, audio_16k: np.ndarray) -> str:
        """The words of one utterance: mono float samples in [-1, 1] at 16 kHz."""
        ...


class PocketSphinxRecognizer:
    """Pocketsphinx with the bundled US English acoustic model.

    Parameters
    ----------
    activity
        The activity spoken about; its actions and objects shape the language model.
    lexicon
        The labeling word lists the model is built around (cue words,
        imperative verbs, fillers, names); :data:`DEFAULT_LEXICON` if None.
    transcripts
        What caregivers said about the activity, by speech label, e.g. the
        utterances of a behavior repository's demonstrations
        (:func:`~assistlearn.labeling.transcripts_by_label`); the domain model
        learns from them too.
    language_model
        ``"domain"`` (default): the activity's n-gram model, see
        :mod:`.language_model`. ``"general"``: pocketsphinx's general English
        model and full dictionary, a baseline. Or the path of an ARPA or binary
        model of your own, used with the bundled dictionary.
    lm_options
        Settings of the domain model: keyword arguments of
        :func:`.language_model.write_language_model` (``order``, ``discount``,
        ``kneser_ney``, ``balance``).
    language_weight
        How much the language model counts against the acoustics (pocketsphinx's ``lw``).
    sentence_pause
        Seconds of pause that end a sentence in the transcript (see the module
        docstring); ``None`` leaves the words unpunctuated.
    noise_floor
        Level of the seeded noise added before decoding, in dB below the
        utterance's peak (see :meth:`words`).
    options
        More pocketsphinx settings, e.g. ``beam=1e-60``.

    The decoder is built on the first :meth:`transcribe` and then reused.
    """

    def __init__(
        self,
        activity: Activity | None = None,
        lexicon: SpeechLexicon | None = None,
        *,
        transcripts: Mapping[SpeechLabel, Iterable[str]] | None = None,
        language_model: str | Path = "domain",
        lm_options: dict[str, Any] | None = None,
        language_weight: float = 6.5,
        sentence_pause: float | None = 0.3,
        noise_floor: float = -48.0,
        **options: Any,
    ) -> None:
        self.activity = activity
        self.lexicon = DEFAULT_LEXICON if lexicon is None else lexicon
        self.transcripts = {label: tuple(texts) for label, texts in (transcripts or {}).items()}
        self.language_model = language_model
        self.lm_options = dict(lm_options or {})
        self.language_weight = language_weight
        self.sentence_pause = sentence_pause
        self.noise_floor = noise_floor
        self.options = options
        self._decoder = None

    def _build(self):
        pocketsphinx = require("pocketsphinx", None, "speech recognition")

        model = Path(pocketsphinx.get_model_path()) / "en-us"
        settings = dict(hmm=str(model / "en-us"), samprate=16000, lw=self.language_weight, loglevel="FATAL")
        settings.update(self.options)
        if self.language_model == "general":
            return pocketsphinx.Decoder(lm=str(model / "en-us.lm.bin"), dict=str(default_dictionary()), **settings)
        if self.language_model != "domain":
            return pocketsphinx.Decoder(lm=str(self.language_model), dict=str(default_dictionary()), **settings)
        # Pocketsphinx reads both files when the decoder is made, so they can go right after.
        with tempfile.TemporaryDirectory(prefix="assistlearn-lm-") as tmp:
            files = write_language_model(tmp, self.activity, self.lexicon, transcripts=self.transcripts,
                                         **self.lm_options)
            return pocketsphinx.Decoder(lm=str(files.lm), dict=str(files.dictionary), **settings)

    def words(self, audio_16k: np.ndarray) -> list[tuple[str, float, float]]:
        """The recognized words with their start and end in seconds (fillers and silences left out)."""
        if self._decoder is None:
            self._decoder = self._build()
        decoder = self._decoder
        # Digital silence (exact zeros, as in synthesized or edited audio) upsets the
        # noise and cepstral normalization, which then hear words as silence; a
        # seeded noise floor like a quiet room's avoids it.
        audio = np.asarray(audio_16k, dtype=np.float64)
        level = float(np.abs(audio).max(initial=0.0)) * 10.0 ** (self.noise_floor / 20.0)
        audio = audio + np.random.default_rng(0).normal(0.0, level, len(audio))
        decoder.start_utt()
        decoder.process_raw(to_pcm16(audio).tobytes(), full_utt=True)
        decoder.end_utt()
        if decoder.hyp() is None:
            return []
        return [
            (s.word.split("(")[0], s.start_frame * FRAME_S, (s.end_frame + 1) * FRAME_S)
            for s in decoder.seg()
            if not s.word.startswith(("<", "["))
        ]

    def transcribe(self, audio_16k: np.ndarray) -> str:
        """The utterance as text, punctuated at long pauses (see the module docstring)."""
        return punctuate(self.words(audio_16k), self.lexicon, self.sentence_pause)


def punctuate(
    words: list[tuple[str, float, float]], lexicon: SpeechLexicon = DEFAULT_LEXICON, pause: float | None = 0.3
) -> str:
    """Join timed words into text, with ``.`` or ``,`` at pauses of at least ``pause`` seconds.

    A comma, not a sentence end, follows a clause that leads in (see the module
    docstring) and comes before a clause of one word, which is more often a
    word split off by a hesitation than a sentence of its own.
    """
    clauses: list[list[str]] = []
    for i, (word, start, _) in enumerate(words):
        if not clauses or (pause is not None and start - words[i - 1][2] >= pause):
            clauses.append([])
        clauses[-1].append(word)
    text = ""
    for i, clause in enumerate(clauses):
        if i:
            # The speech rule's own test of what leads in, so punctuation and labeling agree.
            ends = not lexicon.leads_in(clauses[i - 1]) and len(clause) > 1
            text += ". " if ends else ", "
        text += " ".join(clause)
    return ". ".join(s[:1].upper() + s[1:] for s in text.split(". ")) + ("." if text else "")


def word_errors(reference: str, hypothesis: str) -> tuple[int, int]:
    """``(substitutions + deletions + insertions, words in reference)`` between two texts.

    The word-level edit distance, on lowercase words without punctuation; the
    word error rate of a set of utterances is the sum of the first numbers over
    the sum of the second.
    """
    ref, hyp = tokenize(reference), tokenize(hypothesis)
    row = list(range(len(hyp) + 1))
    for i, r in enumerate(ref, start=1):
        diagonal, row[0] = row[0], i
        for j, h in enumerate(hyp, start=1):
            diagonal, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, diagonal + (r != h))
    return row[-1], len(ref)


# -- other engines ---------------------------------------------------------------
RECOGNIZERS: dict[str, Callable[..., Recognizer]] = {
    "pocketsphinx": PocketSphinxRecognizer,
    "pocketsphinx-general": lambda activity=None, lexicon=None, **kw: PocketSphinxRecognizer(
        activity, lexicon, language_model="general", **kw
    ),
}
"""Recognizers by name: ``RECOGNIZERS[name](activity, lexicon, **options)``. Add an engine here."""


def make_recognizer(
    name: str = "pocketsphinx", activity: Activity | None = None, lexicon: SpeechLexicon | None = None, **options
) -> Recognizer:
    """The recognizer registered as ``name`` in :data:`RECOGNIZERS`."""
    try:
        factory = RECOGNIZERS[name]
    except KeyError:
        raise UsageError(f"unknown recognizer {name!r} (choose from {', '.join(RECOGNIZERS)})") from None
    return factory(activity, lexicon, **options)


# -- transcripts -----------------------------------------------------------------
MAX_TRANSCRIPT_BYTES = 4 * 2**20
"""The largest transcript read: hours of speech take well under a megabyte."""
MAX_UTTERANCE_CHARS = 5_000
"""The longest utterance of a transcript: some five minutes of speech without a pause; the
speech labels of megabytes of text on one line took a minute to find."""


def read_transcript(path: str | Path) -> list[Utterance]:
    """Read a transcript: its utterances, in the file's order.

    Two formats:

    * text: one utterance per line, ``start end text`` with times in seconds,
      separated by spaces or tabs (an Audacity label track exported as text);
      blank lines and lines starting with ``#`` are skipped;
    * JSON (``.json``, or text starting with ``[`` or ``{``): a list of objects
      with ``start``, ``end`` and ``text``, or ``{"utterances": [...]}``; a record may also
      carry ``speech_label`` (``ingest audio`` writes it; the label is worked out again),
      and any other key is refused, as in the project's other files (a misspelled key
      is not dropped unseen).

    Raises
    ------
    AudioError
        Naming the file and the line (text) or record and field (JSON).
    """
    path = Path(path)
    content = read_text(path, error=AudioError, limit=MAX_TRANSCRIPT_BYTES, limit_note="for a transcript")
    if path.suffix.lower() == ".json" or content.lstrip()[:1] in ("[", "{"):
        return _json_transcript(path, content)
    out = []
    # Lines as an editor numbers them: a form feed or U+2028 inside a line does not start another.
    for n, line in enumerate(content.split("\n"), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split(None, 2)

        def fail(problem: str) -> AudioError:
            return AudioError(f"line {n}: {problem}", file=path)  # not the line: it may be anything

        if len(parts) < 3:
            raise fail("expected 'start end text'")
        try:
            start, end = float(parts[0]), float(parts[1])
        except ValueError:
            raise fail("start and end must be seconds") from None
        _check_times(start, end, lambda problem, field: fail(problem))  # a line has no fields
        _check_text(parts[2], fail)
        out.append(Utterance(start, end, parts[2]))
    return out


def check_within(utterances: list[Utterance], duration: float, *, transcript: str | Path, recording: str | Path) -> None:
    """Refuse a transcript of another recording: an utterance that ends after ``recording`` does
    (``duration`` seconds; a tenth of a second is allowed for rounding)."""
    for i, u in enumerate(utterances):
        if u.end > duration + 0.1:
            raise AudioError(f"utterance {i + 1} ends at {u.end:g} s, after {recording} ends ({duration:.2f} s): "
                             "a transcript of another recording?", file=transcript)


def _json_transcript(path: Path, content: str) -> list[Utterance]:
    try:
        data = parse_json(content)
    except JSONProblem as e:
        where = "" if e.line is None else f"line {e.line}: "
        raise AudioError(f"{where}invalid JSON ({e.problem})", file=path) from None
    if isinstance(data, dict):
        if "utterances" in data:
            _check_keys(data, ("utterances",), path, None, "the object holds only 'utterances', a list of them")
        data = data.get("utterances")
    if not isinstance(data, list):
        raise AudioError("expected a list of utterances or {'utterances': [...]}", file=path)
    out = []
    for i, item in enumerate(data):
        if not isinstance(item, dict):
            raise AudioError("expected an object with start, end and text", file=path, record=i)
        for key, kind in (("start", (int, float)), ("end", (int, float)), ("text", str)):
            if not isinstance(item.get(key), kind) or isinstance(item.get(key), bool):
                what = "seconds" if key != "text" else "a string"
                raise AudioError(f"must be {what}, got {item.get(key)!r}", file=path, record=i, field=key)
        _check_keys(item, UTTERANCE_KEYS, path, i, "an utterance has start, end, text and, as `ingest audio` "
                    "writes it, speech_label")
        start, end = float(item["start"]), float(item["end"])
        _check_times(start, end, lambda p, field, i=i: AudioError(p, file=path, record=i, field=field))
        _check_text(item["text"], lambda p, i=i: AudioError(p, file=path, record=i, field="text"))
        out.append(Utterance(start, end, item["text"]))
    return out


UTTERANCE_KEYS = ("start", "end", "text", "speech_label")
"""The keys of a JSON transcript's record (``speech_label``: of ``ingest audio``'s output, read back)."""


def _check_keys(item: dict, known: tuple[str, ...], path: Path, record: int | None, known_note: str) -> None:
    """Refuse a key of ``item`` not in ``known``, naming it (a misspelled one is not dropped unseen)."""
    for key in item:
        if key not in known:
            shown = key if key.isprintable() and len(key) <= 40 else excerpt(key)  # a key may be anything
            raise AudioError(f"unknown field ({known_note})", file=path, record=record, field=shown)


def _check_times(start: float, end: float, fail: Callable[[str, str], AudioError]) -> None:
    """``fail(problem, field)`` unless ``0 <= start <= end``, both finite; the field is the one at fault:
    ``start`` when it is no time at all (NaN, infinite, negative), else ``end``."""
    if not (np.isfinite(start) and np.isfinite(end)) or start < 0 or end < start:
        field = "start" if not np.isfinite(start) or start < 0 else "end"
        raise fail(f"times must satisfy 0 <= start <= end, got {start} {end}", field)


def _check_text(text: str, fail: Callable[[str], AudioError]) -> None:
    if len(text) > MAX_UTTERANCE_CHARS:
        raise fail(f"an utterance of {len(text):,} characters: more than one stretch of speech holds "
                   f"({MAX_UTTERANCE_CHARS:,} at most; split it at its pauses)")
