#!/usr/bin/env python
"""Benchmark: turns stored per second with 1, 8 and 32 concurrent sessions, on SQLite and on PostgreSQL.

Each session is a process of its own that stores ``--turns`` turns with
:func:`assistlearn.repository.turns.record_turn`, as ``assistlearn assist`` does after
every completed turn: one transaction that holds the resident's policy row, reads the
stored policy, writes it back and adds the turn's row. Two sessions share each
resident (two robots, two rooms), so half the sessions wait for the other half's
row. The policy is a real one: the ``.npz`` bytes of a new pooled-learner agent for
tea-making (about 230 KB), rewritten by every turn, so the figures are the database's
cost, not the learner's.

PostgreSQL is a server of the benchmark's own, started like the tests' (initdb and
pg_ctl in a temporary folder, as the ``postgres`` account when run as root; see
``tests/pg_support.py``), unless ``--postgres URL`` names one. Every figure is measured
in this run and printed as a ratio against one session measured in the same run;
"stopped" counts the sessions whose turn the database refused after waiting
``ASSISTLEARN_DB_TIMEOUT`` seconds (SQLite's one writer at a time, with many writers).

Run ``python benchmarks/bench_repository.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="Turns stored per second by concurrent sessions (processes), two per "
                                "resident, on SQLite and PostgreSQL; printed as ratios against one session.")
    p.add_argument("--sessions", type=int, nargs="+", default=[1, 8, 32], help="Concurrent sessions to measure.")
    p.add_argument("--turns", type=int, default=20, help="Turns each session stores.")
    p.add_argument("--backends", nargs="+", default=["sqlite", "postgresql"], choices=["sqlite", "postgresql"])
    p.add_argument("--postgres", help="URL of an empty PostgreSQL database to use instead of a server of our own.")
    return p.parse_args(argv)


def policy_bytes() -> bytes:
    from assistlearn.activities import load_activity
    from assistlearn.agents.candidates import CandidateSpec
    from assistlearn.agents.learners import learner_config, make_agent
    from assistlearn.agents.stored import agent_bytes

    activity = load_activity("tea-making")
    return agent_bytes(make_agent(CandidateSpec.all_actions(activity), learner_config("pooled"), seed=0))


def session(url: str, resident: str, robot: str, turns: int, npz: bytes, start, done) -> None:
    from assistlearn.errors import RepositoryError
    from assistlearn.repository import Repository
    from assistlearn.repository.turns import Turn, record_turn

    stored = refused = 0
    with Repository(url, create=False) as repo:
        start.wait()
        for number in range(1, turns + 1):
            try:
                record_turn(repo, resident, "tea-making", Turn(robot, number, 0, 1, -0.4, 2, False, robot),
                            lambda old: npz if old is None else old[:-1] + bytes([number % 256]))
                stored += 1
            except RepositoryError:  # still busy after ASSISTLEARN_DB_TIMEOUT: the session would stop here
                refused += 1
                break
    done.put((stored, refused))


def measure(url: str, n: int, turns: int, npz: bytes) -> tuple[float, int]:
    """Turns stored per second by ``n`` concurrent sessions, from the moment all are connected, and
    how many sessions stopped at a turn the database refused (busy past the timeout)."""
    ctx = multiprocessing.get_context("fork")
    start, done = ctx.Barrier(n + 1), ctx.Queue()
    procs = [ctx.Process(target=session, args=(url, f"resident{i // 2}", f"robot{i}", turns, npz, start, done))
             for i in range(n)]
    for proc in procs:
        proc.start()
    start.wait()
    began = time.perf_counter()
    results = [done.get(timeout=600) for _ in procs]
    elapsed = time.perf_counter() - began
    for proc in procs:
        proc.join()
        if proc.exitcode != 0:
            raise SystemExit(f"a session failed (exit {proc.exitcode})")
    return sum(s for s, _ in results) / elapsed, sum(r for _, r in results)


def fresh_database(backend: str, folder: Path, server, args, k: int) -> str:
    from assistlearn.repository import Repository

    if backend == "sqlite":
        url = f"sqlite:///{folder / f'bench-{k}.db'}"
    else:
        url = args.postgres if args.postgres else server.new_database()
    Repository(url).close()
    if args.postgres:  # one database given: empty it between runs
        from sqlalchemy import create_engine, text

        engine = create_engine(url)
        with engine.begin() as conn:
            conn.execute(text("DELETE FROM turns"))
            conn.execute(text("DELETE FROM policies"))
        engine.dispose()
    return url


def main(argv=None) -> int:
    args = parse_args(argv)
    npz = policy_bytes()
    server = None
    if "postgresql" in args.backends and not args.postgres:
        sys.path.insert(0, str(TESTS))
        from pg_support import PostgresServer

        server = PostgresServer()
    print(f"turns stored per second, {args.turns} turns per session, two sessions per resident, "
          f"policy of {len(npz) // 1024} KB")
    print(f"{'back end':<12}{'sessions':>9}{'turns/s':>10}{'vs 1':>8}{'stopped':>9}")
    try:
        with tempfile.TemporaryDirectory() as tmp:
            k = 0
            for backend in args.backends:
                base = None
                for n in args.sessions:
                    k += 1
                    rate, stopped = measure(fresh_database(backend, Path(tmp), server, args, k), n, args.turns, npz)
                    base = rate if base is None else base
                    print(f"{backend:<12}{n:>9}{rate:>10.1f}{rate / base:>7.2f}x{stopped:>9}", flush=True)
    finally:
        if server is not None:
            server.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
