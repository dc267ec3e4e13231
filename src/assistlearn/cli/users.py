"""Commands on simulated users: generate a population of profiles."""

from __future__ import annotations

from pathlib import Path

import typer

from .._text import plural
from ._common import console, one_of, seed_option, user_errors, users_app


def _kinds():
    from ..users.population import KINDS

    return KINDS


@users_app.command("generate")
@user_errors
def users_generate(
    kind: str = typer.Option(..., callback=one_of("kind of user", _kinds), help="Kind of users: global, by-functioning, by-step, graded, drifting, mixed."),
    n: int = typer.Option(10, "--n", min=1, help="Number of users."),
    seed: int = seed_option("Seed of the population: same seed, same files."),
    out: Path = typer.Option(..., help="Folder for the profiles (<kind>-<NN>.yaml)."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
) -> None:
    """Draw N user profiles of one kind (distributions in docs/users.md) and write them as YAML."""
    from ..activities import load_activity
    from ..users.population import write_population

    paths = write_population(out, load_activity(activity), kind, n, seed)
    console.print(f"{plural(len(paths), 'user')} of kind {kind} -> {out}")
