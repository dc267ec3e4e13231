#!/usr/bin/env python
"""Benchmark: the batched Numba trainer against the plain per-step Python loop.

Builds the paper's personalization grid (6 users x ``--runs`` runs x compliances
{1.0, 0.9} x methods {oracle_rl, rl_only}) with the seeds of
:func:`assistlearn.experiments.personalization.run_seeds`, trains the whole grid
with :func:`~assistlearn.agents.batched.train_batch`, and trains a sample of the
same runs with :meth:`QLearningUCB.learn` on ``gymnasium.make("assistlearn/TeaMaking-v0")``.
The two are the same algorithm with the same seeds, so a sampled run does the
same work in both: the script checks that its per-episode step counts are
identical and fails (exit 1) if they are not.

Every figure is measured in this process, and speedups are ratios against the
plain loop measured in the same invocation; nothing is compared to stored numbers.

Run ``python benchmarks/bench_trainer.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time

USERS = ("user1", "user2", "user3", "user4", "user5", "user6")
COMPLIANCES = (1.0, 0.9)
METHODS = ("oracle_rl", "rl_only")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=(
            "Time the paper's personalization grid (6 users x RUNS runs x 2 compliances x 2 methods) with the "
            "batched Numba trainer (train_batch) and a sample of the same runs with the plain per-step loop "
            "(QLearningUCB.learn on the Gymnasium env); check both give identical episodes and print steps/s "
            "and the speedup fast/plain."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--episodes", type=int, default=500, help="episodes per run")
    p.add_argument("--runs", type=int, default=5, help="runs per (user, compliance, method)")
    p.add_argument(
        "--plain-runs", type=int, default=8,
        help="how many of the grid's runs the plain loop trains (it is slow); picked round-robin over the "
             "four method x compliance cells, so the default 8 is two per cell; 0 skips the plain loop",
    )
    p.add_argument("--seed", type=int, default=0, help="root seed of the grid (as PersonalizationConfig.seed)")
    p.add_argument("--learner", default="paper", choices=("paper", "shared", "pooled"),
                   help="the learner timed: the paper's Q-learning with UCB, shared labels, or the pooled learner")
    p.add_argument("--share-labels", action="store_const", const="shared", dest="learner", help="the same as --learner shared")
    p.add_argument("--repeats", type=int, default=3, help="timed repetitions of the fast grid (median reported)")
    p.add_argument(
        "--cold-compile", action="store_true",
        help="compile the Numba kernel from scratch in a temporary cache directory instead of loading the "
             "on-disk cache, to see the first-ever compile time",
    )
    args = p.parse_args(argv)
    for name in ("episodes", "runs", "repeats"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    n_grid = len(USERS) * args.runs * len(COMPLIANCES) * len(METHODS)
    if not 0 <= args.plain_runs <= n_grid:
        p.error(f"--plain-runs must be in [0, {n_grid}] (the grid has {n_grid} runs)")
    return args


def sample_cells(n: int, n_runs: int) -> list[tuple[str, int, int, int]]:
    """``n`` distinct grid cells (method, user index, compliance index, run), spread over the grid.

    Round-robin over the four (method, compliance) cells, and within a cell a
    stride through the (user, run) pairs, so a small sample mixes methods,
    compliances, users and runs evenly.
    """
    cells = [(m, ci) for ci in range(len(COMPLIANCES)) for m in METHODS]
    n_pairs = len(USERS) * n_runs
    pairs = [(k % len(USERS), (k // len(USERS) + k % len(USERS)) % n_runs) for k in range(n_pairs)]
    stride = next(s for s in (11, 7, 13, 17, 19, 23, 1) if _gcd(s, n_pairs) == 1)
    out = []
    for i in range(n):
        j, pos = i % len(cells), i // len(cells)
        method, ci = cells[j]
        ui, run = pairs[(pos * stride + j) % n_pairs]
        out.append((method, ui, ci, run))
    return out


def _gcd(a: int, b: int) -> int:
    while b:
        a, b = b, a % b
    return a


def main(argv=None) -> int:
    args = parse_args(argv)
    cache_dir = None
    if args.cold_compile:
        # Numba reads NUMBA_CACHE_DIR when it is first imported: set it before importing assistlearn.
        cache_dir = tempfile.mkdtemp(prefix="assistlearn-numba-")
        os.environ["NUMBA_CACHE_DIR"] = cache_dir
    try:
        return run(args)
    finally:
        if cache_dir is not None:
            shutil.rmtree(cache_dir, ignore_errors=True)


def run(args: argparse.Namespace) -> int:
    import gymnasium as gym
    import numba
    import numpy as np

    import assistlearn  # noqa: F401  (registers the environments)
    from assistlearn.activities import load_activity
    from assistlearn.agents import _kernel
    from assistlearn.agents.batched import RunSpec, train_batch
    from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
    from assistlearn.agents.learners import learner_config, make_agent
    from assistlearn.experiments.personalization import run_seeds
    from assistlearn.users import UserModel, load_profile
    from assistlearn.users.optimum import solve

    tic = time.perf_counter()
    config = learner_config(args.learner)
    tea = load_activity("tea-making")
    specs = {"oracle_rl": CandidateSpec.from_proposer(tea, GroundTruthProposer()), "rl_only": CandidateSpec.all_actions(tea)}

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        affinity = os.cpu_count()
    print("machine")
    print(f"  CPU cores            {os.cpu_count()} (usable by this process: {affinity})")
    print(f"  numba threads        {numba.get_num_threads()} (NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS})")
    print(f"  versions             python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}, "
          f"gymnasium {gym.__version__}")
    if hasattr(os, "getloadavg"):
        print(f"  load average (1 min) {os.getloadavg()[0]:.2f} at start  (other work on the machine skews timings)")

    # -- the grid, built as run_personalization builds it -------------------------------------------
    models, optima = {}, {}
    mask = np.broadcast_to(specs["rl_only"].available, (tea.n_states, tea.n_actions))
    cells, runs, tracked = [], [], []
    for ui, user in enumerate(USERS):
        profile = load_profile(user)
        for ci, compliance in enumerate(COMPLIANCES):
            models[ui, ci] = UserModel.build(tea, profile, compliance)
            optima[ui, ci] = solve(models[ui, ci], 0.8, mask)
            for method in METHODS:
                for run in range(args.runs):
                    env_seed, agent_seed = run_seeds(args.seed, ui, ci, run)
                    cells.append((method, ui, ci, run))
                    runs.append(RunSpec(models[ui, ci], specs[method], env_seed, agent_seed))
                    opt = optima[ui, ci]
                    tracked.append(RunSpec(models[ui, ci], specs[method], env_seed, agent_seed, opt.optimal_actions, opt.reach))
    row_of = {c: i for i, c in enumerate(cells)}
    print(f"\ngrid: {len(USERS)} users x {args.runs} runs x {len(COMPLIANCES)} compliances x {len(METHODS)} methods "
          f"= {len(runs)} runs x {args.episodes} episodes (seed {args.seed}; built, with the exact optimum of each "
          f"user x compliance, in {time.perf_counter() - tic:.1f} s)")

    # -- warm-up: compile (or load) the Numba kernel on a tiny run ----------------------------------
    t0 = time.perf_counter()
    train_batch(runs[:1], 1, config)
    compile_s = time.perf_counter() - t0
    stats = _kernel.run_kernel.stats
    source = "compiled (cache miss)" if sum(stats.cache_misses.values()) else (
        "loaded from numba's on-disk cache" if sum(stats.cache_hits.values()) else "compiled")
    print(f"\nfast trainer warm-up (1 run x 1 episode): {compile_s:.2f} s, kernel {source}; "
          f"threading layer {numba.threading_layer()}")

    # -- fast trainer: the whole grid -------------------------------------------------------------
    times = []
    fast = None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        result = train_batch(runs, args.episodes, config)
        times.append(time.perf_counter() - t0)
        if fast is not None and not np.array_equal(fast.steps, result.steps):
            print("ERROR: repeated fast runs differ", file=sys.stderr)
            return 1
        fast = result
    fast_s = statistics.median(times)
    fast_steps = int(fast.steps.sum())
    t0 = time.perf_counter()
    fast_tracked = train_batch(tracked, args.episodes, config)
    tracked_s = time.perf_counter() - t0
    if not np.array_equal(fast_tracked.steps, fast.steps):
        print("ERROR: tracking the optimum changed the episodes", file=sys.stderr)
        return 1

    per_method = {m: int(fast.steps[[i for i, c in enumerate(cells) if c[0] == m]].sum()) for m in METHODS}
    print(f"\nfast trainer, whole grid ({len(runs)} runs)")
    print(f"  total steps          {fast_steps:,}  (" + ", ".join(f"{m} {n:,}" for m, n in per_method.items()) + ")")
    print(f"  wall time            {fast_s:.2f} s  (median of {args.repeats}: "
          + ", ".join(f"{t:.2f}" for t in times) + ")")
    print(f"  steps/s              {fast_steps / fast_s:,.0f}")
    print(f"  with optimum tracking as run_personalization does it: {tracked_s:.2f} s "
          f"({tracked_s / fast_s:.2f}x the untracked grid)")

    if args.plain_runs == 0:
        print("\nplain loop skipped (--plain-runs 0): no speedup to report")
        return 0

    # -- plain loop: a sample of the same runs ---------------------------------------------------
    sample = sample_cells(args.plain_runs, args.runs)
    print(f"\nplain loop (the plain agent's learn on gymnasium.make('assistlearn/TeaMaking-v0')), "
          f"{len(sample)} of the grid's runs")
    print(f"  {'method':<10} {'user':<6} {'compl':>5} {'run':>3} {'steps':>8} {'plain s':>8} {'steps/s':>8}  same episodes")
    plain_steps, plain_s, all_same = 0, 0.0, True
    by_method = {m: [0, 0.0] for m in METHODS}
    for method, ui, ci, run in sample:
        spec = runs[row_of[method, ui, ci, run]]
        t0 = time.perf_counter()
        env = gym.make("assistlearn/TeaMaking-v0", user=USERS[ui], compliance=COMPLIANCES[ci])
        agent = make_agent(specs[method], config, seed=spec.agent_seed)
        history = agent.learn(env, args.episodes, env_seed=spec.env_seed).history_
        dt = time.perf_counter() - t0
        env.close()
        steps = [h.steps for h in history]
        row = row_of[method, ui, ci, run]
        same = steps == fast.steps[row].tolist() and [h.total_reward for h in history] == fast.returns[row].tolist()
        all_same &= same
        n = sum(steps)
        plain_steps += n
        plain_s += dt
        by_method[method][0] += n
        by_method[method][1] += dt
        print(f"  {method:<10} {USERS[ui]:<6} {COMPLIANCES[ci]:>5.1f} {run:>3} {n:>8,} {dt:>8.2f} {n / dt:>8,.0f}  "
              f"{'yes' if same else 'NO'}")
    sample_rows = [row_of[c] for c in sample]
    t0 = time.perf_counter()
    fast_sample = train_batch([runs[r] for r in sample_rows], args.episodes, config)
    fast_sample_s = time.perf_counter() - t0
    all_same &= np.array_equal(fast_sample.steps, fast.steps[sample_rows])

    plain_rate = plain_steps / plain_s
    fast_rate = fast_steps / fast_s
    sample_rate = plain_steps / fast_sample_s
    print(f"  total                {plain_steps:,} steps in {plain_s:.2f} s = {plain_rate:,.0f} steps/s  ("
          + ", ".join(f"{m} {n / t:,.0f}" for m, (n, t) in by_method.items() if t) + ")")
    print(f"  per-episode steps and returns identical to the fast trainer's: {'yes' if all_same else 'NO'} "
          f"({len(sample)} runs x {args.episodes} episodes)")

    est_plain_grid = fast_steps / plain_rate
    print("\nsummary (ratios against the plain loop measured above)")
    print(f"  {'':<34} {'steps':>11} {'wall s':>8} {'steps/s':>10} {'fast/plain':>10}")
    print(f"  {'plain loop, sample':<34} {plain_steps:>11,} {plain_s:>8.2f} {plain_rate:>10,.0f} {1.0:>9.1f}x")
    print(f"  {'fast trainer, same sample':<34} {plain_steps:>11,} {fast_sample_s:>8.2f} {sample_rate:>10,.0f} "
          f"{sample_rate / plain_rate:>9.1f}x")
    print(f"  {'fast trainer, whole grid':<34} {fast_steps:>11,} {fast_s:>8.2f} {fast_rate:>10,.0f} "
          f"{fast_rate / plain_rate:>9.1f}x")
    print(f"  whole grid: fast {fast_s:.2f} s (+ {compile_s:.2f} s warm-up) vs plain ~{est_plain_grid:,.0f} s "
          f"estimated (grid steps / plain steps/s, not run)")
    if hasattr(os, "getloadavg"):
        print(f"  load average (1 min) {os.getloadavg()[0]:.2f} at end")
    print(f"  total benchmark time {time.perf_counter() - tic:.0f} s")
    if not all_same:
        print("ERROR: the plain loop and the fast trainer gave different episodes", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
