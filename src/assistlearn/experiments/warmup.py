"""Compile the fast trainer before an experiment's first run, as a step of its own.

The batched trainer and the learners' rules are Numba functions, compiled on the
first run after an install or an upgrade (about 45-50 s on two cores) and loaded
from Numba's cache after that (about a second). Compiling them inside the first
batch would freeze a progress bar at 0 for that long; :func:`compile_learners`
runs one tiny experiment (one user, one run, one convergence window) with every
kind of learner first, so a caller can show the wait as what it is.
"""

from __future__ import annotations

from ..activities import Activity
from ..agents.learners import learner_config
from .personalization import PAPER_USERS, PersonalizationConfig, run_learners
from .progress import Progress

COMPILING = "compiling the learners (first run only)"
"""What a progress bar says while :func:`compile_learners` runs."""

WARM_UP = PersonalizationConfig(users=PAPER_USERS[:1], compliances=(1.0,), n_runs=1, n_episodes=20)
"""The tiny experiment: one paper user at full compliance, one run of 20 episodes."""


def compile_learners(activity: Activity, progress: Progress | None = None) -> None:
    """Compile (or load from the cache) the trainer for the Q-learning and the pooled learners;
    ``progress`` shows it as a stage of its own (:data:`COMPILING`)."""
    if progress is not None:
        progress.stage(COMPILING)
    run_learners(activity, {"rl_only": None}, {name: learner_config(name) for name in ("paper", "pooled")}, WARM_UP)
