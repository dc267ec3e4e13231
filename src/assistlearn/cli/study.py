"""Commands of the study: study, personalize, optimum, list, explain."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .._text import hanging, plural
from ._common import (DB_HELP, _Bars, _bars, app, console, db_option, err, learners, number_option, one_of, print_warning,
                      seed_option, user_errors)
from ._tables import format_option, print_tables, say
from ._experiment import LEARNER_HELP, PROPOSER_HELP, learner_option, proposer_option


@app.command()
@user_errors
def study(
    out: Path = typer.Option(Path("out/study"), help="Folder for the repository, models, results, figures, report."),
    seed: int = seed_option("Root seed of the simulated study and of every learning run."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    demos: Optional[Path] = typer.Option(None, help="Demonstrations (JSON Lines) instead of the simulated study."),
    database: Optional[str] = db_option(None, DB_HELP + " Default: OUT/behaviors.db.", "--database"),
    episodes: int = typer.Option(500, min=20, help="Learning episodes per run."),
    runs: int = typer.Option(5, min=1, help="Learning runs per method, user and compliance."),
    alpha_power: float = number_option(0.0, min=0.0, max=1.0, help="Step size alpha * n(s,a)^-p, p in [0, 1]; 0 is the paper's constant 0.3."),
    lam: float = number_option(0.1, min=0.0, max=100.0, help="UCB exploration weight lambda, in [0, 100]."),
    learner: str = typer.Option("pooled", callback=one_of("learner", learners), help="The headline's learner: pooled (the default), shared or paper; the paper's learner always runs beside it."),
    folds: int = typer.Option(10, min=2, help="Folds of the CART's cross-validation (the paper's 10); at most the usable demonstrations."),
    format: str = format_option(),
) -> None:
    """Run the whole study: demonstrations, repository, labels, CART, personalization, report."""
    from ..agents.learners import learner_config
    from ..agents.qlearning import QLearningConfig
    from .._outputs import RESULTS
    from ..experiments.pipeline import PipelineConfig, run_pipeline
    from ..experiments.study_files import FIGURES, REPORT
    from ..experiments.tables import study_tables

    config = PipelineConfig(
        out=out, seed=seed, activity=activity, demos=demos, database=database, episodes=episodes, runs=runs,
        learner=QLearningConfig(alpha_power=alpha_power, lam=lam), headline=learner_config(learner), folds=folds,
    )
    with _bars() as bars:
        progress = _Bars(bars)
        results = run_pipeline(config, progress, warn=print_warning)
        progress.close()
    print_tables(study_tables(results), format)
    say(format).print(f"results: {out / RESULTS}\nfigures: {out / FIGURES}\nreport:  {out / REPORT}", highlight=False)


@app.command()
@user_errors
def personalize(
    users: Optional[str] = typer.Option(None, help="Users: comma-separated bundled user names, profile files and folders of profiles; default: the paper's six, user1..user6."),
    compliance: list[float] = number_option([1.0, 0.9], "--compliance", above=0.0, max=1.0, help="A user compliance in (0, 1] to run; repeat the option for several."),
    learner: Optional[str] = typer.Option(None, callback=one_of("learner", lambda: learners(limit=True)), help="The learner: " + LEARNER_HELP + "; or limit, told the user's preference structure (see compare-learners)."),
    proposer: str = typer.Option("oracle", help=PROPOSER_HELP),
    episodes: int = typer.Option(500, min=20, help="Episodes per run."),
    runs: int = typer.Option(5, min=1, help="Runs per method, user and compliance."),
    seed: int = seed_option("Root seed."),
    out: Path = typer.Option(Path("out/personalize"), help="Folder for results.json and the figures."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    alpha_power: float = number_option(0.0, min=0.0, max=1.0, help="Q-learning learners (paper, shared) only: step size alpha * n(s,a)^-p, p in [0, 1]; 0 is the paper's constant 0.3."),
    lam: float = number_option(0.1, min=0.0, max=100.0, help="Q-learning learners (paper, shared) only: UCB exploration weight lambda, in [0, 100]."),
    share_labels: bool = typer.Option(False, "--share-labels", hidden=True, help="Deprecated: --learner shared."),
    tree: Optional[Path] = typer.Option(None, hidden=True, help="Deprecated: --proposer FILE."),
    format: str = format_option(),
) -> None:
    """The personalization experiment alone (Figures 8 and 9): LfD+RL against RL-only, every labeled behavior available.

    Writes OUT/results.json (records per method, compliance and user, mean curves,
    summary, speedup, config) and OUT/figures/.
    """
    from ..activities import load_activity
    from ..experiments.personalization import PAPER_USERS, PersonalizationConfig
    from ..experiments.personalize import personalize as run
    from ..experiments.summary import speedups_from_dict, summary_rows
    from ..experiments.tables import personalize_table, speedup_lines
    from ..users import resolve_users

    if share_labels:
        err.print("--share-labels is deprecated: use --learner shared")
        learner = "shared"
    learner, config = learner_option(learner, alpha_power, lam)
    act = load_activity(activity)
    method, chosen = proposer_option(str(tree) if tree is not None else proposer)
    pconf = PersonalizationConfig(users=tuple(resolve_users(users)) if users is not None else PAPER_USERS, compliances=tuple(compliance), n_runs=runs,
                                  n_episodes=episodes, seed=seed, learner=config)
    with _bars() as bars:
        progress = _Bars(bars)
        data, files = run(act, method, chosen, learner, config, pconf, out, progress)
        progress.close()
    summary = summary_rows(data["summary"])
    print_tables([personalize_table(summary, f"The {learner} learner, all labeled behaviors, {plural(len(pconf.users), 'user')}, "
                                             f"{plural(runs, 'run')} x {plural(episodes, 'episode')}")], format)
    for line in speedup_lines(speedups_from_dict(data["speedup"])):
        say(format).print(line.replace("LfD+RL", "oracle+RL") if chosen.name == "oracle" else line)
    say(format).print(f"results: {files['results']}\nfigures: {files['figure8'].parent}", highlight=False)


@app.command()
@user_errors
def optimum(
    user: str = typer.Option("user1", help="Bundled user name or profile YAML file."),
    compliance: Optional[float] = number_option(None, above=0.0, max=1.0, help="Override the profile's (base) compliance, in (0, 1]."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    all_phases: bool = typer.Option(False, "--all-phases", help="A drifting user: the optimal behaviors of every phase, not only the first."),
    format: str = format_option(),
) -> None:
    """The exact optimum of a user model (policy iteration): return, spread, and the optimal path.

    A drifting user has one optimum per phase (from the phase's first episode on).
    """
    from .._tables import Column, Table
    from ..activities import load_activity
    from ..experiments.optimum_table import optimal_behavior_table
    from ..users import applying_phases, build_phases, load_profile
    from ..users.optimum import solve

    act = load_activity(activity)
    every = build_phases(act, load_profile(user), compliance)
    phases = [every[j] for j in applying_phases(every)]  # not a base that a drift entry at episode 0 shadows
    tables, optima = [], []
    for i, phase in enumerate(phases):
        sol = solve(phase.model)
        optima.append((phase.from_episode, sol.expected_return, sol.return_std, sol.discounted_value))
        where = f"from episode {phase.from_episode}: " if len(phases) > 1 else ""
        said = say(format)
        said.print(hanging(f"{where}expected cumulative reward {sol.expected_return:.4f} (std {sol.return_std:.4f}); "
                           f"discounted value {sol.discounted_value:.4f}", said.width, 2), highlight=False, soft_wrap=True)
        if i > 0 and not all_phases:
            continue
        title = "Optimal behavior in the states an optimal policy reaches"
        tables.append(optimal_behavior_table(act, sol, title + (f", from episode {phase.from_episode}" if len(phases) > 1 else "")))
    if format != "table":  # the lines above, as values on stdout (the terminal has them as the lines)
        tables.append(Table("The optimum of each phase", (
            Column("from_episode", "from episode"), Column("expected_return", "return", fmt="{:.4f}"),
            Column("return_std", "std", fmt="{:.4f}"), Column("discounted_value", "discounted", fmt="{:.4f}")),
            tuple(optima)))
    print_tables(tables, format)


@app.command("list")
def list_bundled() -> None:
    """The bundled activities, user profiles and population of simulated users."""
    from ..activities import bundled_activities
    from ..users import bundled_population, bundled_profiles

    console.print("activities: " + ", ".join(bundled_activities()))
    console.print("users: " + ", ".join(bundled_profiles()))
    population = bundled_population()
    console.print(f"population: {plural(len(list(population.glob('*.yaml'))), 'simulated user')} "
                  "(docs/users.md), named by file, in", highlight=False)
    console.print(f"  {population}", highlight=False, soft_wrap=True)


@app.command()
@user_errors
def explain(tree: Path = typer.Argument(..., help="A saved CART (.skops), e.g. out/study/models/cart.skops.")) -> None:
    """Print a saved CART's rules in words."""
    from ..lfd import CARTPolicy

    console.print(CARTPolicy.load(tree).explain(), highlight=False)


