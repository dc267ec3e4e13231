"""The ``compare-learners`` command: learners compared over a population of users."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .._text import percent, plural
from ..experiments.methods import LIMIT_METHOD
from ._common import _Bars, _bars, app, number_option, seed_option, user_errors
from ._experiment import LEARNER_HELP, PROPOSER_HELP, proposer_option
from ._tables import format_option, print_tables, say

HELP = (
    "Compare learners over a population of users, per kind of user (LfD+RL only).\n\n"
    "Every learner learns every user of the population at each compliance, RUNS times, with the same seeds "
    "for every learner: episodes to converge (the one convergence criterion), exact return of the greedy "
    "policy after 10, 30 and 100 episodes, undesirable user states until convergence and in all, recovery "
    "after a drifting user changes. Writes OUT/compare.json (records, summaries per kind, config), "
    "OUT/compare.png and OUT/compare.html.\n\n" + LIMIT_METHOD
)


@app.command("compare-learners", help=HELP)
@user_errors
def compare_learners(
    population: Optional[str] = typer.Option(None, help="Users: a folder of profiles, or comma-separated bundled names, files and folders; default: the bundled population (10 users of each kind)."),
    learners: str = typer.Option("paper,shared,pooled", help="Comma-separated learners to compare, of: " + LEARNER_HELP + ". The limit always runs beside them."),
    compliance: list[float] = number_option([1.0, 0.9], "--compliance", above=0.0, max=1.0, help="A user compliance in (0, 1] to run; repeat the option for several."),
    episodes: int = typer.Option(200, min=20, help="Episodes per run."),
    runs: int = typer.Option(5, min=1, help="Runs per learner, user and compliance."),
    seed: int = seed_option("Root seed (the same runs' seeds for every learner)."),
    proposer: str = typer.Option("oracle", help=PROPOSER_HELP),
    out: Path = typer.Option(Path("out/compare"), help="Folder for compare.json, compare.png and compare.html."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    ideal: bool = typer.Option(False, "--ideal", help="Also run the idealised searcher (told the user's preference groups, the change points and which help is the preferred labels'; a yardstick for how fast labels can be found) and print, per kind, its users within 0.1 after 10 and 30 episodes beside the learners'."),
    format: str = format_option(),
) -> None:
    from ..activities import load_activity
    from ..experiments.compare import CompareConfig, compare_learners as run
    from .._tables import Table
    from ..experiments.compare_report import COMPARE_LEGEND, compare_columns, compare_table
    from ..users import resolve_users

    config = CompareConfig(
        users=tuple(resolve_users(population)) if population is not None else (),
        learners=tuple(name.strip() for name in learners.split(",")), compliances=tuple(compliance),
        n_runs=runs, n_episodes=episodes, seed=seed, ideal=ideal,
    )
    act = load_activity(activity)
    method, chosen = proposer_option(proposer)
    with _bars() as bars:
        progress = _Bars(bars)
        result, files = run(act, chosen, method, config, out, progress)
        progress.close()
    compliances = sorted(set(config.compliances), reverse=True)
    tables = [compare_table(result.summaries, c,
                            f"{percent(c)} compliance, {method}, {plural(runs, 'run')} x {plural(episodes, 'episode')}",
                            note=COMPARE_LEGEND if c == compliances[-1] else "")
              for c in compliances]
    if ideal:
        from ..experiments.ideal import IDEAL_LEGEND, ideal_tables

        found = ideal_tables(result.ideal, result.summaries)
        tables += [Table(title, compare_columns(header, left=1), tuple(rows),
                         note=IDEAL_LEGEND if j == len(found) - 1 else "")
                   for j, (title, header, rows) in enumerate(found)]
    print_tables(tables, format)
    for name, path in files.items():
        say(format).print(f"{name}: {path}", highlight=False)
