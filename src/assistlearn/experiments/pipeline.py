"""The main job: demonstrations -> repository -> labels -> CART -> personalization -> report.

:func:`run_pipeline` runs the whole architecture of the paper on one activity
and writes ``results.json``, ``curves.json``, the figures and ``report.html``
into one folder. Everything random derives from ``PipelineConfig.seed``.

The behavior repository is the single source of what the robot learned: the
CART is trained on the usable demonstrations *queried from it*, and the labeled
behaviors the learners may choose are those it holds. The activity file's
ground truth is never read by the learners.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Protocol

import numpy as np

from .. import __version__
from .._files import write_json
from ..activities import Activity, load_activity
from ..agents.candidates import available_actions
from ..agents.learners import DEFAULT_LEARNER, LearnerConfig, learner_config, learner_name
from ..agents.qlearning import QLearningConfig, shared_labels_config
from ..demonstrations.jsonl import read_jsonl
from ..demonstrations.study import StudyConfig, simulate_study
from ..errors import DemonstrationError
from ..labeling import THRESHOLDS_SETTING, MovementThresholds, import_labeled
from ..lfd import CARTPolicy, cross_validate_policy, generalization_accuracy, state_features
from ..lfd.proposer import CARTProposer
from ..repository import Repository
from ..states import MovementLabel, SpeechLabel
from .paper import PAPER_LABELS, PAPER_LFD, PAPER_PERSONALIZATION
from .personalization import PAPER_USERS, PersonalizationConfig, run_personalization, speedups, summarize


class Progress(Protocol):
    """What the pipeline reports while it runs (the CLI draws progress bars from it)."""

    def stage(self, description: str, total: int | None = None) -> None: ...

    def advance(self, n: int = 1) -> None: ...


class _Silent:
    def stage(self, description: str, total: int | None = None) -> None:
        pass

    def advance(self, n: int = 1) -> None:
        pass


@dataclass(frozen=True)
class PipelineConfig:
    """Settings of ``assistlearn study``."""

    out: Path = Path("out/study")
    """Folder for the repository, models, results, figures and report."""
    seed: int = 0
    """Root seed of the simulated study and of every learning run."""
    activity: str = "tea-making"
    """A bundled activity name or an activity YAML file."""
    demos: Path | None = None
    """A JSON Lines file of demonstrations; ``None`` simulates the paper's study."""
    database: str | None = None
    """A repository URL or file to use instead of a fresh ``out/behaviors.db``."""
    episodes: int = 500
    """Learning episodes per run."""
    runs: int = 5
    """Learning runs per (method, user, compliance)."""
    users: tuple[str, ...] = PAPER_USERS
    """User profiles (bundled names or files)."""
    compliances: tuple[float, ...] = (1.0, 0.9)
    """User compliance cases."""
    learner: QLearningConfig = field(default_factory=QLearningConfig)
    """The paper's Q-learning with UCB: its hyperparameters (also of the shared-labels learner)."""
    headline: LearnerConfig = field(default_factory=lambda: learner_config(DEFAULT_LEARNER))
    """The learner of the study's headline (the pooled learner by default), run beside the paper's."""
    study: StudyConfig | None = None
    """Simulated-study parameters; ``None`` is the default study with ``seed``."""
    cart_encoding: str = "onehot"
    """State encoding of the CART (see docs/lfd.md)."""


def _label_counts(demos) -> dict[str, dict[str, int]]:
    usable = [d for d in demos if d.usable]
    return {
        "speech": {s.value: sum(d.speech_label == s for d in usable) for s in SpeechLabel},
        "movement": {m.value: sum(d.movement_label == m for d in usable) for m in MovementLabel},
    }


def _fill_repository(config: PipelineConfig, activity: Activity, progress: Progress) -> tuple[Repository, MovementThresholds | None, Path | None]:
    """Load or simulate the demonstrations, label and import them; returns the open repository.

    The input file is checked whole before a database is touched; a fresh default
    repository is built beside the old one and replaces it only when complete.
    Labels use the repository's movement cut points (:func:`~assistlearn.labeling.import_labeled`).
    """
    progress.stage("demonstrations")
    if config.demos is not None:
        demos = read_jsonl(config.demos, activity=activity)
        if not demos:
            raise DemonstrationError("the file holds no demonstration", file=config.demos)
    elif config.database is None:
        demos = simulate_study(activity, config.study or StudyConfig(seed=config.seed))
    else:
        demos = []
    progress.stage("behavior repository")
    source = str(config.demos) if config.demos else "simulated study"
    if config.database is not None:
        repo = Repository(config.database)
        thresholds = import_labeled(repo, demos, activity=activity, source=source)[1] if demos else None
        if thresholds is None:
            stored = repo.get_setting(THRESHOLDS_SETTING)
            thresholds = MovementThresholds.from_dict(stored) if stored else None
        return repo, thresholds, None
    building = config.out / "behaviors.db.building"
    building.unlink(missing_ok=True)
    repo = Repository(building)
    try:
        _, thresholds = import_labeled(repo, demos, activity=activity, source=source)
    except BaseException:
        repo.close()
        building.unlink(missing_ok=True)
        raise
    return repo, thresholds, building


def run_pipeline(config: PipelineConfig, progress: Progress | None = None) -> dict:
    """Run the whole study; returns the results dict also written to ``out/results.json``."""
    progress = progress or _Silent()
    activity = load_activity(config.activity)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    config = replace(config, out=out)
    repo, thresholds, building = _fill_repository(config, activity, progress)
    try:
        results, result, policy, cv, variant_curves = _learn(config, activity, repo, thresholds, progress)
    except BaseException:
        repo.close()
        if building is not None:
            building.unlink(missing_ok=True)  # the old repository stays as it was
        raise
    repo.close()
    if building is not None:
        os.replace(building, out / "behaviors.db")
    results["repository"] = str(out / "behaviors.db") if building is not None else str(config.database)

    progress.stage("figures and report")
    write_json(out / "curves.json", {"config": result.config, "curves": result.curves, "variants": variant_curves})
    from . import report  # matplotlib only now

    learners = {
        name: {"config": result.config, "records": results[key]["personalization"], "curves": variant_curves[key]}
        for name, key in ((results["learner"]["name"], "learner"), ("shared labels", "shared_labels"))
    }
    results["files"] = report.write_all(results, result.to_dict(), policy, cv, out, learners)
    write_json(out / "results.json", results)
    return results


def _learn(config: PipelineConfig, activity: Activity, repo: Repository, thresholds, progress: Progress):
    out = config.out
    demos = repo.demonstrations(activity=activity.name)
    usable = [d for d in demos if d.usable]
    if not usable:
        raise DemonstrationError(
            f"no usable demonstration of {activity.name!r} to learn from",
            file=config.demos if config.demos is not None else (config.database or repo.location),
        )

    progress.stage("CART: 10-fold cross-validation")
    X, y = state_features(activity, usable)
    cart = CARTPolicy.for_activity(activity, encoding=config.cart_encoding, random_state=config.seed)
    cv = cross_validate_policy(cart, X, y, n_splits=10, seed=config.seed, classes=list(activity.behavior_ids))
    policy = CARTPolicy.for_activity(activity, encoding=config.cart_encoding, random_state=config.seed).fit(X, y)
    models = out / "models"
    models.mkdir(exist_ok=True)
    cart_path = policy.save(models / "cart.skops")
    repo.add_model("cart", "cart", str(cart_path), {"encoding": config.cart_encoding}, {"cv_accuracy": cv.accuracy})

    available = available_actions(activity, repo.labeled_behaviors(activity=activity.name))
    pconf = PersonalizationConfig(
        users=config.users, compliances=config.compliances, n_runs=config.runs,
        n_episodes=config.episodes, seed=config.seed, learner=config.learner,
    )
    total = len(config.users) * len(config.compliances) * 2 * config.runs * config.episodes
    progress.stage("personalization: Q-learning with UCB", total)
    optima: dict = {}
    result = run_personalization(
        activity, {"lfd_rl": CARTProposer(policy), "rl_only": None}, pconf, available, progress.advance, optima
    )
    summary = summarize(result.records)
    speed = speedups(summary, "lfd_rl")

    def variant(description: str, learner: LearnerConfig, labeled: np.ndarray | None) -> dict:
        progress.stage(description, total)
        run = run_personalization(
            activity, {"lfd_rl": CARTProposer(policy), "rl_only": None}, replace(pconf, learner=learner), labeled,
            progress.advance, optima,
        )
        rows = summarize(run.records)
        return {"personalization": run.records, "summary": rows,
                "speedup": {f"{c:g}": v for c, v in speedups(rows, "lfd_rl").items()}, "curves": run.curves}

    shared = shared_labels_config(config.learner)
    name = learner_name(config.headline)
    variants = {
        # The headline: the product's learner, LfD+RL against RL-only.
        "learner": {"name": name, **variant(f"{name} learner, repository's labeled behaviors", config.headline, available)},
        "learner_all_labels": {"name": name, **variant(f"{name} learner, all labeled behaviors", config.headline, None)},
        # The paper assumes all nine labeled variants of every behavior exist; a
        # repository of 15 demonstrators rarely has them all.
        "all_labels": variant("personalization with all 81 labeled behaviors (the paper's premise)", config.learner, None),
        # "Untried first, then greedy": the reading of the paper's UCB under which
        # its 100%-compliance numbers come out.
        "ablation_lambda0_all_labels": variant("ablation: lambda = 0, all labeled behaviors", replace(config.learner, lam=0.0), None),
        # Our learner: the labels that help this user are shared across states.
        "shared_labels": variant("shared labels, repository's labeled behaviors", shared, available),
        "shared_labels_all_labels": variant("shared labels, all labeled behaviors", shared, None),
    }
    curves = {key: v.pop("curves") for key, v in variants.items()}
    thresholds_dict = thresholds.to_dict() if thresholds is not None else None
    results = {
        "assistlearn_version": __version__,
        "activity": activity.name,
        "config": _config_dict(config),
        "lfd": {
            "n_demonstrations": len(demos),
            "n_usable": len(usable),
            "n_demonstrators": len({d.demonstrator for d in demos}),
            "unusable_reasons": _reasons(demos),
            "cv_accuracy": cv.accuracy,
            "per_behavior": cv.to_dict()["per_behavior"],
            "confusion": cv.to_dict()["confusion"],
            "cv_notes": cv.to_dict().get("notes", []),
            "encoding": config.cart_encoding,
            "tree_depth": int(policy.estimator_.get_depth()),
            "tree_leaves": int(policy.estimator_.get_n_leaves()),
            "generalization_accuracy": generalization_accuracy(policy, activity),
            "rules": policy.explain(),
            "model": str(cart_path),
        },
        "labels": {**_label_counts(demos), "movement_thresholds": thresholds_dict},
        "available_labeled_behaviors": int(available.sum()),
        "personalization": result.records,
        "summary": summary,
        "speedup": {f"{c:g}": v for c, v in speed.items()},
        "missing_preferred": _missing_preferred(activity, available, config.users),
        **variants,
        "paper": {
            "lfd": PAPER_LFD,
            "labels": PAPER_LABELS,
            "personalization": [
                {"method": m, "compliance": c, **v} for (m, c), v in PAPER_PERSONALIZATION.items()
            ],
        },
    }
    repo.add_model("q_policies", "q_policy", str(out / "curves.json"), asdict(config.learner),
                   {f"speedup_{k}": v["ratio"] for k, v in results["speedup"].items()})
    return results, result, policy, cv, curves


def _missing_preferred(activity: Activity, available: np.ndarray, users) -> dict[str, list[str]]:
    """Per user: the behaviors whose preferred labeled variant the repository lacks."""
    from ..users import load_profile

    out = {}
    for user in users:
        profile = load_profile(user)
        missing = []
        for b in activity.behavior_ids:
            speech, movement = profile.preferred_speech, profile.preferred_movement
            if not available[activity.encode_action(b, speech, movement)]:
                missing.append(f"{b} ({speech.value}, {movement.value})")
        out[profile.name] = missing
    return out


def _reasons(demos) -> dict[str, int]:
    out: dict[str, int] = {}
    for d in demos:
        if not d.usable:
            out[d.unusable_reason or "unknown"] = out.get(d.unusable_reason or "unknown", 0) + 1
    return out


def _config_dict(config: PipelineConfig) -> dict:
    d = asdict(config)
    d["out"] = str(config.out)
    d["demos"] = None if config.demos is None else str(config.demos)
    d["study"] = None if config.study is None else asdict(config.study)
    return d
