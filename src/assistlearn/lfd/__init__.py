"""Learning from demonstration: the CART policy from states to behaviors, its
cross-validation with per-behavior rates (Eqs 13-15, Table 3) and its figures (Figure 7).

Typical use::

    from assistlearn.lfd import CARTPolicy, cross_validate_policy, state_features

    X, y = state_features(activity, demonstrations)
    report = cross_validate_policy(CARTPolicy.for_activity(activity), X, y,
                                   classes=activity.behavior_ids)
    policy = CARTPolicy.for_activity(activity).fit(X, y)
    print(policy.explain())

The figure functions import matplotlib, so they load on first use.
"""

from __future__ import annotations

from typing import Any

from .cart import ENCODINGS, TRUSTED_TYPES, CARTPolicy
from .evaluation import (
    PAPER_CV_ACCURACY,
    PAPER_TABLE_3,
    BehaviorRates,
    CVReport,
    behavior_rates,
    cross_validate_policy,
    generalization_accuracy,
)
from .features import FEATURES, all_states, ground_truth, state_features

_FIGURES = ("plot_tree_figure", "plot_per_behavior_rates")

__all__ = [
    "ENCODINGS",
    "FEATURES",
    "PAPER_CV_ACCURACY",
    "PAPER_TABLE_3",
    "TRUSTED_TYPES",
    "BehaviorRates",
    "CARTPolicy",
    "CVReport",
    "all_states",
    "behavior_rates",
    "cross_validate_policy",
    "generalization_accuracy",
    "ground_truth",
    "state_features",
    *_FIGURES,
]


def __getattr__(name: str) -> Any:
    # Keep `import assistlearn.lfd` free of matplotlib for the agents and the CLI.
    if name in _FIGURES:
        from . import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
