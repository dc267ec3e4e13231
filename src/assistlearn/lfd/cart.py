"""The CART policy: environment state -> assistive behavior (paper, Eqs 1-3, Figure 7).

:class:`CARTPolicy` is a scikit-learn classifier over the integer state codes of
:func:`assistlearn.lfd.features.state_features`. It wraps a Gini
``DecisionTreeClassifier`` and adds what the robot and its users need around it:
readable feature names, rules a clinician can read (:meth:`CARTPolicy.explain`), the
tree's ranking of every behavior for a state (the fallback of the personalization
learner, :meth:`CARTPolicy.behavior_ranking`), and files that load without running
code (:meth:`CARTPolicy.save`, skops with an explicit list of trusted types).

Why one-hot is the default encoding: see ``docs/lfd.md``. In short, an ordinal step
code lets one split separate only a *range* of steps, so a behavior that belongs to a
single step in the middle of many "instruct next step" steps (ask sugar, ask milk)
needs two splits to be carved out, and any regularization that prunes weak splits
removes it first -- the paper's failure mode (Table 3). One-hot codes isolate a step
with one split.
"""

from __future__ import annotations

import io
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.tree import DecisionTreeClassifier, export_text
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from .._archives import check_archive_expansion
from .._files import open_private, read_bytes
from .._text import listing
from ..errors import ModelFileError
from ..states import ActivityState, FunctioningState
from .features import FEATURES

if TYPE_CHECKING:
    from ..activities import Activity

ENCODINGS = ("onehot", "ordinal")
"""How state codes are shown to the tree (see ``docs/lfd.md``)."""

# Types that a saved CARTPolicy holds beyond skops' default-trusted scikit-learn and
# NumPy types: the policy itself and the tree's Cython node arrays (skops 0.16 does
# not trust ``Tree`` by default). Loading refuses any file that needs a type outside
# this list, so a crafted file cannot make ``load`` build arbitrary objects.
TRUSTED_TYPES = ("assistlearn.lfd.cart.CARTPolicy", "sklearn.tree._tree.Tree")

# A split test as export_text / plot_tree print it: "<feature> <= 0.50" or "<feature> >  0.50".
_SPLIT = re.compile(r"([\w.-]+(?:=[\w.-]+)?) (<=|>)\s+(-?\d+(?:\.\d+)?)")



class CARTPolicy(ClassifierMixin, BaseEstimator):
    """A CART decision tree from environment states to behavior ids.

    Parameters
    ----------
    encoding : {"onehot", "ordinal"}, default="onehot"
        ``"onehot"``: one binary feature per step, functioning state and activity state
        (``step=ask_sugar``), so one split can isolate one step. ``"ordinal"``: the
        three integer codes as they are (``step``), so a split is a threshold on the
        activity's step order -- the reading of the paper's Figure 7.
    max_depth, min_samples_leaf, ccp_alpha, random_state
        Passed to :class:`sklearn.tree.DecisionTreeClassifier` (``criterion="gini"``,
        Eqs 1-3). ``random_state`` fixes the order in which equally good splits are
        tried, so the same data give the same tree.
    step_names : tuple of str, optional
        The activity's step ids in order. They fix the number of steps (a step that no
        demonstration covers is still a valid input) and name the features. Without
        them the steps are ``"0"``, ``"1"``, ... up to the largest step code seen in
        ``fit``. :meth:`for_activity` fills them in.

    Attributes
    ----------
    estimator_ : DecisionTreeClassifier
        The fitted tree over the encoded features.
    tree_ : sklearn.tree._tree.Tree
        ``estimator_.tree_``, the low-level tree arrays.
    classes_ : ndarray of str
        Behavior ids, sorted (scikit-learn's order); columns of :meth:`predict_proba`.
    feature_names_ : tuple of str
        Readable names of the encoded features, e.g. ``"step=ask_sugar"`` or ``"step"``.
    step_names_ : tuple of str
        The step names used.
    n_features_in_ : int
        Always 3: step, functioning, activity state.
    """

    def __init__(
        self,
        *,
        encoding: str = "onehot",
        max_depth: int | None = None,
        min_samples_leaf: int | float = 1,
        ccp_alpha: float = 0.0,
        random_state: int | None = 0,
        step_names: tuple[str, ...] | None = None,
    ) -> None:
        self.encoding = encoding
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.ccp_alpha = ccp_alpha
        self.random_state = random_state
        self.step_names = step_names

    @classmethod
    def for_activity(cls, activity: Activity, **params) -> CARTPolicy:
        """A policy whose steps are ``activity``'s steps; ``params`` as in the constructor."""
        return cls(step_names=activity.step_ids, **params)

    # -- scikit-learn API ----------------------------------------------------
    def fit(self, X, y) -> CARTPolicy:
        """Fit the tree to state codes ``X`` (n, 3) and behavior ids ``y`` (n,).

        Raises
        ------
        ValueError
            If ``encoding`` is unknown, or ``X`` is not integer codes in range.
        """
        if self.encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {self.encoding!r} (choose from {', '.join(ENCODINGS)})")
        X, y = validate_data(self, X, y, dtype=None, y_numeric=False)
        check_classification_targets(y)
        if self.step_names is not None:
            names = tuple(str(s) for s in self.step_names)
            if not names or len(set(names)) != len(names):
                raise ValueError(f"step_names must be non-empty and unique, got {self.step_names!r}")
        else:
            names = None
        codes = _as_codes(X)
        if names is None:
            # validate_data guarantees at least one sample.
            names = tuple(str(k) for k in range(max(int(codes[:, 0].max()) + 1, 1)))
        self.step_names_ = names
        _check_ranges(codes, len(self.step_names_))
        self.feature_names_ = _feature_names(self.encoding, self.step_names_)
        self.estimator_ = DecisionTreeClassifier(
            criterion="gini",
            max_depth=self.max_depth,
            min_samples_leaf=self.min_samples_leaf,
            ccp_alpha=self.ccp_alpha,
            random_state=self.random_state,
        ).fit(self._encode(codes), y)
        self.classes_ = self.estimator_.classes_
        return self

    @property
    def tree_(self):
        """The fitted ``sklearn.tree._tree.Tree`` (``AttributeError`` before ``fit``)."""
        return self.estimator_.tree_

    def predict_proba(self, X) -> np.ndarray:
        """Fraction of each behavior (columns ``classes_``) in the leaf of each state."""
        check_is_fitted(self)
        return self.estimator_.predict_proba(self._encode(self._validated(X)))

    def predict(self, X) -> np.ndarray:
        """The most probable behavior id per state; ties go to the first in ``classes_``."""
        check_is_fitted(self)
        return self.classes_[self.behavior_ranking(X)[:, 0]]

    def behavior_ranking(self, X) -> np.ndarray:
        """Class indices (into ``classes_``) per state, most probable first.

        Behaviors the state's leaf gives the same probability (often all but the first,
        since leaves tend to be pure) keep ``classes_`` order: the sort is stable, so the
        ranking is deterministic. Column 0 equals :meth:`predict`. Behaviors never
        demonstrated are not in ``classes_`` and so never ranked; a caller that needs
        every behavior of the activity must append them itself.

        Returns
        -------
        ndarray of int64, shape (n, n_classes)
        """
        check_is_fitted(self)
        proba = self.predict_proba(X)
        return np.argsort(-proba, axis=1, kind="stable").astype(np.int64)

    def encoded_features(self, X) -> np.ndarray:
        """The features the tree sees for state codes ``X``, columns ``feature_names_``.

        For reading the tree against a state (``estimator_.decision_path``), not for
        prediction: :meth:`predict` encodes by itself.
        """
        check_is_fitted(self)
        return self._encode(self._validated(X))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.categorical = True
        tags.input_tags.positive_only = True
        return tags

    # -- reading the rules ---------------------------------------------------
    def explain(self, *, max_depth: int = 20) -> str:
        """The tree as indented if-then rules with step, functioning and activity names.

        One-hot splits read ``step is ask_sugar`` / ``step is not ask_sugar``; ordinal
        splits read ``step up to converse`` / ``step after converse`` (activity order,
        listed in a header). Leaves read ``behavior: <id>``.
        """
        check_is_fitted(self)
        text = export_text(
            self.estimator_,
            feature_names=list(self.feature_names_),
            class_names=[str(c) for c in self.classes_],
            max_depth=max_depth,
            decimals=2,
        )
        text = self.readable_splits(text.replace("class: ", "behavior: "))
        if self.encoding == "onehot":
            return text
        header = "".join(
            f"# {name} order: {' < '.join(_category_names(name, self.step_names_))}\n" for name in FEATURES
        )
        return header + text

    def readable_splits(self, text: str) -> str:
        """Rewrite scikit-learn's split tests (``step=ask_sugar <= 0.50``) in words.

        Used by :meth:`explain` and the tree figure. Anything that is not a test on one
        of ``feature_names_`` is left as it is.
        """
        check_is_fitted(self)
        names = set(self.feature_names_)

        def words(match: re.Match) -> str:
            feature, op, threshold = match.group(1), match.group(2), float(match.group(3))
            if feature not in names:
                return match.group(0)
            if self.encoding == "onehot":
                # Binary features split at 0.5: "<=" is the branch where the feature is off.
                name, value = feature.split("=", 1)
                return f"{name} is not {value}" if op == "<=" else f"{name} is {value}"
            last = _category_names(feature, self.step_names_)[int(np.floor(threshold))]
            return f"{feature} up to {last}" if op == "<=" else f"{feature} after {last}"

        return _SPLIT.sub(words, text)

    # -- files ---------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the fitted policy to a skops file (no pickle, 0600: it is learned from
        demonstrations) and return its path."""
        check_is_fitted(self)
        with open_private(path) as out:
            _skops().dump(self, out)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> CARTPolicy:
        """Read a policy written by :meth:`save`.

        Only skops' default-trusted types and :data:`TRUSTED_TYPES` may appear in the
        file; anything else is refused before any object is built.

        Raises
        ------
        ModelFileError
            Naming ``path``, if it cannot be read, is not a skops file, holds untrusted
            types, or does not hold a fitted :class:`CARTPolicy`.
        """
        path = Path(path)
        data = read_bytes(path, error=ModelFileError)
        check_archive_expansion(data, file=path, error=ModelFileError)
        try:
            untrusted = _skops().get_untrusted_types(data=data)
        except Exception as exc:  # noqa: BLE001 -- any failure to parse means "not a skops file"
            raise ModelFileError(f"not a skops model file ({type(exc).__name__}: {exc})", file=path) from None
        refused = sorted(set(untrusted) - set(TRUSTED_TYPES))
        if refused:
            raise ModelFileError(f"refusing to load untrusted types: {', '.join(refused)}", file=path)
        try:
            policy = _skops().loads(data, trusted=list(untrusted))
        except Exception as exc:  # noqa: BLE001 -- a corrupt archive can fail anywhere inside skops
            raise ModelFileError(f"corrupt model file ({type(exc).__name__}: {exc})", file=path) from None
        if not isinstance(policy, cls):
            raise ModelFileError(f"expected a {cls.__name__}, found a {type(policy).__name__}", file=path)
        if not hasattr(policy, "estimator_") or len(policy.feature_names_) != policy.estimator_.n_features_in_:
            raise ModelFileError("the policy in the file is not fitted or is inconsistent", file=path)
        return policy

    def mismatch(self, activity: Activity) -> str | None:
        """Why this fitted tree cannot propose for ``activity`` (learned for other steps, or it
        predicts behaviors the activity lacks); ``None`` if it can."""
        check_is_fitted(self)
        if tuple(self.step_names_) != tuple(activity.step_ids):
            return (f"learned for the steps ({listing(self.step_names_, 4)}); activity {activity.name!r} has the "
                    f"steps ({listing(activity.step_ids, 4)})")
        unknown = [str(c) for c in self.classes_ if str(c) not in activity.behavior_ids]
        if unknown:
            return f"predicts behaviors that activity {activity.name!r} does not have: ({listing(unknown, 4)})"
        return None

    # -- helpers -------------------------------------------------------------
    def _validated(self, X) -> np.ndarray:
        X = validate_data(self, X, reset=False, dtype=None)
        codes = _as_codes(X)
        _check_ranges(codes, len(self.step_names_))
        return codes

    def _encode(self, codes: np.ndarray) -> np.ndarray:
        if self.encoding == "ordinal":
            return codes.astype(np.float64)
        sizes = (len(self.step_names_), len(FunctioningState), len(ActivityState))
        blocks = [np.eye(n, dtype=np.float64)[codes[:, j]] for j, n in enumerate(sizes)]
        return np.hstack(blocks)


def _as_codes(X: np.ndarray) -> np.ndarray:
    """Integer codes from a validated 2-D array; ``ValueError`` for anything else."""
    if X.shape[1] != len(FEATURES):
        raise ValueError(
            f"X has {X.shape[1]} feature(s), expected {len(FEATURES)} state codes ({', '.join(FEATURES)})"
        )
    if X.dtype == object:
        # e.g. a DataFrame with mixed columns: numbers are fine, names are not.
        try:
            X = X.astype(np.float64)
        except (TypeError, ValueError):
            raise ValueError("expected integer state codes, got non-numeric values") from None
    if not np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.complexfloating):
        raise ValueError(f"expected integer state codes, got dtype {X.dtype}")
    codes = X.astype(np.int64)
    if not np.array_equal(codes, X):
        raise ValueError("expected integer state codes (see assistlearn.lfd.state_features), got fractional values")
    return codes


def _check_ranges(codes: np.ndarray, n_steps: int) -> None:
    for j, (name, n) in enumerate(zip(FEATURES, (n_steps, len(FunctioningState), len(ActivityState)))):
        bad = codes[(codes[:, j] < 0) | (codes[:, j] >= n), j]
        if len(bad):
            # scikit-learn's wording for negative input, so callers and checks recognize it.
            prefix = "Negative values in data passed to CARTPolicy: " if bad[0] < 0 else ""
            raise ValueError(f"{prefix}{name} code {bad[0]} is outside 0..{n - 1}")


def _category_names(feature: str, step_names: Sequence[str]) -> tuple[str, ...]:
    if feature == "step":
        return tuple(step_names)
    vocabulary = FunctioningState if feature == "functioning" else ActivityState
    return vocabulary.names()


def _feature_names(encoding: str, step_names: Sequence[str]) -> tuple[str, ...]:
    if encoding == "ordinal":
        return FEATURES
    return tuple(f"{name}={value}" for name in FEATURES for value in _category_names(name, step_names))


_ARRAY_ADAPTERS = tuple(f"sklearn.externals.array_api_compat.{lib}" for lib in ("torch", "cupy", "dask"))


def _skops():
    # skops.io enumerates scikit-learn's types on import (2.4 s, most of a command's start-up,
    # with torch installed); only saving and loading a tree need it. The enumeration walks every
    # package of scikit-learn, its adapters to array libraries too, and torch's adapter imports
    # torch (1.3 s of the 2.4): the adapters hold no estimator (the walk skips externals), so
    # while skops.io is imported those not yet imported are marked missing, then unmarked.
    if "skops.io" not in sys.modules:
        skipped = [name for name in _ARRAY_ADAPTERS if name not in sys.modules]
        sys.modules.update(dict.fromkeys(skipped))
        try:
            import skops.io
        finally:
            for name in skipped:
                if sys.modules.get(name, ...) is None:
                    del sys.modules[name]
    import skops.io

    return skops.io
