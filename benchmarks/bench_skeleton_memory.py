#!/usr/bin/env python
"""Benchmark: the memory ``ingest session`` needs, as a multiple of the skeleton CSV's size.

It writes a long recording session (``--minutes`` of a tracker's CSV at ``--rate`` Hz:
seven joints a frame, the torso among them, ``time`` column, six decimals, tracker noise
and a lost hand now and then; a transcript and a scenario beside it) and measures, each in
a fresh process, the peak memory of

1. the baseline: :func:`assistlearn._files.read_bytes` of the CSV (what any reader of the
   whole file needs, about 1x its size);
2. :func:`assistlearn.ingest.skeleton.read_skeleton_csv` (the positions per frame);
3. :func:`assistlearn.ingest.skeleton.ingest_skeleton` (retargeted to Casper's angles);
4. the session into a new SQLite repository, as ``assistlearn ingest session`` does it:
   :func:`assistlearn.ingest.session.read_sessions`, then
   :func:`assistlearn.labeling.import_labeled` (labels, one transaction).

Each peak is measured twice, in separate processes: with :mod:`tracemalloc` (NumPy reports its
arrays to it), and as the growth of the process's maximum resident set size after its imports,
without tracemalloc (whose own records of each allocation would count). Both are printed in MB
and as ratios against the CSV's size and against the baseline, all measured in this run.
``--max-ratio`` makes it exit 1 if the session's traced peak is more than that many times the
CSV's size.

Run ``python benchmarks/bench_skeleton_memory.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from memory_table import check_ratio, measure, print_table

JOINTS = {"torso": (0.0, 0.0, 2.0), "left_shoulder": (0.2, 0.3, 2.0), "left_elbow": (0.2, 0.0, 2.0),
          "left_hand": (0.2, -0.3, 2.0), "right_shoulder": (-0.2, 0.3, 2.0), "right_elbow": (-0.2, 0.0, 2.0),
          "right_hand": (-0.2, -0.3, 2.0)}
STAGES = ("baseline", "read_skeleton_csv", "ingest_skeleton", "ingest session")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="Peak memory of reading a long skeleton CSV and ingesting its session, "
                                "as ratios against the CSV's size and against reading its bytes, in the same run.",
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--minutes", type=float, default=30.0, help="length of the recording (60 min: about 40 MB)")
    p.add_argument("--rate", type=float, default=30.0, help="frame rate (Hz)")
    p.add_argument("--seed", type=int, default=0, help="seed of the tracker noise")
    p.add_argument("--max-ratio", type=float, default=None,
                   help="exit 1 if the session's traced peak exceeds this x the CSV's size")
    return p.parse_args(argv)


def write_session(folder: Path, minutes: float, rate: float, seed: int) -> Path:
    """A session folder whose ``skeleton.csv`` is written a block of frames at a time."""
    folder.mkdir()
    (folder / "scenario.yaml").write_text("demonstrator: bench\nbehavior: instruct_next_step\nstep: fill_kettle\n"
                                          "functioning: focused\nactivity: completed\n")
    (folder / "transcript.txt").write_text("0.2 1.8 Can you fill the kettle?\n")
    rng = np.random.default_rng(seed)
    n = int(minutes * 60 * rate)
    base = np.array(list(JOINTS.values()))
    hand = list(JOINTS).index("right_hand")
    with (folder / "skeleton.csv").open("w") as out:
        out.write("frame,joint,x,y,z,time\n")
        for start in range(0, n, 10_000):
            frames = np.arange(start, min(n, start + 10_000))
            xyz = base + rng.normal(0.0, 0.005, (len(frames), len(JOINTS), 3))
            swing = 0.5 * np.sin(frames / 4)
            xyz[:, hand, 1] += 0.3 - 0.3 * np.cos(swing)
            xyz[:, hand, 2] -= 0.3 * np.sin(swing)
            lost = rng.random(len(frames)) < 0.02
            lines = []
            for f, p, gone in zip(frames.tolist(), xyz.tolist(), lost.tolist()):
                t = f"{f / rate:.4f}"
                for k, name in enumerate(JOINTS):
                    if gone and name == "left_hand":
                        lines.append(f"{f},{name},,,,{t}\n")
                    else:
                        lines.append(f"{f},{name},{p[k][0]:.6f},{p[k][1]:.6f},{p[k][2]:.6f},{t}\n")
            out.write("".join(lines))
    return folder


MEASURE = """
import json, resource, sys, tracemalloc
from pathlib import Path
from assistlearn._files import read_bytes
from assistlearn.activities import load_activity
from assistlearn.errors import SkeletonError
from assistlearn.ingest.session import read_sessions
from assistlearn.ingest.skeleton import ingest_skeleton, read_skeleton_csv
from assistlearn.labeling import import_labeled
from assistlearn.repository import Repository

folder, what, traced = Path(sys.argv[1]), sys.argv[2], sys.argv[3] == "traced"
csv = folder / "skeleton.csv"
act = load_activity("tea-making")

def session():
    demos = read_sessions(folder, act)
    with Repository(str(folder.parent / "bench.db")) as repo:
        return len(import_labeled(repo, demos, activity=act, source=str(folder))[0])

run = {"baseline": lambda: read_bytes(csv, error=SkeletonError), "read_skeleton_csv": lambda: read_skeleton_csv(csv),
       "ingest_skeleton": lambda: ingest_skeleton(csv), "ingest session": session}[what]
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KB, after the imports
if traced:
    tracemalloc.start()
result = run()
peak = tracemalloc.get_traced_memory()[1] if traced else 0
grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss) * 1024
extra = {"frames": len(result.joints)} if what == "ingest_skeleton" else {}
print(json.dumps({"peak": peak, "rss": grown, **extra}))
"""


def measured(folder: Path, what: str) -> dict:
    """The traced peak of one process and the resident growth of another, each into a new repository."""
    found = {}
    for how in ("traced", "rss"):
        found[how] = measure(MEASURE, str(folder), what, how)
        (folder.parent / "bench.db").unlink(missing_ok=True)
    return {**found["traced"], "rss": found["rss"]["rss"]}


def main(argv=None) -> int:
    args = parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-skeleton-") as tmp:
        folder = write_session(Path(tmp) / "session", args.minutes, args.rate, args.seed)
        size = (folder / "skeleton.csv").stat().st_size
        print(f"skeleton.csv: {args.minutes:g} min at {args.rate:g} Hz, {len(JOINTS)} joints a frame: "
              f"{size / 2**20:.1f} MB")
        found = {what: measured(folder, what) for what in STAGES}
    print_table(found, size)
    print(f"ingest_skeleton: {found['ingest_skeleton']['frames']} frames")
    return check_ratio("ingest session", found["ingest session"]["peak"] / size, args.max_ratio)


if __name__ == "__main__":
    sys.exit(main())
