"""The files a study writes into its output folder, each named once.

The study writes its files where :func:`study_outputs` says (the figures and the report by
:func:`~.report.write_all`), and :func:`~.pipeline.run_pipeline` gives the same names to
:func:`~assistlearn._outputs.staged_outputs` before it computes: a file of the user's at one of
them is refused at once, not after the study has learned. They follow from the study's settings
alone: whether it builds its own repository, and its headline learner.
"""

from __future__ import annotations

from .._outputs import RESULTS

REPOSITORY = "behaviors.db"
"""The study's repository in its output folder (unless ``--db`` names another)."""
CART = "models/cart.skops"
"""The study's CART in its output folder, as its model row names it."""
CURVES = "curves.json"
"""The study's learning curves in its output folder, as its model row names them."""
REPORT = "report.html"
"""The study's page, its figures embedded."""
FIGURES = "figures"
"""The folder of the study's figures (a PNG file each) in its output folder."""
PAPER_FIGURES = ("figure7_tree", "table3_rates", "figure8_cumulative_reward", "figure8_shortfall", "figure9_steps",
                 "table4_labels")
"""The figures of the CART and of the paper's learner, by name."""
SHARED_LABELS = "shared labels"
"""The name of the shared-labels learner in the study's figures."""


def learner_figures(headline: str) -> dict[str, str]:
    """The learners a study draws beside the paper's, the headline learner (named ``headline``)
    first: their names -> the keys of their runs in ``results.json``."""
    return {headline: "learner", SHARED_LABELS: "shared_labels"}


def learner_figure_names(name: str, headline: str) -> tuple[str, ...]:
    """The figures of the learner ``name``: its Figure 8, and for the headline learner its Figure 9."""
    key = name.replace(" ", "_")
    return (f"figure8_{key}", f"figure9_{key}") if name == headline else (f"figure8_{key}",)


def figure_files(headline: str) -> dict[str, str]:
    """The study's figures by name, in the order they are drawn: the file of each in the output folder."""
    names = [*PAPER_FIGURES, *(n for name in learner_figures(headline) for n in learner_figure_names(name, headline))]
    return {name: f"{FIGURES}/{name}.png" for name in names}


def study_outputs(headline: str, own_repository: bool) -> tuple[str, ...]:
    """Every file a study writes into its output folder, relative to it: its repository (if it builds
    its own: no ``--db``), CART, learning curves, figures, report and results."""
    return (*((REPOSITORY,) if own_repository else ()), CART, CURVES, *figure_files(headline).values(), REPORT,
            RESULTS)
