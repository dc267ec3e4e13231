#!/usr/bin/env python
"""Benchmark: ``compare-learners`` on the bundled population, against a study-size baseline.

Times :func:`assistlearn.experiments.compare.run_compare` with the command's
defaults (the bundled population of 60 users, learners paper, shared, pooled and
the limit, compliances 1.0 and 0.9, 5 runs x 200 episodes, the oracle's
candidates) and, in the same process, one study-size baseline: the paper's
personalization grid as ``assistlearn study`` runs it first (6 users x 2
compliances x {oracle_rl, rl_only} x 5 runs x 500 episodes, the paper's learner),
with :func:`~assistlearn.experiments.personalization.run_personalization`. It
prints both wall times, their ratio, and where the comparison's time goes (the
stage functions are wrapped with timers: building the dense tables, solving them,
training, measuring greedy policies). The Numba kernels are loaded before either
is timed. Nothing is compared to stored numbers.

Run ``python benchmarks/bench_compare.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Time compare-learners on the bundled population and a study-size personalization baseline "
                    "in the same process; print both, their ratio and the comparison's time per stage.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--learners", default="paper,shared,pooled", help="learners compared (the limit is added)")
    p.add_argument("--compliance", type=float, action="append", help="compliances (repeat; default 1.0 and 0.9)")
    p.add_argument("--episodes", type=int, default=200, help="episodes per run of the comparison")
    p.add_argument("--runs", type=int, default=5, help="runs per learner, user and compliance (and of the baseline)")
    p.add_argument("--baseline-episodes", type=int, default=500, help="episodes per run of the baseline")
    p.add_argument("--seed", type=int, default=0, help="root seed")
    p.add_argument("--skip-baseline", action="store_true", help="time the comparison only")
    args = p.parse_args(argv)
    args.compliance = tuple(args.compliance or (1.0, 0.9))
    if args.runs < 1:
        p.error("--runs must be >= 1")
    for name in ("episodes", "baseline_episodes"):
        if getattr(args, name) < 20:
            p.error(f"--{name.replace('_', '-')} must be >= 20 (one convergence window)")
    return args


class StageTimes:
    """Wall time spent in some functions of some modules, by wrapping them."""

    def __init__(self) -> None:
        self.seconds: collections.Counter = collections.Counter()
        self.calls: collections.Counter = collections.Counter()

    def wrap(self, owner, name: str, label: str) -> None:
        inner = getattr(owner, name)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds[label] += time.perf_counter() - t0
                self.calls[label] += 1

        setattr(owner, name, timed)


def main(argv=None) -> int:
    args = parse_args(argv)
    import numba
    import numpy as np

    from assistlearn.activities import load_activity
    from assistlearn.agents.batched import RunSpec, train_batch
    from assistlearn.agents.candidates import CandidateSpec, GroundTruthProposer
    from assistlearn.agents.learners import learner_config
    from assistlearn.experiments import cases, personalization
    from assistlearn.experiments.compare import CompareConfig, run_compare, total_episodes
    from assistlearn.experiments.personalization import PersonalizationConfig, run_personalization
    from assistlearn.users import UserModel, load_profile
    from assistlearn.users.mdp import TabularMDP

    tic = time.perf_counter()
    tea = load_activity("tea-making")
    config = CompareConfig(learners=tuple(args.learners.split(",")), compliances=args.compliance,
                           n_runs=args.runs, n_episodes=args.episodes, seed=args.seed)
    print("machine")
    print(f"  CPU cores            {os.cpu_count()}; numba threads {numba.get_num_threads()}")
    print(f"  versions             python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}")
    if hasattr(os, "getloadavg"):
        print(f"  load average (1 min) {os.getloadavg()[0]:.2f} at start  (other work on the machine skews timings)")

    # -- load (or compile) the kernels of every learner before timing anything -------------------------
    t0 = time.perf_counter()
    model = UserModel.build(tea, load_profile("user1"), 1.0)
    spec = CandidateSpec.from_proposer(tea, GroundTruthProposer())
    groups = (np.zeros(tea.n_states, dtype=np.int64),)
    for name in config.all_learners:
        train_batch([RunSpec(model, spec, 0, 0, groups=groups)], 1, learner_config(name), snapshots=())
    print(f"\nwarm-up (each learner, 1 run x 1 episode): {time.perf_counter() - t0:.2f} s")

    baseline_s = None
    if not args.skip_baseline:
        base = PersonalizationConfig(n_runs=args.runs, n_episodes=args.baseline_episodes, seed=args.seed)
        t0 = time.perf_counter()
        run_personalization(tea, {"oracle_rl": GroundTruthProposer(), "rl_only": None}, base)
        baseline_s = time.perf_counter() - t0
        print(f"\nbaseline: the study's personalization grid ({len(base.users)} users x {len(base.compliances)} "
              f"compliances x 2 methods x {base.n_runs} runs x {base.n_episodes} episodes, paper learner)")
        print(f"  wall time            {baseline_s:.2f} s")

    stages = StageTimes()
    stages.wrap(TabularMDP, "from_model", "build the dense tables (TabularMDP.from_model)")
    stages.wrap(cases, "solve", "solve them (policy iteration, solve)")
    stages.wrap(cases, "policy_return", "exact return of greedy policies (policy_return)")
    stages.wrap(personalization, "train_batch", "train (train_batch, with the greedy snapshots)")
    stages.wrap(personalization, "measure", "records (measure, including the greedy returns)")
    t0 = time.perf_counter()
    result = run_compare(tea, GroundTruthProposer(), "oracle_rl", config)
    compare_s = time.perf_counter() - t0
    n_users = len(config.personalization().users)
    print(f"\ncompare-learners: {n_users} users x {len(config.compliances)} compliances x "
          f"{len(config.all_learners)} learners ({', '.join(config.all_learners)}) x {config.n_runs} runs x "
          f"{config.n_episodes} episodes = {total_episodes(config):,} episodes, {len(result.records)} records")
    print(f"  wall time            {compare_s:.2f} s")
    for label, seconds in stages.seconds.most_common():
        print(f"  {label:<52} {seconds:6.2f} s  ({stages.calls[label]} calls)")
    if baseline_s is not None:
        print(f"\nsummary: compare-learners {compare_s:.1f} s = {compare_s / baseline_s:.1f}x the study-size "
              f"baseline ({baseline_s:.1f} s) measured above")
    if hasattr(os, "getloadavg"):
        print(f"  load average (1 min) {os.getloadavg()[0]:.2f} at end")
    print(f"  total benchmark time {time.perf_counter() - tic:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
