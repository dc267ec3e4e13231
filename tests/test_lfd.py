"""Tests of assistlearn.lfd: features, the CART policy, cross-validation, figures."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.linear_model import LogisticRegression
from sklearn.utils.estimator_checks import check_estimator

import skops.io as sio
from assistlearn.demonstrations import Demonstration
from assistlearn.errors import DemonstrationError, ModelFileError
from assistlearn.lfd import (
    PAPER_TABLE_3,
    CARTPolicy,
    all_states,
    behavior_rates,
    cross_validate_policy,
    generalization_accuracy,
    ground_truth,
    plot_per_behavior_rates,
    plot_tree_figure,
    state_features,
)
from assistlearn.states import ActivityState, FunctioningState


def synthetic_study(activity, n_demonstrators: int = 15, seed: int = 0):
    """Every demonstrator shows every demonstrated behavior of the activity file once, in a
    scenario drawn from the entry's allowed steps, functioning and activity states."""
    rng = np.random.default_rng(seed)
    X, y = [], []
    for _ in range(n_demonstrators):
        for entry in activity.demonstrations:
            sc = entry.scenario
            step = sc.steps[rng.integers(len(sc.steps))]
            fnc = sc.functioning[rng.integers(len(sc.functioning))]
            ac = sc.activity[rng.integers(len(sc.activity))]
            X.append((activity.step_index(step), fnc.index, ac.index))
            y.append(entry.behavior)
    return np.array(X, dtype=np.int64), np.array(y)


@pytest.fixture(scope="module")
def training(tea):
    return synthetic_study(tea)


@pytest.fixture(scope="module")
def fitted(tea, training):
    return CARTPolicy.for_activity(tea).fit(*training)


def _demo(i: int, step: str, behavior: str, usable: bool = True) -> Demonstration:
    return Demonstration(
        id=f"d{i}",
        demonstrator="c1",
        activity="tea-making",
        number=1,
        behavior=behavior,
        step=step,
        functioning=FunctioningState.FOCUSED,
        activity_state=ActivityState.COMPLETED,
        utterances=(),
        joints=np.zeros((2, 6)),
        usable=usable,
    )


# -- features ------------------------------------------------------------------
def test_state_features_keeps_usable_demonstrations(tea):
    demos = [_demo(0, "ask_sugar", "ask_sugar"), _demo(1, "stir", "instruct_next_step", usable=False)]
    X, y = state_features(tea, demos)
    assert X.tolist() == [[tea.step_index("ask_sugar"), 0, 0]] and y.tolist() == ["ask_sugar"]
    X_all, _ = state_features(tea, demos, usable_only=False)
    assert X_all.shape == (2, 3) and X_all.dtype == np.int64


def test_state_features_names_a_bad_record(tea):
    with pytest.raises(DemonstrationError, match="d7.*scenario.step"):
        state_features(tea, [_demo(7, "boil_eggs", "invite")])


def test_all_states_follow_encode(tea):
    X = all_states(tea)
    assert X.shape == (tea.n_states, 3) == (300, 3)
    for s in (0, 1, 37, 299):
        k, f, a = tea.decode(s)
        assert X[s].tolist() == [k, f.index, a.index]


# -- the policy ------------------------------------------------------------------
def test_fit_predict_and_fitted_attributes(tea, training, fitted):
    X, y = training
    assert fitted.fit(X, y) is fitted
    assert set(fitted.classes_) == set(y) and fitted.n_features_in_ == 3
    assert "step=ask_sugar" in fitted.feature_names_ and "functioning=distracted" in fitted.feature_names_
    assert fitted.tree_.node_count == fitted.estimator_.tree_.node_count
    assert np.mean(fitted.predict(X) == y) > 0.95
    proba = fitted.predict_proba(all_states(tea))
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    ordinal = CARTPolicy.for_activity(tea, encoding="ordinal").fit(X, y)
    assert ordinal.feature_names_ == ("step", "functioning", "activity")


def test_unfitted_and_bad_input(tea, training, fitted):
    with pytest.raises(NotFittedError):
        CARTPolicy().predict([[0, 0, 0]])
    with pytest.raises(ValueError, match="encoding"):
        CARTPolicy(encoding="binary").fit(*training)
    with pytest.raises(ValueError, match="fractional"):
        fitted.predict([[0.5, 0, 0]])
    with pytest.raises(ValueError, match="step code 12 is outside 0..11"):
        fitted.predict([[12, 0, 0]])
    with pytest.raises(ValueError, match="functioning code 5"):
        fitted.predict([[0, 5, 0]])
    with pytest.raises(ValueError, match="Negative values"):
        fitted.predict([[0, 0, -1]])
    with pytest.raises(ValueError, match="2 feature"):
        fitted.predict([[0, 0]])


def test_scikit_learn_contract_on_state_codes(tea, training):
    """The parts of check_estimator that its own data cannot reach (see below), on state codes."""
    X, y = training
    policy = CARTPolicy.for_activity(tea, max_depth=5)
    params = policy.get_params()
    a = policy.fit(X, y).predict(all_states(tea))
    assert policy.get_params() == params  # fit does not touch parameters
    assert np.array_equal(a, clone(policy).fit(X, y).predict(all_states(tea)))  # idempotent, deterministic
    ro = X.copy()
    ro.setflags(write=False)
    b = clone(policy).fit(ro.tolist(), list(y)).predict(ro.astype(np.float32))  # lists, read-only, floats
    assert np.array_equal(b, policy.predict(X))
    ints = clone(policy).fit(X, np.unique(y, return_inverse=True)[1])  # integer class labels work too
    assert ints.classes_.tolist() == list(range(len(set(y))))
    # Without step names the steps are numbered up to the largest code seen.
    bare = CARTPolicy().fit(X[X[:, 0] < 5], y[X[:, 0] < 5])
    assert bare.step_names_ == ("0", "1", "2", "3", "4")


def test_behavior_ranking_starts_with_predict(tea, fitted):
    X = all_states(tea)
    ranking = fitted.behavior_ranking(X)
    assert ranking.shape == (len(X), len(fitted.classes_))
    assert np.array_equal(fitted.classes_[ranking[:, 0]], fitted.predict(X))
    assert all(sorted(row) == list(range(len(fitted.classes_))) for row in ranking)
    proba = fitted.predict_proba(X)
    ranked = np.take_along_axis(proba, ranking, axis=1)
    assert np.all(np.diff(ranked, axis=1) <= 0)  # descending
    # Ties keep class order: within equal probabilities the indices increase.
    ties = (np.diff(ranked, axis=1) == 0) & (np.diff(ranking, axis=1) < 0)
    assert not ties.any()


def test_explain_reads_like_rules(tea, training, fitted):
    text = fitted.explain()
    assert "step is ask_sugar" in text and "behavior: ask_sugar" in text
    assert "<=" not in text
    ordinal = CARTPolicy.for_activity(tea, encoding="ordinal").fit(*training).explain()
    assert "# step order: invite < faucet_on" in ordinal and "step up to " in ordinal


# -- files -------------------------------------------------------------------------
def test_save_load_round_trip(tmp_path, tea, fitted):
    path = fitted.save(tmp_path / "cart.skops")
    loaded = CARTPolicy.load(path)
    X = all_states(tea)
    assert np.array_equal(loaded.predict(X), fitted.predict(X))
    assert np.array_equal(loaded.predict_proba(X), fitted.predict_proba(X))
    assert loaded.get_params() == fitted.get_params() and loaded.explain() == fitted.explain()


def test_loading_a_tree_imports_no_array_library(tmp_path, fitted):
    """skops lists scikit-learn's types on import, skipping the adapters to array libraries: a
    command that loads a tree does not import torch (1.3 s of its start-up)."""
    path = fitted.save(tmp_path / "cart.skops")
    code = ("import sys; from assistlearn.lfd import CARTPolicy; CARTPolicy.load(sys.argv[1]); "
            "print('torch' in sys.modules, 'sklearn.externals.array_api_compat.torch' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120)
    assert done.stdout.split() == ["False", "False"], done.stderr


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    seed=st.integers(0, 2**16),
    encoding=st.sampled_from(["onehot", "ordinal"]),
    max_depth=st.none() | st.integers(1, 6),
    states=st.lists(st.integers(0, 299), min_size=1, max_size=40),
)
def test_save_load_identical_predictions(tmp_path_factory, tea, seed, encoding, max_depth, states):
    X, y = synthetic_study(tea, n_demonstrators=3, seed=seed)
    policy = CARTPolicy.for_activity(tea, encoding=encoding, max_depth=max_depth).fit(X, y)
    path = policy.save(tmp_path_factory.mktemp("cart") / "p.skops")
    loaded = CARTPolicy.load(path)
    Xs = all_states(tea)[states]
    assert np.array_equal(loaded.predict(Xs), policy.predict(Xs))
    assert np.array_equal(loaded.behavior_ranking(Xs), policy.behavior_ranking(Xs))


def test_corrupt_or_wrong_files_raise_model_file_error(tmp_path, training, fitted):
    good = fitted.save(tmp_path / "good.skops").read_bytes()
    cases = {
        "missing.skops": None,
        "text.skops": b"not a model",
        "truncated.skops": good[: len(good) // 2],
        "empty.skops": b"",
    }
    for name, data in cases.items():
        if data is not None:
            (tmp_path / name).write_bytes(data)
        with pytest.raises(ModelFileError, match=name):
            CARTPolicy.load(tmp_path / name)
    other = tmp_path / "logreg.skops"
    sio.dump(LogisticRegression().fit([[0.0], [1.0]], [0, 1]), other)
    with pytest.raises(ModelFileError, match="logreg.skops.*expected a CARTPolicy"):
        CARTPolicy.load(other)


class _Payload:
    """A type outside the loader's allowlist."""

    def __init__(self) -> None:
        self.command = "rm -rf /"


def test_untrusted_types_are_refused(tmp_path):
    path = tmp_path / "evil.skops"
    sio.dump({"payload": _Payload()}, path)
    with pytest.raises(ModelFileError, match="evil.skops.*untrusted"):
        CARTPolicy.load(path)


# -- cross-validation -------------------------------------------------------------------
def test_cv_report_fields_and_rates(tea, training):
    report = cross_validate_policy(CARTPolicy.for_activity(tea), *training, classes=tea.behavior_ids)
    record = json.loads(json.dumps(report.to_dict()))
    assert set(record) >= {"accuracy", "per_behavior", "confusion", "n_splits"}
    assert record["n_splits"] == 10 and len(report.fold_accuracy) == 10
    assert list(record["per_behavior"]) == list(tea.behavior_ids)
    assert record["confusion"]["labels"] == list(tea.behavior_ids)
    matrix = np.array(record["confusion"]["matrix"])
    assert matrix.sum() == len(training[1]) and np.trace(matrix) / matrix.sum() == pytest.approx(record["accuracy"])
    for b, r in record["per_behavior"].items():
        assert 0 <= r["tpr"] <= 1 and 0 <= r["fnr"] <= 1 and 0 <= r["fpr"] <= 1
        assert r["tpr"] + r["fnr"] == pytest.approx(1.0)
        assert r["support"] == int((training[1] == b).sum())
    # Same seed, same folds, same record.
    again = cross_validate_policy(CARTPolicy.for_activity(tea), *training, classes=tea.behavior_ids)
    assert again.to_dict() == report.to_dict()


def test_rates_known_answer_and_paper_reading():
    # Rows true, columns predicted. The c->a error does not involve b: one-vs-rest counts it
    # as a true negative for b, the paper's wording ("other correctly predicted") does not.
    c = np.array([[3, 1, 0], [0, 2, 0], [1, 1, 2]])
    ovr = behavior_rates(c, ["a", "b", "c"])
    assert (ovr["a"].tp, ovr["a"].fn, ovr["a"].fp, ovr["a"].tn) == (3, 1, 1, 5)
    assert ovr["b"].tpr == 1.0 and ovr["b"].fpr == pytest.approx(2 / 8)
    paper = behavior_rates(c, ["a", "b", "c"], fpr_reading="paper")
    assert paper["b"].tn == 5 and paper["b"].fpr == pytest.approx(2 / 7)  # c->a is not a TN here


def test_cv_with_rare_behaviors_is_graceful(tea):
    X, y = synthetic_study(tea, n_demonstrators=3)
    X, y = np.vstack([X, [[5, 0, 0]]]), np.append(y, "lonely")  # one demonstration only
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the least-populated-class warning is reported, not raised
        report = cross_validate_policy(CARTPolicy.for_activity(tea), X, y)
    assert any("'lonely' has 1 demonstration" in n for n in report.notes)
    assert any("'ask_sugar' has 3 demonstrations" in n for n in report.notes)
    assert report.per_behavior["lonely"].tpr == 0.0
    with pytest.raises(ValueError, match="n_splits"):
        cross_validate_policy(CARTPolicy(), X[:5], y[:5])
    with pytest.raises(ValueError, match="not in classes"):
        cross_validate_policy(CARTPolicy(), X, y, classes=tea.behavior_ids)


def test_cv_of_an_activity_with_one_behavior_warns_of_nothing(tea):
    # scikit-learn warns of a 1 x 1 confusion matrix even when it is given every label: that is no news.
    X, _ = synthetic_study(tea, n_demonstrators=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report = cross_validate_policy(CARTPolicy.for_activity(tea), X, np.full(len(X), "prompt"), n_splits=3)
        assert report.accuracy == 1.0 and report.confusion.tolist() == [[len(X)]]
        assert report.per_behavior["prompt"].tpr == 1.0


def test_generalization_accuracy_is_a_fraction(tea, fitted):
    g = generalization_accuracy(fitted, tea)
    assert 0.0 <= g <= 1.0
    # Focused users who just completed a step are what the demonstrations cover.
    X = all_states(tea)
    covered = (X[:, 1] == 0) & (X[:, 2] == 0) & (X[:, 0] > 0)
    assert np.array_equal(fitted.predict(X[covered]), ground_truth(tea, X[covered]))


# -- the encoding choice (docs/lfd.md) ---------------------------------------------------
def _sugar_milk(report):
    return report.per_behavior["ask_sugar"].tpr, report.per_behavior["ask_milk"].tpr


def test_default_encoding_reaches_90_percent(tea, training):
    assert CARTPolicy().encoding == "onehot"
    report = cross_validate_policy(CARTPolicy.for_activity(tea), *training)
    assert report.accuracy >= 0.90
    assert _sugar_milk(report) == (1.0, 1.0)


def test_ordinal_steps_lose_ask_sugar_and_milk_under_a_depth_limit(tea, training):
    # The paper's failure (Table 3): an ordinal step code can only split off ranges of
    # steps, so a one-step behavior among "instruct" steps needs two splits, and a depth
    # limit takes them away. One-hot isolates the step in one split.
    limited = {"max_depth": 5}
    onehot = cross_validate_policy(CARTPolicy.for_activity(tea, encoding="onehot", **limited), *training)
    ordinal = cross_validate_policy(CARTPolicy.for_activity(tea, encoding="ordinal", **limited), *training)
    assert _sugar_milk(onehot) == (1.0, 1.0) and onehot.accuracy >= 0.95
    assert min(_sugar_milk(ordinal)) < 0.8 and ordinal.accuracy < onehot.accuracy - 0.05
    # What each tree does for the "ask sugar" state: ordinal bounds the step from both sides.
    X, y = training
    state = np.array([[tea.step_index("ask_sugar"), 0, 0]])
    for encoding, expected in (("onehot", {"step=ask_sugar"}), ("ordinal", {"step <=", "step >"})):
        policy = CARTPolicy.for_activity(tea, encoding=encoding).fit(X, y)
        tree = policy.tree_
        features = policy.encoded_features(state)
        nodes = policy.estimator_.decision_path(features).indices[:-1]
        tests = set()
        for node in nodes:
            name = policy.feature_names_[tree.feature[node]]
            went_left = features[0, tree.feature[node]] <= tree.threshold[node]
            if encoding == "onehot":
                tests.add(name if not went_left else f"not {name}")
            else:
                tests.add(f"{name} {'<=' if went_left else '>'}")
        assert expected <= tests
        assert policy.predict(state)[0] == "ask_sugar"


# -- figures ---------------------------------------------------------------------------
def _is_png(path) -> bool:
    data = path.read_bytes()
    return len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_are_written(tmp_path, tea, training, fitted):
    tree_png = plot_tree_figure(fitted, tmp_path / "fig" / "tree.png", class_names={b.id: b.name for b in tea.behaviors})
    assert _is_png(tree_png)
    report = cross_validate_policy(CARTPolicy.for_activity(tea), *training, classes=tea.behavior_ids)
    assert _is_png(plot_per_behavior_rates(report, tmp_path / "rates.png", paper=PAPER_TABLE_3))
    assert _is_png(plot_per_behavior_rates(report.to_dict(), tmp_path / "rates-record.png"))


# -- scikit-learn's estimator checks -------------------------------------------------------
# check_estimator feeds its own data. The `categorical` tag makes that data non-negative
# integer codes, but with 1, 2, 4, 5 or 10 columns; CARTPolicy takes exactly the three
# state codes (step, functioning, activity), so these checks stop at that first
# validation. test_scikit_learn_contract_on_state_codes covers what they would check.
_WRONG_WIDTH = "the check's X does not have the 3 state-code columns CARTPolicy requires"
EXPECTED_FAILED_CHECKS = {
    name: _WRONG_WIDTH
    for name in (
        "check_estimators_overwrite_params",
        "check_estimators_fit_returns_self",
        "check_readonly_memmap_input",
        "check_n_features_in_after_fitting",
        "check_positive_only_tag_during_fit",
        "check_estimators_dtypes",
        "check_dtype_object",
        "check_classifier_data_not_an_array",
        "check_classifiers_classes",
        "check_classifiers_train",
        "check_fit2d_1sample",
        "check_fit_idempotent",
        "check_fit_check_is_fitted",
        "check_n_features_in",
    )
}


def test_scikit_learn_estimator_checks():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = check_estimator(CARTPolicy(), expected_failed_checks=EXPECTED_FAILED_CHECKS, on_fail=None)
    unexpected = [r["check_name"] for r in results if r["status"] == "failed" and r["expected_to_fail"] is False]
    assert not unexpected, unexpected
    passed = {r["check_name"] for r in results if r["status"] == "passed"}
    # The checks that do apply, among them: unfitted errors, params, cloning, pickling-free
    # parts of the API, 1-feature and NaN/inf rejection, tags.
    assert {"check_estimators_unfitted", "check_fit2d_1feature", "check_estimators_nan_inf", "check_get_params_invariance"} <= passed
    assert len(passed) >= 35
