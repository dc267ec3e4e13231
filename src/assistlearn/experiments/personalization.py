"""The paper's personalization experiment: LfD+RL against RL-only (Figures 8 and 9).

For each user profile and compliance, each method learns ``n_runs`` times from
scratch for ``n_episodes`` episodes. Runs of different methods with the same
(user, compliance, run) share their environment seed, so the methods meet the
same user randomness (paired comparison). The experiment returns records and
curves; figures and tables read only those.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Callable, Mapping

import numpy as np

from ..activities import Activity
from ..agents.batched import RunSpec, train_batch
from ..agents.candidates import BehaviorProposer, CandidateSpec
from ..agents.qlearning import QLearningConfig
from ..users import UserModel, load_profile
from ..users.mdp import OptimalSolution, solve
from .convergence import ConvergenceCriterion

PAPER_USERS = ("user1", "user2", "user3", "user4", "user5", "user6")


@dataclass(frozen=True)
class PersonalizationConfig:
    """Settings of the personalization experiment (paper values by default)."""

    users: tuple[str, ...] = PAPER_USERS
    """Bundled profile names or profile files."""
    compliances: tuple[float, ...] = (1.0, 0.9)
    """The paper's two cases: the user always complies, or 90% of the time."""
    n_runs: int = 5
    """Independent learning runs per (method, user, compliance); the paper uses 5."""
    n_episodes: int = 500
    """Episodes per run (an episode is one whole tea-making)."""
    seed: int = 0
    """Root seed; every run's seeds derive from it."""
    learner: QLearningConfig = field(default_factory=QLearningConfig)
    """Q-learning with UCB hyperparameters."""
    criterion: ConvergenceCriterion = field(default_factory=ConvergenceCriterion)
    """The convergence criterion."""
    max_episode_steps: int = 10_000
    """Safety limit of one episode."""

    def __post_init__(self) -> None:
        if self.n_runs < 1:
            raise ValueError(f"n_runs must be >= 1, got {self.n_runs}")
        if self.n_episodes < self.criterion.window:
            raise ValueError(f"n_episodes must be >= {self.criterion.window} (one convergence window), got {self.n_episodes}")
        for c in self.compliances:
            if not 0 < c <= 1:
                raise ValueError(f"compliance must be in (0, 1], got {c}")


@dataclass
class PersonalizationResult:
    """Records (one per method, compliance, user) and mean curves per episode."""

    records: list[dict]
    curves: dict[str, dict[str, list[float]]]
    """``curves[key]["returns" | "steps"]``, key ``"method/compliance/user"``."""
    config: dict

    def to_dict(self) -> dict:
        return {"config": self.config, "records": self.records, "curves": self.curves}


def curve_key(method: str, compliance: float, user: str) -> str:
    return f"{method}/{compliance:g}/{user}"


def run_seeds(seed: int, user_index: int, compliance_index: int, run: int) -> tuple[int, int]:
    """(env seed, agent seed) of one run; the same for every method (paired runs)."""
    state = np.random.SeedSequence(seed, spawn_key=(user_index, compliance_index, run)).generate_state(2)
    return int(state[0]), int(state[1])


def run_personalization(
    activity: Activity,
    methods: Mapping[str, BehaviorProposer | None],
    config: PersonalizationConfig | None = None,
    available: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
    optima_cache: dict | None = None,
) -> PersonalizationResult:
    """Run the experiment.

    Parameters
    ----------
    activity
        The activity (tea-making in the paper).
    methods
        Method name -> behavior proposer; ``None`` means RL-only (every labeled
        behavior is a candidate). The study uses ``{"lfd_rl": <CART>, "rl_only": None}``.
    available
        ``(n_actions,)`` bool: labeled behaviors that have a demonstration. Both
        the learners and the optimum are restricted to them.
    progress
        Called with the number of episodes finished since its last call.
    optima_cache
        A dict to keep the exact optima in across calls (value iteration is the
        slowest part of a small experiment); keyed by user, compliance, gamma and
        the available labeled behaviors.
    """
    config = config or PersonalizationConfig()
    specs = {
        name: CandidateSpec.all_actions(activity, available) if p is None else CandidateSpec.from_proposer(activity, p, available)
        for name, p in methods.items()
    }
    mask = np.broadcast_to(next(iter(specs.values())).available, (activity.n_states, activity.n_actions))
    models: dict[tuple[int, int], UserModel] = {}
    optima: dict[tuple[int, int], OptimalSolution] = {}
    runs, index = [], []
    for ui, user in enumerate(config.users):
        profile = load_profile(user)
        for ci, compliance in enumerate(config.compliances):
            model = UserModel.build(activity, profile, compliance)
            models[ui, ci] = model
            key = (profile.source or profile.name, compliance, config.learner.gamma, mask[0].tobytes())
            if optima_cache is not None and key in optima_cache:
                optima[ui, ci] = optima_cache[key]
            else:
                optima[ui, ci] = solve(model, config.learner.gamma, mask)
                if optima_cache is not None:
                    optima_cache[key] = optima[ui, ci]
            for name, spec in specs.items():
                for run in range(config.n_runs):
                    env_seed, agent_seed = run_seeds(config.seed, ui, ci, run)
                    runs.append(RunSpec(model, spec, env_seed, agent_seed, optima[ui, ci].optimal_actions, optima[ui, ci].reach))
                    index.append((name, ui, ci))
    result = train_batch(runs, config.n_episodes, config.learner, config.max_episode_steps, progress)

    records, curves = [], {}
    index_arr = np.array([f"{n}|{u}|{c}" for n, u, c in index])
    for name in specs:
        for ci, compliance in enumerate(config.compliances):
            for ui, user in enumerate(config.users):
                rows = np.flatnonzero(index_arr == f"{name}|{ui}|{ci}")
                opt = optima[ui, ci]
                returns, steps, bad = result.returns[rows], result.steps[rows], result.undesirable[rows]
                conv = config.criterion.episode(returns, opt.expected_return, opt.return_std)
                policy_conv = [policy_convergence(row) for row in result.greedy_optimal[rows]]
                until = config.n_episodes if conv is None else conv
                records.append(
                    {
                        "method": name,
                        "compliance": compliance,
                        "user": models[ui, ci].profile.name,
                        "convergence_episode": conv,
                        "converged": conv is not None,
                        "policy_convergence_episode": None if None in policy_conv else float(np.mean(policy_conv)),
                        "policy_convergence_per_run": policy_conv,
                        "first_episode_steps": float(steps[:, 0].mean()),
                        "optimal_return": opt.expected_return,
                        "optimal_return_std": opt.return_std,
                        "optimal_discounted_value": opt.discounted_value,
                        "tolerance": config.criterion.tolerance(opt.return_std, len(rows)),
                        "undesirable_before_convergence": float(bad[:, :until].sum(axis=1).mean()),
                        "steps_before_convergence": float(steps[:, :until].sum(axis=1).mean()),
                        "final_return": float(returns[:, -config.criterion.window :].mean()),
                        "truncated_episodes": int((~result.terminated[rows]).sum()),
                        "n_runs": len(rows),
                        "n_episodes": config.n_episodes,
                    }
                )
                curves[curve_key(name, compliance, models[ui, ci].profile.name)] = {
                    "returns": returns.mean(axis=0).round(6).tolist(),
                    "steps": steps.mean(axis=0).round(3).tolist(),
                }
    cfg = asdict(config)
    cfg["methods"] = {n: (None if p is None else p.name) for n, p in methods.items()}
    return PersonalizationResult(records, curves, cfg)


def policy_convergence(greedy_optimal: np.ndarray) -> int | None:
    """First episode (0-based) from which a run's greedy policy stays optimal, or ``None``.

    The greedy policy is optimal when its action is an optimal action in every
    state the optimal policy can reach: then it earns the optimal return. Unlike
    the convergence criterion this ignores exploration; it says when the robot
    *knows* what to do for this user, not when it stops trying other things.
    """
    bad = np.flatnonzero(~np.asarray(greedy_optimal, dtype=bool))
    if bad.size == 0:
        return 0
    first = int(bad[-1]) + 1
    return first if first < len(greedy_optimal) else None


def summarize(records: list[dict]) -> list[dict]:
    """One row per (method, compliance): convergence mean/min/max over users, and more.

    A user whose runs did not converge counts as ``n_episodes`` in the mean, which
    is then a lower bound (``converged_users < users``).
    """
    rows = []
    keys = sorted({(r["method"], r["compliance"]) for r in records}, key=lambda k: (k[0], -k[1]))
    for method, compliance in keys:
        group = [r for r in records if r["method"] == method and r["compliance"] == compliance]
        conv = [r["convergence_episode"] if r["converged"] else r["n_episodes"] for r in group]
        rows.append(
            {
                "method": method,
                "compliance": compliance,
                "users": len(group),
                "converged_users": sum(r["converged"] for r in group),
                "convergence_mean": float(np.mean(conv)),
                "convergence_min": int(np.min(conv)),
                "convergence_max": int(np.max(conv)),
                "first_episode_steps": float(np.mean([r["first_episode_steps"] for r in group])),
                "policy_converged_users": sum(r["policy_convergence_episode"] is not None for r in group),
                "policy_convergence_mean": float(np.mean([
                    r["n_episodes"] if r["policy_convergence_episode"] is None else r["policy_convergence_episode"] for r in group
                ])),
                "undesirable_before_convergence": float(np.mean([r["undesirable_before_convergence"] for r in group])),
                "final_return": float(np.mean([r["final_return"] for r in group])),
                "optimal_return": float(np.mean([r["optimal_return"] for r in group])),
            }
        )
    return rows


def speedups(summary: list[dict], fast: str, slow: str = "rl_only") -> dict[float, dict]:
    """Convergence ratio slow/fast per compliance; ``lower_bound`` when ``slow`` did not always converge."""
    out = {}
    for row in summary:
        if row["method"] != fast:
            continue
        other = next((r for r in summary if r["method"] == slow and r["compliance"] == row["compliance"]), None)
        if other is None:
            continue
        ratio = other["convergence_mean"] / max(row["convergence_mean"], 1.0)
        out[row["compliance"]] = {
            "ratio": ratio,
            "lower_bound": other["converged_users"] < other["users"],
            "upper_bound": row["converged_users"] < row["users"],
            "converged_users": [row["converged_users"], other["converged_users"]],
            "users": row["users"],
        }
    return out
