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

from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import __version__
from .._files import recorded_path, write_json
from .._outputs import RESULTS, staged_outputs
from ..activities import Activity, load_activity
from ..agents.candidates import available_actions
from ..agents.learners import DEFAULT_LEARNER, LearnerConfig, learner_config, learner_name
from ..agents.qlearning import QLearningConfig, shared_labels_config
from ..demonstrations.jsonl import check_jsonl
from ..demonstrations.study import StudyConfig, simulate_study
from ..errors import DemonstrationError, UnfinishableError
from ..labeling import THRESHOLDS_SETTING, MovementThresholds, import_labeled
from ..lfd import CARTPolicy, cross_validate_policy, generalization_accuracy, state_features
from ..lfd.proposer import CARTProposer
from ..repository import Repository
from ..states import MovementLabel, SpeechLabel
from ..users import load_profile
from .cases import unfinishable_cases
from .learned import Learned, VariantRun
from .paper import PAPER_LABELS, PAPER_LFD, PAPER_PERSONALIZATION
from .personalization import PAPER_USERS, PersonalizationConfig, PersonalizationResult, experiment_cases, run_learners
from .progress import Progress, Silent
from .records import curves_to_dict
from .replacing import check_replaceable, mark_own
from .study_files import CART, CURVES, REPOSITORY, learner_figures, study_outputs
from .summary import speedups, speedups_to_dict, summarize
from .warmup import compile_learners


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
    folds: int = 10
    """Folds of the CART's cross-validation (the paper's 10); at most the usable demonstrations."""

    def personalization(self) -> PersonalizationConfig:
        """The settings of the study's personalization runs (the paper's learner)."""
        return PersonalizationConfig(users=self.users, compliances=self.compliances, n_runs=self.runs,
                                     n_episodes=self.episodes, seed=self.seed, learner=self.learner)


def _label_counts(demos) -> dict[str, dict[str, int]]:
    usable = [d for d in demos if d.usable]
    return {
        "speech": {s.value: sum(d.speech_label == s for d in usable) for s in SpeechLabel},
        "movement": {m.value: sum(d.movement_label == m for d in usable) for m in MovementLabel},
    }


def _fill_repository(config: PipelineConfig, activity: Activity, progress: Progress, work: Path,
                     warn) -> tuple[Repository, MovementThresholds | None]:
    """Load or simulate the demonstrations, label and import them; returns the open repository.

    The input file is checked whole before a database is touched; a fresh default
    repository is built in the run's private folder ``work`` (see :func:`run_pipeline`).
    Labels use the repository's movement cut points (:func:`~assistlearn.labeling.import_labeled`).
    """
    progress.stage("demonstrations")
    if config.demos is not None:
        demos, _, warnings = check_jsonl(config.demos, activity=activity, every=False)  # the first bad record raises
        for warning in warnings if warn is not None else ():
            warn(warning)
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
        return repo, thresholds
    repo = Repository(work / REPOSITORY)
    try:
        _, thresholds = import_labeled(repo, demos, activity=activity, source=source)
        mark_own(repo)  # what tells the next study on the folder these demonstrations from the user's
    except BaseException:
        repo.close()
        raise
    return repo, thresholds


N_SERIES = 7 * 2
"""Learning runs per (user, compliance, run) of a study: the main one and the six variants of
:func:`_learn`, each LfD+RL and RL-only (for :meth:`~.personalization.PersonalizationConfig.check_memory`)."""


def run_pipeline(config: PipelineConfig, progress: Progress | None = None,
                 warn: Callable[[DemonstrationError], None] | None = None) -> dict:
    """Run the whole study; returns the results dict also written to ``out/results.json``.

    A run's outputs appear together or not at all, and one run writes to ``out`` at a
    time (:func:`~assistlearn._outputs.staged_outputs`). A study that cannot fit in
    memory is refused before ``out`` is touched (:meth:`~.personalization.PersonalizationConfig.check_memory`),
    and so is one whose ``out/behaviors.db`` holds what no study wrote, which it would replace
    (:func:`~.replacing.check_replaceable`; again before the outputs are moved in), and one with a
    file of the user's at one of its outputs' names (:func:`~.study_files.study_outputs`).
    ``warn`` is told of each joint of ``config.demos`` beyond Casper's limits, as ``demos check``
    tells them (:func:`~assistlearn.demonstrations.jsonl.check_jsonl`).
    Paths in the results are relative to ``out`` (:func:`~assistlearn._files.recorded_path`).
    A user whom the repository's labeled behaviors leave stuck is left out of every run and
    named in ``unfinishable_users``; if every user is, their first :class:`UnfinishableError`.
    """
    progress = progress or Silent()
    activity = load_activity(config.activity)
    config = replace(config, out=Path(config.out))
    config.personalization().check_memory(N_SERIES, "this study", activity)
    if config.database is None:
        check_replaceable(config.out / REPOSITORY)
    outputs = study_outputs(learner_name(config.headline), config.database is None)
    with staged_outputs(config.out, "study", outputs) as work:
        return _run_into(config, activity, progress, work, warn)


def _run_into(config: PipelineConfig, activity: Activity, progress: Progress, work: Path, warn) -> dict:
    out = config.out
    repo, thresholds = _fill_repository(config, activity, progress, work, warn)
    try:
        learned = _learn(config, activity, repo, thresholds, progress, work)
    except UnfinishableError as exc:  # the demonstrations lack what a user needs: say where they are
        raise UnfinishableError(exc.message, **_demonstrations_source(config, activity, repo)) from None
    finally:
        repo.close()
    results, result = learned.results, learned.main
    results["repository"] = REPOSITORY if config.database is None else recorded_path(config.database, out)

    progress.stage("figures and report")
    write_json(work / CURVES,
               {"config": result.config, "curves": curves_to_dict(result.curves), "variants": learned.variant_curves})
    from . import report  # matplotlib only now

    learners = {name: learned.variants[key] for name, key in learner_figures(results["learner"]["name"]).items()}
    files = report.write_all(results, result, learned.policy, learned.cv, work, learners)
    results["files"] = {k: Path(v).relative_to(work).as_posix() for k, v in files.items()}  # within out
    if config.database is None:  # an assist session may have stored a policy there meanwhile
        check_replaceable(out / REPOSITORY)
    write_json(work / RESULTS, results)
    return results


def _demonstrations_source(config: PipelineConfig, activity: Activity, repo: Repository) -> dict[str, str | None]:
    """Where an error about the study's demonstrations points (``file`` and ``field``): the user's
    file or repository (a URL without its password), or for the simulated study the activity's
    ``demonstrations``, which it simulates (its repository is the run's staged one, gone once it fails)."""
    if config.demos is not None:
        return {"file": config.demos, "field": None}
    if config.database is not None:
        return {"file": repo.location, "field": None}
    return {"file": activity.source, "field": "demonstrations"}


def _learn(config: PipelineConfig, activity: Activity, repo: Repository, thresholds, progress: Progress,
           work: Path) -> Learned:
    out = config.out
    demos = repo.demonstrations(activity=activity.name)
    usable = [d for d in demos if d.usable]
    if not usable:
        raise DemonstrationError(f"no usable demonstration of {activity.name!r} to learn from",
                                 **_demonstrations_source(config, activity, repo))
    # Stratified folds need one behavior with a demonstration in each fold (scikit-learn's rule).
    behavior, most = Counter(d.behavior for d in usable).most_common(1)[0]
    if most < config.folds:
        fewer = f", or fewer folds with --folds (2 to {most})" if most >= 2 else " (at least 2 of one behavior)"
        which = f"all of {behavior!r}" if most == len(usable) else f"at most {most} of one behavior ({behavior!r})"
        raise DemonstrationError(
            f"{len(usable)} usable demonstration{'s' if len(usable) != 1 else ''}, {which}, are too few for "
            f"{config.folds}-fold cross-validation: give more demonstrations{fewer}",
            **_demonstrations_source(config, activity, repo),
        )

    progress.stage(f"CART: {config.folds}-fold cross-validation")
    X, y = state_features(activity, usable)
    cart = CARTPolicy.for_activity(activity, encoding=config.cart_encoding, random_state=config.seed)
    cv = cross_validate_policy(cart, X, y, n_splits=config.folds, seed=config.seed, classes=list(activity.behavior_ids))
    policy = CARTPolicy.for_activity(activity, encoding=config.cart_encoding, random_state=config.seed).fit(X, y)
    policy.save(work / CART)
    cart_path = out / CART  # where it will be once the run is complete
    repo.add_model("cart", "cart", str(cart_path), {"encoding": config.cart_encoding}, {"cv_accuracy": cv.accuracy})

    available = available_actions(activity, repo.labeled_behaviors(activity=activity.name))
    users, optima = config.users, {}
    config, unfinishable = _finishing(config, activity, available, optima)
    pconf = config.personalization()
    compile_learners(activity, progress)
    shared = shared_labels_config(config.learner)
    # Every personalization run of the study, by its key in results.json: its learner and the
    # labeled behaviors it may choose (None: all of them).
    series = {
        # The paper's learner on the repository's labeled behaviors.
        "main": (config.learner, available),
        # The headline: the product's learner, LfD+RL against RL-only.
        "learner": (config.headline, available),
        "learner_all_labels": (config.headline, None),
        # The paper assumes all nine labeled variants of every behavior exist; a
        # repository of 15 demonstrators rarely has them all.
        "all_labels": (config.learner, None),
        # "Untried first, then greedy": the reading of the paper's UCB under which
        # its 100%-compliance numbers come out.
        "ablation_lambda0_all_labels": (replace(config.learner, lam=0.0), None),
        # Our learner: the labels that help this user are shared across states.
        "shared_labels": (shared, available),
        "shared_labels_all_labels": (shared, None),
    }
    runs = _run_series(activity, series, policy, pconf, progress, optima)
    result = runs.pop("main")
    summary = summarize(result.records)
    speed = speedups(summary, "lfd_rl")
    name = learner_name(config.headline)
    variants = {}
    for key, run in runs.items():
        rows = summarize(run.records)
        variants[key] = VariantRun(run.records, rows, speedups(rows, "lfd_rl"), run.curves,
                                   name if key in ("learner", "learner_all_labels") else None)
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
            "folds": config.folds,
            "per_behavior": cv.to_dict()["per_behavior"],
            "confusion": cv.to_dict()["confusion"],
            "cv_notes": cv.to_dict().get("notes", []),
            "encoding": config.cart_encoding,
            "tree_depth": int(policy.estimator_.get_depth()),
            "tree_leaves": int(policy.estimator_.get_n_leaves()),
            "generalization_accuracy": generalization_accuracy(policy, activity),
            "rules": policy.explain(),
            "model": CART,
        },
        "labels": {**_label_counts(demos), "movement_thresholds": thresholds_dict},
        "labeled_behaviors": activity.n_actions,
        "available_labeled_behaviors": int(available.sum()),
        "personalization": [r.to_dict() for r in result.records],
        "summary": [s.to_dict() for s in summary],
        "speedup": speedups_to_dict(speed),
        "missing_preferred": _missing_preferred(activity, available, users),
        "unfinishable_users": unfinishable,
        **{key: run.to_dict() for key, run in variants.items()},
        "paper": {
            "lfd": PAPER_LFD,
            "labels": PAPER_LABELS,
            "personalization": [
                {"method": m, "compliance": c, **v} for (m, c), v in PAPER_PERSONALIZATION.items()
            ],
        },
    }
    repo.add_model("personalization", "learning_curves", str(out / CURVES), asdict(config.learner),
                   {f"speedup_{c:g}": s.ratio for c, s in speed.items()})  # the metrics' names
    return Learned(results, result, policy, cv, variants)


def _finishing(config: PipelineConfig, activity: Activity, available: np.ndarray,
               optima: dict) -> tuple[PipelineConfig, list[dict]]:
    """``config`` without the users the study cannot finish with (at some compliance, the repository's
    labeled behaviors leave them stuck: :func:`~.cases.unfinishable_cases`), and a record of each
    such case for ``results.json``; if every user is, the first one's :class:`UnfinishableError`."""
    pconf = config.personalization()
    cases = experiment_cases(activity, pconf)
    stuck = unfinishable_cases(cases, pconf.gamma, np.broadcast_to(available, (activity.n_states, activity.n_actions)),
                               optima, pconf.max_episode_steps)
    dropped = {case.user_index for case, _ in stuck}
    if stuck and len(dropped) == len(pconf.users):
        raise stuck[0][1]
    records = [{"user": case.profile.name, "compliance": case.compliance, **exc.to_dict()} for case, exc in stuck]
    return replace(config, users=tuple(u for i, u in enumerate(config.users) if i not in dropped)), records


def _run_series(activity: Activity, series: dict[str, tuple[LearnerConfig, np.ndarray | None]], policy: CARTPolicy,
                pconf: PersonalizationConfig, progress: Progress, optima: dict) -> dict[str, PersonalizationResult]:
    """Each of ``series`` (key -> learner and labeled behaviors), LfD+RL against RL-only, on paired runs.

    The series that choose among the same labeled behaviors learn in one
    :func:`~.personalization.run_learners` (the users' exact tables are built once for
    them all), as many as have different names (a record names its learner).
    """
    calls: list[tuple[np.ndarray | None, dict[str, tuple[str, LearnerConfig]]]] = []  # name -> (key, learner)
    for key, (learner, labeled) in series.items():
        name = learner_name(learner)
        call = next((c for m, c in calls if m is labeled and name not in c), None)
        if call is None:
            call = {}
            calls.append((labeled, call))
        call[name] = (key, learner)
    total = len(pconf.users) * len(pconf.compliances) * 2 * pconf.n_runs * pconf.n_episodes
    out: dict[str, PersonalizationResult] = {}
    for labeled, call in calls:
        which = (f"the repository's {int(labeled.sum())} labeled behaviors" if labeled is not None
                 else f"all {activity.n_actions} labeled behaviors")
        # Short enough for an 80-column progress bar, and for its "done in" line.
        progress.stage(f"{len(call)} learner{'s' if len(call) > 1 else ''} on {which}", total * len(call))
        learned = run_learners(activity, {"lfd_rl": CARTProposer(policy), "rl_only": None},
                               {name: learner for name, (_, learner) in call.items()}, pconf, labeled, progress.advance,
                               optima)
        out.update({key: learned[name] for name, (key, _) in call.items()})
    return {key: out[key] for key in series}


def _missing_preferred(activity: Activity, available: np.ndarray, users) -> dict[str, list[str]]:
    """Per user: the behaviors whose preferred labeled variant the repository lacks."""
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
    d["out"] = "."  # the results are in it; every path below is relative to it
    d["demos"] = None if config.demos is None else recorded_path(config.demos, config.out)
    d["database"] = None if config.database is None else recorded_path(config.database, config.out)
    d["users"] = [recorded_path(u, config.out) for u in config.users]
    d["study"] = None if config.study is None else asdict(config.study)
    return d
