#!/usr/bin/env python
"""Benchmark: speech labels from synthesized audio against labels from the text.

Each held-out utterance of ``tests/data/heldout_utterances.txt`` (hand-written,
never used to build a vocabulary or language model) is spoken by espeak-ng into
its own WAV file and run through :func:`assistlearn.ingest.audio.ingest_audio` for the
tea-making activity: voice detection, pocketsphinx with the domain language
model, and :func:`~assistlearn.labeling.label_utterance` on the transcript. The
label from audio is compared with ``label_utterance`` on the written text; the
agreement is the fraction of utterances where the two are equal.

With ``--baseline`` the same audio also goes through pocketsphinx's general
English language model (``language_model="general"``) for comparison.

Run ``python benchmarks/bench_speech_labels.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HELDOUT = ROOT / "tests" / "data" / "heldout_utterances.txt"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Speak the held-out utterances with espeak-ng, ingest each WAV and print how often the label "
        "from audio equals the label from the text.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--utterances", type=Path, default=HELDOUT, help="one utterance per line, # comments")
    p.add_argument("--voice", default="en-us", help="espeak-ng voice ('' for espeak-ng's default)")
    p.add_argument("--speed", type=int, default=150, help="espeak-ng words per minute")
    p.add_argument("--baseline", action="store_true", help="also run pocketsphinx's general language model")
    p.add_argument("--show", choices=("errors", "all", "none"), default="errors", help="which utterances to print")
    return p.parse_args(argv)


def read_lines(path: Path) -> list[str]:
    return [s for s in (line.strip() for line in path.read_text(encoding="utf-8").splitlines()) if s and s[0] != "#"]


def synthesize(text: str, path: Path, voice: str, speed: int) -> Path:
    voice_args = ["-v", voice] if voice else []
    subprocess.run(["espeak-ng", *voice_args, "-s", str(speed), "-w", str(path), text], check=True)
    return path


def evaluate(name, recognizer, files, texts, truths, lexicon, activity, show) -> float:
    from assistlearn.ingest import audio
    from assistlearn.labeling import label_utterance

    agree, confusion, t0 = 0, Counter(), time.perf_counter()
    for wav, text, truth in zip(files, texts, truths):
        records = audio.ingest_audio(wav, activity=activity, recognizer=recognizer)
        heard = " ".join(r.text for r in records)
        label = label_utterance(heard, lexicon).value
        agree += label == truth
        confusion[truth, label] += 1
        if show == "all" or (show == "errors" and label != truth):
            print(f"  {'ok ' if label == truth else 'BAD'} {truth:>10} -> {label:<10} | {text} | {heard}")
    elapsed = time.perf_counter() - t0
    print(f"{name}: {agree}/{len(texts)} labels agree = {agree / len(texts):.1%} "
          f"({elapsed:.1f} s, {elapsed / len(texts):.2f} s per utterance incl. decoder setup)")  # fmt: skip
    labels = ("suggestive", "assertive", "other")
    print("  text \\ audio " + "".join(f"{lab:>12}" for lab in labels))
    for t in labels:
        print(f"  {t:>12} " + "".join(f"{confusion[t, a]:>12}" for a in labels))
    return agree / len(texts)


def main(argv=None) -> int:
    args = parse_args(argv)
    from assistlearn.activities import load_activity
    from assistlearn.ingest.recognize import PocketSphinxRecognizer
    from assistlearn.labeling import DEFAULT_LEXICON, label_utterance

    activity = load_activity("tea-making")
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    texts = read_lines(args.utterances)
    truths = [label_utterance(t, lexicon).value for t in texts]
    print(f"{len(texts)} utterances from {args.utterances.name}: {dict(Counter(truths))}")
    print(f"voice: {args.voice or 'espeak-ng default'}, {args.speed} wpm; python {sys.version.split()[0]}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        files = [synthesize(t, Path(tmp) / f"u{i:03d}.wav", args.voice, args.speed) for i, t in enumerate(texts)]
        print(f"synthesis: {time.perf_counter() - t0:.1f} s")
        evaluate("domain LM", PocketSphinxRecognizer(activity, lexicon), files, texts, truths, lexicon, activity,
                 args.show)  # fmt: skip
        if args.baseline:
            general = PocketSphinxRecognizer(activity, lexicon, language_model="general")
            evaluate("general LM (baseline)", general, files, texts, truths, lexicon, activity, args.show)
    return 0


if __name__ == "__main__":
    sys.exit(main())
