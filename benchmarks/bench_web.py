#!/usr/bin/env python
"""Benchmark: the web app's list pages over a repository of 10,000 demonstrations.

Builds a repository from the simulated study with enough caregivers for
``--demos`` demonstrations (labeled, with an account), serves the app with a real
uvicorn on a free loopback port, signs in with an HTTP client, and requests each
list page ``--requests`` times, one after another: the first page of the
demonstrations, a page deep in the list, a filtered page, the coverage page and
the residents page. The baseline is the sign-in page (a template, the same
middleware, no repository query), requested in the same run the same way; every
page's 95th percentile is printed in milliseconds and as a ratio to the baseline's,
beside the issue's target of 200 ms. Nothing is compared to stored numbers.

Run ``python benchmarks/bench_web.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import math
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

TARGET_MS = 200.0
"""The issue's bound on a list page's 95th percentile."""


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="p95 of the web app's list pages over a repository of DEMOS "
                                "demonstrations, against the sign-in page in the same run.")
    p.add_argument("--demos", type=int, default=10_000, help="Demonstrations in the repository (default 10000).")
    p.add_argument("--requests", type=int, default=200, help="Requests per page (default 200).")
    p.add_argument("--db", type=Path, default=None, help="Build the repository here, or reuse it if it exists "
                   "(default: a new temporary folder).")
    return p.parse_args(argv)


def build(db: Path, n: int) -> tuple[int, str]:
    """Fill ``db`` (unless it holds a repository already); its size and its first behavior."""
    from assistlearn.activities import load_activity
    from assistlearn.demonstrations.study import StudyConfig, simulate_study
    from assistlearn.labeling import import_labeled
    from assistlearn.repository import Repository
    from assistlearn.web.security import create_account

    if db.exists():
        with Repository(db) as repo:
            return repo.count(), repo.behaviors()[0]
    tea = load_activity("tea-making")
    per_caregiver = len(simulate_study(tea, StudyConfig(n_demonstrators=1, seed=0)))
    demos = simulate_study(tea, StudyConfig(n_demonstrators=math.ceil(n / per_caregiver), seed=0))[:n]
    with Repository(db) as repo:
        import_labeled(repo, demos, activity=tea, source="benchmark")
        create_account(repo, "bench", "caregiver", "bench-password", who="benchmark")
        return repo.count(), repo.behaviors()[0]


def p95(samples: list[float]) -> float:
    return statistics.quantiles(samples, n=20, method="inclusive")[-1]


def main(argv=None) -> int:
    args = parse_args(argv)
    import httpx

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from web_support import config, running_server, token

    folder = Path(tempfile.mkdtemp(prefix="bench-web-"))
    try:
        return _measure(args, httpx, config, running_server, token, args.db or folder / "behaviors.db")
    finally:
        shutil.rmtree(folder, ignore_errors=True)  # a repository built here (without --db) is not kept


def _measure(args, httpx, config, running_server, token, db: Path) -> int:
    reused = db.exists()
    start = time.perf_counter()
    count, behavior = build(db, args.demos)
    print(f"repository: {count} demonstrations in {db} "
          f"({'reused' if reused else f'built in {time.perf_counter() - start:.0f} s'})")
    with running_server(config(db)) as url, httpx.Client(base_url=url) as client:
        csrf = token(client.get("/login").text)
        signed = client.post("/login", data={"name": "bench", "password": "bench-password", "csrf": csrf})
        assert signed.status_code == 303, signed.text[:300]
        pages = {
            "baseline: sign-in page": "/login",
            "demonstrations, page 1": "/demos",
            "demonstrations, page 150": "/demos?page=150",
            f"demonstrations, {behavior} assertive": f"/demos?behavior={behavior}&speech=assertive&usable=yes",
            "coverage": "/coverage",
            "residents": "/residents",
        }
        times: dict[str, list[float]] = {}
        for _ in range(3):  # warm up every page once (templates compiled, caches filled)
            for path in pages.values():
                assert client.get(path).status_code == 200, path
        for name, path in pages.items():
            samples = times[name] = []
            for _ in range(args.requests):
                t = time.perf_counter()
                response = client.get(path)
                samples.append(1000 * (time.perf_counter() - t))
                assert response.status_code == 200, (path, response.status_code)
    base = p95(times["baseline: sign-in page"])
    print(f"{'page':38s} {'p50 ms':>8s} {'p95 ms':>8s} {'p95/base':>9s}  under {TARGET_MS:.0f} ms")
    worst = 0.0
    for name, samples in times.items():
        q = p95(samples)
        if not name.startswith("baseline"):
            worst = max(worst, q)
        print(f"{name:38s} {statistics.median(samples):8.1f} {q:8.1f} {q / base:9.2f}  {'yes' if q < TARGET_MS else 'NO'}")
    print(f"slowest list page p95: {worst:.1f} ms ({'meets' if worst < TARGET_MS else 'misses'} the {TARGET_MS:.0f} ms target)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
