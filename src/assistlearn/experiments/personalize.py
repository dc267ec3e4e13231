"""``assistlearn personalize``: one learner's personalization experiment, written into a folder.

:func:`personalize` runs :func:`~.personalization.run_learners` for one learner with
a proposer's candidates and with RL-only, and writes ``results.json`` (records per
method, compliance and user, mean curves, summary, speedup, config) and Figures 8
and 9 into the output folder, all at once or not at all
(:func:`~assistlearn._outputs.staged_outputs`).
"""

from __future__ import annotations

from pathlib import Path

from .._files import recorded_path, write_json
from .._outputs import RESULTS, staged_outputs
from ..activities import Activity
from ..agents.candidates import BehaviorProposer
from ..agents.learners import LearnerConfig
from .methods import RL_ONLY
from .personalization import PersonalizationConfig, experiment_cases, run_learners
from .progress import Progress, Silent
from .summary import speedups, speedups_to_dict, summarize
from .warmup import compile_learners

FIGURES = {"figure8": "figures/figure8_cumulative_reward.png", "figure9": "figures/figure9_steps.png"}
"""The figures of the run, by name, within the output folder."""


def personalize(activity: Activity, method: str, proposer: BehaviorProposer, name: str, learner: LearnerConfig,
                config: PersonalizationConfig, out: str | Path,
                progress: Progress | None = None) -> tuple[dict, dict[str, Path]]:
    """Learn every user of ``config`` with ``learner`` (named ``name``), candidates of ``proposer``
    (``method``) against RL-only; write the results and figures into ``out``.

    Returns the results (as in ``results.json``) and the files written, by name.
    A run too big for memory is refused before ``out`` is touched
    (:meth:`~.personalization.PersonalizationConfig.check_memory`); another run writing ``out``, and a
    file of the user's at one of its outputs' names, are refused at once, before the learners compile.
    """
    from .figures import plot_cumulative_reward, plot_steps  # matplotlib only now

    out, progress = Path(out), progress or Silent()
    config.check_memory(2, "this run", activity)
    cases = experiment_cases(activity, config)  # a user's file that cannot serve is told before the learners compile
    with staged_outputs(out, "personalize", (RESULTS, *FIGURES.values())) as work:
        compile_learners(activity, progress)
        progress.stage(f"{name} learner: LfD+RL and RL-only",
                       len(config.users) * len(config.compliances) * 2 * config.n_runs * config.n_episodes)
        result = run_learners(activity, {method: proposer, RL_ONLY: None}, {name: learner}, config, None,
                              progress.advance, cases=cases)[name]
        summary = summarize(result.records)
        data = {**result.to_dict(), "summary": [s.to_dict() for s in summary],
                "speedup": speedups_to_dict(speedups(summary, method))}
        data["config"]["users"] = [recorded_path(u, out) for u in config.users]
        plot_cumulative_reward(result.records, result.curves, work / FIGURES["figure8"], learner=f"{name} learner")
        plot_steps(result.records, result.curves, work / FIGURES["figure9"])
        write_json(work / RESULTS, data)
    return data, {"results": out / RESULTS, **{k: out / v for k, v in FIGURES.items()}}
