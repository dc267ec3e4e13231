"""What ``personalize`` and ``compare-learners`` share: their proposer, learner and printing."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from .._text import hanging
from ._common import console

LEARNER_HELP = "pooled (pooled Bayesian evidence; the default learner), shared (session 2's shared labels), paper (the paper's Q-learning with UCB)"
"""The learners a user may choose, for the options' help (a test checks that it names every one of
``LEARNER_NAMES`` and the default: the command line does not import the learners until a command runs)."""

PROPOSER_HELP = (
    "Candidates of LfD+RL: 'oracle' (the activity's ground truth; method oracle_rl) or a saved CART "
    "(.skops, e.g. the study's models/cart.skops; method lfd_rl)."
)


def proposer_option(value: str):
    """``(method, proposer)`` of a ``--proposer`` value: ``oracle`` or a CART file."""
    from ..agents.candidates import GroundTruthProposer
    from ..experiments.methods import LFD_RL, ORACLE_RL

    if value == "oracle":
        return ORACLE_RL, GroundTruthProposer()
    from ..lfd import CARTPolicy
    from ..lfd.proposer import CARTProposer

    return LFD_RL, CARTProposer(CARTPolicy.load(Path(value)), file=value)


def learner_option(name: str | None, alpha_power: float | None = None, lam: float | None = None):
    """``(name, config)`` of ``--learner NAME`` (``None``: the default learner).

    ``alpha_power`` and ``lam`` set a Q-learning learner's (the others have neither).
    """
    from ..agents.learners import DEFAULT_LEARNER, learner_config
    from ..agents.qlearning import QLearningConfig

    name = DEFAULT_LEARNER if name is None else name  # one of cli._common.learners(limit=True), as parsed
    config = learner_config(name)
    if isinstance(config, QLearningConfig):
        changes = {k: v for k, v in (("alpha_power", alpha_power), ("lam", lam)) if v is not None}
        config = replace(config, **changes)
    return name, config


def print_wrapped(text: str, width: int = 80) -> None:
    """A paragraph wrapped for an 80-column terminal (:func:`~assistlearn._text.hanging`: words whole)."""
    console.print(hanging(text, width, 0), highlight=False, soft_wrap=True)
