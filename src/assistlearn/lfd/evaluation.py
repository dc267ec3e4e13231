"""Evaluating a CART policy: stratified k-fold CV and per-behavior rates (paper, Eqs 13-15, Table 3).

The rates are one-vs-rest counts from the pooled out-of-fold confusion matrix ``C``
(rows: demonstrated behavior, columns: predicted behavior), for each behavior ``b``:

* ``TP = C[b, b]`` -- demonstrations of ``b`` predicted as ``b``;
* ``FN = sum(C[b, :]) - TP`` -- demonstrations of ``b`` predicted as something else;
* ``FP = sum(C[:, b]) - TP`` -- demonstrations of another behavior predicted as ``b``;
* ``TN = N - TP - FN - FP`` -- the rest (``fpr_reading="one-vs-rest"``, the default).

``TPR = TP / (TP + FN)`` (Eq 13), ``FNR = 1 - TPR`` (Eq 14), ``FPR = FP / (FP + TN)`` (Eq 15).

The paper words TN as "all the other correctly predicted behaviors", i.e.
``trace(C) - TP``. That differs from one-vs-rest only when some *other* behavior is
mistaken for a *third* behavior (such a demonstration is then neither FP nor TN for
``b``). Every error in the paper's Table 3 involves "instruct next step", so both
readings give the paper's numbers there; ``fpr_reading="paper"`` computes the other
reading where a researcher wants it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.base import clone
from sklearn.metrics import confusion_matrix
from sklearn.model_selection import StratifiedKFold

from ..activities import Activity
from .features import all_states, ground_truth

FPR_READINGS = ("one-vs-rest", "paper")

PAPER_CV_ACCURACY = 0.93
"""The paper's 10-fold CV accuracy on its 233 usable demonstrations."""

PAPER_TABLE_3: dict[str, dict[str, float]] = {
    "invite": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
    "instruct_next_step": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.128},
    "ask_sugar": {"tpr": 0.417, "fnr": 0.583, "fpr": 0.0},
    "ask_milk": {"tpr": 0.0, "fnr": 1.0, "fpr": 0.0},
    "social_conversation": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
    "motivate": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
    "reengage": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
    "remind": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
    "correct": {"tpr": 1.0, "fnr": 0.0, "fpr": 0.0},
}
"""The paper's Table 3, keyed by the tea-making activity's behavior ids."""


@dataclass(frozen=True)
class BehaviorRates:
    """One behavior's one-vs-rest counts and rates (NaN where a denominator is 0)."""

    tp: int
    fn: int
    fp: int
    tn: int
    tpr: float
    fnr: float
    fpr: float

    @property
    def support(self) -> int:
        """Demonstrations of this behavior: ``TP + FN``."""
        return self.tp + self.fn


def behavior_rates(
    confusion: np.ndarray, labels: Sequence[str], *, fpr_reading: str = "one-vs-rest"
) -> dict[str, BehaviorRates]:
    """Per-behavior TP/FN/FP/TN and TPR/FNR/FPR from a confusion matrix (see the module docstring).

    Parameters
    ----------
    confusion
        Square counts, rows true behavior, columns predicted, in ``labels`` order.
    labels
        Behavior ids of the rows and columns.
    fpr_reading : {"one-vs-rest", "paper"}
        Which true negatives Eq 15 divides by.
    """
    if fpr_reading not in FPR_READINGS:
        raise ValueError(f"unknown fpr_reading {fpr_reading!r} (choose from {', '.join(FPR_READINGS)})")
    c = np.asarray(confusion, dtype=np.int64)
    if c.ndim != 2 or c.shape[0] != c.shape[1] or c.shape[0] != len(labels):
        raise ValueError(f"confusion matrix of shape {c.shape} does not match {len(labels)} labels")
    n, correct = int(c.sum()), int(np.trace(c))
    rates = {}
    for i, label in enumerate(labels):
        tp = int(c[i, i])
        fn = int(c[i, :].sum()) - tp
        fp = int(c[:, i].sum()) - tp
        tn = n - tp - fn - fp if fpr_reading == "one-vs-rest" else correct - tp
        tpr = _ratio(tp, tp + fn)
        rates[str(label)] = BehaviorRates(tp, fn, fp, tn, tpr, 1.0 - tpr, _ratio(fp, fp + tn))
    return rates


@dataclass(frozen=True)
class CVReport:
    """Out-of-fold predictions of a k-fold cross-validation and what follows from them.

    Every demonstration is predicted once, by the tree fitted without its fold; the
    accuracy and the confusion matrix pool those predictions (``fold_accuracy`` keeps
    the per-fold numbers).
    """

    labels: tuple[str, ...]
    """Behavior ids: rows and columns of ``confusion``."""
    y_true: np.ndarray
    y_pred: np.ndarray
    fold_accuracy: tuple[float, ...]
    n_splits: int
    seed: int
    fpr_reading: str = "one-vs-rest"
    notes: tuple[str, ...] = ()
    """What the reader should know, e.g. behaviors with fewer demonstrations than folds."""

    @property
    def accuracy(self) -> float:
        """Fraction of demonstrations whose behavior the held-out tree predicted."""
        return float(np.mean(self.y_true == self.y_pred)) if len(self.y_true) else math.nan

    @property
    def confusion(self) -> np.ndarray:
        """Counts, rows demonstrated behavior, columns predicted behavior, in ``labels`` order."""
        with warnings.catch_warnings():
            # scikit-learn warns of any 1 x 1 matrix, even when it is told every label: an activity of one behavior
            warnings.filterwarnings("ignore", "A single label was found", UserWarning)
            return confusion_matrix(self.y_true, self.y_pred, labels=list(self.labels))

    @property
    def per_behavior(self) -> dict[str, BehaviorRates]:
        return behavior_rates(self.confusion, self.labels, fpr_reading=self.fpr_reading)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record (NaN rates become ``None``)."""
        return {
            "accuracy": _json_float(self.accuracy),
            "n_samples": int(len(self.y_true)),
            "n_splits": self.n_splits,
            "seed": self.seed,
            "fold_accuracy": [_json_float(a) for a in self.fold_accuracy],
            "fpr_reading": self.fpr_reading,
            "per_behavior": {
                b: {
                    "tpr": _json_float(r.tpr),
                    "fnr": _json_float(r.fnr),
                    "fpr": _json_float(r.fpr),
                    "support": r.support,
                    "tp": r.tp,
                    "fn": r.fn,
                    "fp": r.fp,
                    "tn": r.tn,
                }
                for b, r in self.per_behavior.items()
            },
            "confusion": {
                "labels": list(self.labels),
                "rows": "demonstrated behavior",
                "columns": "predicted behavior",
                "matrix": self.confusion.tolist(),
            },
            "notes": list(self.notes),
        }


def cross_validate_policy(
    policy,
    X,
    y,
    *,
    n_splits: int = 10,
    seed: int = 0,
    classes: Sequence[str] | None = None,
    fpr_reading: str = "one-vs-rest",
) -> CVReport:
    """Stratified k-fold cross-validation of an (unfitted) policy, as in the paper.

    Parameters
    ----------
    policy
        A scikit-learn classifier, usually a :class:`~assistlearn.lfd.CARTPolicy`; it is
        cloned for every fold and not modified.
    X, y
        State codes and behavior ids from :func:`~assistlearn.lfd.state_features`.
    n_splits
        Folds (the paper: 10).
    seed
        Seeds the shuffle of ``StratifiedKFold``: same seed, same folds.
    classes
        Behavior order of the confusion matrix and rates, e.g. ``activity.behavior_ids``
        (a behavior never demonstrated then shows with support 0). Default: sorted ids in ``y``.
    fpr_reading
        See :func:`behavior_rates`.

    Notes
    -----
    A behavior with fewer demonstrations than ``n_splits`` cannot appear in every test
    fold; scikit-learn warns and stratifies as well as it can. The CV still runs, the
    warning is silenced and each such behavior is named in ``CVReport.notes``. A behavior
    with a single demonstration is unseen by the tree that must predict it, so that
    demonstration always counts as a false negative.

    Raises
    ------
    ValueError
        If ``n_splits`` is not in ``2..len(y)``, the lengths differ, or ``y`` holds a
        behavior outside ``classes``.
    """
    if fpr_reading not in FPR_READINGS:
        raise ValueError(f"unknown fpr_reading {fpr_reading!r} (choose from {', '.join(FPR_READINGS)})")
    X = np.asarray(X)
    y = np.asarray(y)
    if y.ndim != 1 or len(X) != len(y):
        raise ValueError(f"X has {len(X)} rows but y has shape {y.shape}")
    if isinstance(n_splits, bool) or not isinstance(n_splits, (int, np.integer)) or not 2 <= n_splits <= len(y):
        raise ValueError(f"n_splits must be an integer in 2..{len(y)} (the number of samples), got {n_splits!r}")
    present, counts = np.unique(y, return_counts=True)
    if classes is None:
        labels = tuple(str(c) for c in present)
    else:
        labels = tuple(str(c) for c in classes)
        unknown = sorted(set(map(str, present)) - set(labels))
        if unknown:
            raise ValueError(f"y holds behaviors not in classes: {', '.join(unknown)}")
    notes = [
        f"behavior {str(b)!r} has {k} demonstration{'s' if k != 1 else ''}, fewer than the {n_splits} folds: "
        + ("it is never in the training data when it is tested" if k == 1 else "some test folds lack it")
        for b, k in zip(present, counts)
        if k < n_splits
    ]
    y_pred = np.empty_like(y)
    folds = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=seed)
    fold_accuracy = []
    with warnings.catch_warnings():
        # Reported in `notes` instead: the warning would otherwise repeat for every run.
        warnings.filterwarnings("ignore", message="The least populated class", category=UserWarning)
        splits = list(folds.split(X, y))
    for train, test in splits:
        fitted = clone(policy).fit(X[train], y[train])
        y_pred[test] = fitted.predict(X[test])
        fold_accuracy.append(float(np.mean(y_pred[test] == y[test])))
    return CVReport(
        labels=labels,
        y_true=y,
        y_pred=y_pred,
        fold_accuracy=tuple(fold_accuracy),
        n_splits=int(n_splits),
        seed=seed,
        fpr_reading=fpr_reading,
        notes=tuple(notes),
    )


def generalization_accuracy(policy, activity: Activity) -> float:
    """Fraction of all of ``activity``'s states where the fitted policy picks the ground truth.

    A diagnostic for reports: demonstrations cover only some states (e.g. a focused
    user who just completed a step), and this says how well the tree's rules carry over
    to the others. It reads the activity's ``appropriate`` table only to score.
    """
    X = all_states(activity)
    return float(np.mean(policy.predict(X) == ground_truth(activity, X)))


def _ratio(num: int, den: int) -> float:
    return num / den if den else math.nan


def _json_float(x: float) -> float | None:
    return None if math.isnan(x) else float(x)
