#!/usr/bin/env python
"""Benchmark: recognition of caregiver speech across espeak-ng voices and speeds.

Each utterance of ``tests/data/recognition_utterances.txt`` (written by hand,
independently of the simulator's phrase banks, never used to build a language
model) is spoken by espeak-ng with every voice and speed asked for, into its own
WAV file, and run through :func:`assistlearn.ingest.audio.ingest_audio` for the
tea-making activity (voice detection, pocketsphinx with the domain language
model, :func:`~assistlearn.labeling.label_utterance` on the transcript). For
each voice x speed it prints the word error rate of the transcripts against the
written text (:func:`~assistlearn.ingest.recognize.word_errors`) and the
speech-label agreement: how often the label of the transcript equals the label
of the written text.

The language model is built from the activity file; with ``--db`` also from the
transcripts of that behavior repository's demonstrations of the activity, as
``ingest session`` and ``teach`` do. Run ``python benchmarks/bench_recognition.py
--help`` for the options.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from bench_speech_labels import read_lines, synthesize  # (this folder is on sys.path when run as a script)

ROOT = Path(__file__).resolve().parents[1]
UTTERANCES = ROOT / "tests" / "data" / "recognition_utterances.txt"
VOICES = ("en-us", "en", "en-gb-x-rp", "en-us+f3")
SPEEDS = (130, 160, 190)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Speak hand-written caregiver utterances with several espeak-ng voices and speeds, recognize "
        "them and print the word error rate and speech-label agreement per voice and speed.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--utterances", type=Path, default=UTTERANCES, help="one utterance per line, # comments")
    p.add_argument("--voices", nargs="+", default=list(VOICES), help="espeak-ng voices")
    p.add_argument("--speeds", nargs="+", type=int, default=list(SPEEDS), help="espeak-ng words per minute")
    p.add_argument("--db", default=None, help="behavior repository whose transcripts also train the model")
    p.add_argument("--general", action="store_true", help="use pocketsphinx's general English model instead")
    p.add_argument("--show", choices=("errors", "all", "none"), default="none", help="which utterances to print")
    return p.parse_args(argv)


def measure(recognizer, texts, voice, speed, activity, lexicon, show, tmp: Path) -> tuple[float, float]:
    """``(word error rate, label agreement)`` of one voice and speed."""
    from assistlearn.ingest.audio import ingest_audio
    from assistlearn.ingest.recognize import word_errors
    from assistlearn.labeling import label_utterance

    errors = words = agree = 0
    for i, text in enumerate(texts):
        wav = synthesize(text, tmp / f"{voice}-{speed}-{i:03d}.wav", voice, speed)
        heard = " ".join(r.text for r in ingest_audio(wav, activity=activity, recognizer=recognizer))
        e, n = word_errors(text, heard)
        errors, words = errors + e, words + n
        same = label_utterance(heard, lexicon) is label_utterance(text, lexicon)
        agree += same
        if show == "all" or (show == "errors" and (e or not same)):
            print(f"    {'ok ' if same else 'BAD'} {e}/{n} | {text} | {heard}")
    return errors / words, agree / len(texts)


def main(argv=None) -> int:
    args = parse_args(argv)
    from assistlearn.activities import load_activity
    from assistlearn.ingest.recognize import PocketSphinxRecognizer
    from assistlearn.labeling import DEFAULT_LEXICON, transcripts_by_label
    from assistlearn.repository import Repository

    activity = load_activity("tea-making")
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    said = {}
    if args.db:
        with Repository(args.db, create=False) as repo:
            said = transcripts_by_label(repo.demonstrations(activity=activity.name))
    model = "general" if args.general else "domain"
    recognizer = PocketSphinxRecognizer(activity, lexicon, language_model=model, transcripts=said)
    texts = read_lines(args.utterances)
    print(f"{len(texts)} utterances from {args.utterances.name}; {model} language model"
          f"{f' with {sum(map(len, said.values()))} transcripts of {args.db}' if args.db else ' from the activity file'}")  # fmt: skip
    print(f"{'voice':<12} {'wpm':>4} {'WER':>7} {'labels':>7}")
    results, t0 = [], time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for voice in args.voices:
            for speed in args.speeds:
                wer, agreement = measure(recognizer, texts, voice, speed, activity, lexicon, args.show, Path(tmp))
                results.append((wer, agreement))
                print(f"{voice:<12} {speed:>4} {wer:>7.1%} {agreement:>7.1%}", flush=True)
    wers, agreements = zip(*results)
    print(f"{'mean':<17} {sum(wers) / len(wers):>7.1%} {sum(agreements) / len(agreements):>7.1%}"
          f"   ({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
