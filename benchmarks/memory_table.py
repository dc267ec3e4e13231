"""What the memory benchmarks share: a measurement in a fresh process, and the table of its peaks as
ratios against the input file's size and against the baseline measured in the same run."""

from __future__ import annotations

import json
import subprocess
import sys


def measure(script: str, *args: str) -> dict:
    """Run ``script`` (Python source) with ``args`` in a fresh interpreter; the JSON object it prints
    (``peak``: traced bytes, ``rss``: growth of the maximum resident set, bytes, and anything else)."""
    done = subprocess.run([sys.executable, "-c", script, *args], check=True, capture_output=True, text=True)
    return json.loads(done.stdout)


def print_table(found: dict[str, dict], size: int) -> None:
    """One row per measurement of ``found`` (the first is the baseline): traced and resident peaks in MB,
    as multiples of ``size`` and of the baseline's."""
    base = next(iter(found.values()))
    width = max(len(what) for what in found) + 2
    print(f"{'measured':<{width}} {'traced MB':>9} {'x file':>7} {'x baseline':>10} {'RSS MB':>8} {'x file':>7} "
          f"{'x baseline':>10}")
    for what, got in found.items():
        print(f"{what:<{width}} {got['peak'] / 2**20:9.1f} {got['peak'] / size:7.2f} "
              f"{got['peak'] / max(base['peak'], 1):10.2f} {got['rss'] / 2**20:8.1f} {got['rss'] / size:7.2f} "
              f"{got['rss'] / max(base['rss'], 1):10.2f}")


def check_ratio(what: str, ratio: float, max_ratio: float | None) -> int:
    """The exit status: 1 (and why) if ``ratio``, a peak over the file's size, exceeds ``max_ratio``; else 0."""
    if max_ratio is not None and ratio > max_ratio:
        print(f"{what}'s peak is {ratio:.2f} x the file's size, more than --max-ratio {max_ratio:g}")
        return 1
    return 0
