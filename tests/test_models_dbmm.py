"""DBMMClassifier, HMMClassifier, base classifiers and presets on small synthetic data."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.naive_bayes import GaussianNB

from placelab.models import (
    MODEL_NAMES,
    CalibratedSVC,
    DBMMClassifier,
    HMMClassifier,
    ModelError,
    SubsetClassifier,
    dynamic_posterior,
    entropy_weights,
    make_model,
    mean_entropy,
)


def markov_runs(
    n_runs: int = 3, length: int = 120, k: int = 3, stay: float = 0.95, noise: float = 1.5, seed=0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Class sequences from a sticky Markov chain; features = class mean + Gaussian noise.

    Six features: columns 0-2 carry the class (one-hot means) for the first base classifier,
    columns 3-5 a second, independent noisy copy for the second one.
    """
    rng = np.random.default_rng(seed)
    ys, runs = [], []
    for r in range(n_runs):
        c = rng.integers(k)
        for _ in range(length):
            if rng.random() > stay:
                c = rng.integers(k)
            ys.append(c)
            runs.append(r)
    y = np.array(ys)
    means = np.eye(k) * 2.0
    X = np.hstack([means[y] + rng.normal(0, noise, (y.size, k)) for _ in range(2)])
    return X, y, np.array(runs)


def two_lr(**kw) -> DBMMClassifier:
    return DBMMClassifier(
        [("lr_a", LogisticRegression(), [0, 1, 2]), ("lr_b", GaussianNB(), [3, 4, 5])], **kw
    )


def test_fit_outputs_shapes_and_consistency() -> None:
    X, y, runs = markov_runs()
    model = two_lr(cv=3).fit(X, y, runs)
    np.testing.assert_array_equal(model.classes_, [0, 1, 2])
    base = model.base_proba(X)
    assert set(base) == {"lr_a", "lr_b"}
    for p in base.values():
        assert p.shape == (X.shape[0], 3)
    mix = model.mixture_proba(X)
    np.testing.assert_allclose(
        mix, model.weights_[0] * base["lr_a"] + model.weights_[1] * base["lr_b"]
    )
    post = model.predict_proba(X, runs)
    expected = dynamic_posterior(mix, runs, time_slice=1, alpha=0.1)
    np.testing.assert_allclose(post, expected, rtol=1e-12)
    np.testing.assert_array_equal(model.predict(X, runs), model.classes_[post.argmax(axis=1)])
    np.testing.assert_allclose(model.weights_, entropy_weights(model.entropies_))


def test_entropies_come_from_grouped_out_of_fold_probabilities() -> None:
    X, y, runs = markov_runs(n_runs=3)
    model = two_lr(cv=5).fit(X, y, runs)
    # 3 runs -> GroupKFold(3): recompute by hand
    oof = np.zeros((X.shape[0], 3))
    for tr, te in GroupKFold(3).split(X, y, runs):
        oof[te] = LogisticRegression().fit(X[tr][:, :3], y[tr]).predict_proba(X[te][:, :3])
    assert model.entropies_[0] == pytest.approx(mean_entropy(oof), rel=1e-12)


def test_missing_class_in_a_fold_keeps_columns_aligned() -> None:
    X, y, runs = markov_runs(n_runs=2, length=60)
    # class 2 only in run 1: with 2 runs (2-fold grouped) the fold trained on run 0 lacks it
    y = y.copy()
    y[y == 2] = 0
    y[(runs == 1) & (np.arange(y.size) % 10 == 0)] = 2
    model = two_lr().fit(X, y, runs)
    assert np.all(np.isfinite(model.entropies_))
    assert model.predict_proba(X, runs).shape == (X.shape[0], 3)


def test_single_run_uses_stratified_folds_and_validation_set() -> None:
    X, y, _ = markov_runs(n_runs=1, length=200)
    a = two_lr(cv=3, random_state=0).fit(X, y)
    b = two_lr(cv=3, random_state=0).fit(X, y)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    Xv, _, _ = markov_runs(n_runs=1, length=100, seed=5)
    v = two_lr().fit(X, y, X_val=Xv)
    expected = [mean_entropy(p) for p in v.base_proba(Xv).values()]
    np.testing.assert_allclose(v.entropies_, expected)


def test_weighting_modes() -> None:
    X, y, runs = markov_runs()
    np.testing.assert_allclose(two_lr(weighting="uniform").fit(X, y, runs).weights_, [0.5, 0.5])
    fixed = two_lr(weighting="fixed", weights=[3, 1]).fit(X, y, runs)
    np.testing.assert_allclose(fixed.weights_, [0.75, 0.25])
    assert fixed.entropies_ is None
    with pytest.raises(ModelError, match="weights"):
        two_lr(weighting="fixed").fit(X, y, runs)
    with pytest.raises(ModelError, match="weighting"):
        two_lr(weighting="max").fit(X, y, runs)


def test_empirical_prior_is_the_training_frequency() -> None:
    X, y, runs = markov_runs()
    model = two_lr(prior="empirical", time_slice=0).fit(X, y, runs)
    freq = np.bincount(y) / y.size
    np.testing.assert_allclose(model.prior_, freq)
    mix = model.mixture_proba(X)
    expected = mix * freq / (mix * freq).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(model.predict_proba(X, runs), expected, rtol=1e-10)


def test_estimators_are_cloned_not_mutated() -> None:
    X, y, runs = markov_runs()
    lr = LogisticRegression()
    model = DBMMClassifier([("lr", lr, [0, 1, 2]), ("nb", GaussianNB(), [3, 4, 5])]).fit(X, y, runs)
    assert not hasattr(lr, "coef_")
    assert model.named_estimators_["lr"] is not lr


def test_nested_params_and_grid_search() -> None:
    X, y, runs = markov_runs()
    model = two_lr()
    assert model.get_params()["lr_a__C"] == 1.0
    model.set_params(lr_a__C=0.5, time_slice=2)
    assert model.estimators[0][1].C == 0.5 and model.time_slice == 2
    spec_list = model.estimators
    model.set_params(lr_b=LogisticRegression())
    assert isinstance(model.estimators[1][1], LogisticRegression)
    assert isinstance(spec_list[1][1], GaussianNB)  # the caller's list is untouched
    assert clone(model).get_params()["lr_a__C"] == 0.5
    grid = GridSearchCV(two_lr(cv=2), {"lr_a__C": [0.1, 1.0], "alpha": [0.05, 0.2]}, cv=2)
    grid.fit(X, y, runs=runs)
    assert set(grid.best_params_) == {"lr_a__C", "alpha"}


def test_batch_equals_online() -> None:
    X, y, runs = markov_runs()
    for model in (
        two_lr(time_slice=2, alpha=0.05, prior="empirical").fit(X, y, runs),
        HMMClassifier([("a", LogisticRegression(), [0, 1, 2]), ("b", GaussianNB(), [3, 4, 5])])
        .fit(X, y, runs),
    ):  # fmt: skip
        batch = model.predict_proba(X, runs)
        mix = model.mixture_proba(X)
        filt = model.online()
        for r in np.unique(runs):
            filt.reset()
            rows = np.flatnonzero(runs == r)
            # the fusion step gives bit-identical numbers
            fused = np.array([filt.update_mixture(mix[i]) for i in rows])
            np.testing.assert_array_equal(fused, batch[rows])
            filt.reset()
            online = np.array([filt.update(X[i]) for i in rows])
            np.testing.assert_allclose(online, batch[rows], rtol=0, atol=1e-12)
        assert filt.n_steps == rows.size
        with pytest.raises(ModelError, match="features"):
            filt.update(X[0, :4])


def test_hmm_transitions_are_counted_within_runs() -> None:
    X = np.zeros((6, 2))
    X[:, 0] = [0, 0, 1, 1, 0, 1]
    y = np.array([0, 0, 1, 1, 0, 1])
    runs = np.array([0, 0, 0, 1, 1, 1])
    model = HMMClassifier(
        [("lr", LogisticRegression(), [0]), ("nb", GaussianNB(), [0])],
        weighting="uniform",
        transition_smoothing=1.0,
    ).fit(X, y, runs)
    # pairs within runs: (0,0), (0,1) in run 0; (1,0), (0,1) in run 1 (never run0 -> run1)
    counts = np.array([[1 + 1, 1 + 2], [1 + 1, 1 + 0]])
    np.testing.assert_allclose(model.transmat_, counts / counts.sum(axis=1, keepdims=True))


def test_feature_subsets() -> None:
    X, y, runs = markov_runs()
    with pytest.raises(ModelError, match="50 laser features"):
        DBMMClassifier([("a", LogisticRegression(), "B")]).fit(X, y, runs)
    with pytest.raises(ModelError, match="outside"):
        DBMMClassifier([("a", LogisticRegression(), [0, 9])]).fit(X, y, runs)
    X50 = np.hstack([X, np.random.default_rng(0).normal(size=(X.shape[0], 44))])
    m = DBMMClassifier([("b", LogisticRegression(), "B"), ("p", GaussianNB(), "P")], cv=2).fit(
        X50, y, runs
    )
    np.testing.assert_array_equal(m.feature_indices_["b"], np.arange(39))
    np.testing.assert_array_equal(m.feature_indices_["p"], np.arange(39, 50))


def test_bad_estimator_specs() -> None:
    X, y, runs = markov_runs()
    with pytest.raises(ModelError, match="unique"):
        DBMMClassifier([("a", GaussianNB(), None), ("a", GaussianNB(), None)]).fit(X, y)
    with pytest.raises(ModelError, match="clashes"):
        DBMMClassifier([("alpha", GaussianNB(), None)]).fit(X, y)
    with pytest.raises(ModelError, match="non-empty"):
        DBMMClassifier([]).fit(X, y)
    with pytest.raises(ModelError, match="predict_proba"):
        from sklearn.svm import LinearSVC

        DBMMClassifier([("svm", LinearSVC(), None)]).fit(X, y)
    with pytest.raises(ModelError, match="runs"):
        two_lr().fit(X, y, runs[:-1])


def test_calibrated_svc_probabilities() -> None:
    X, y, _ = markov_runs(n_runs=1, length=150)
    svc = CalibratedSVC(random_state=0).fit(X, y)
    p = svc.predict_proba(X)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert (svc.predict(X) == y).mean() > 0.7
    # a class with a single sample still fits (calibrated on the training decisions)
    y1 = y.copy()
    y1[0] = 7
    assert CalibratedSVC().fit(X, y1).predict_proba(X).shape == (X.shape[0], 4)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_presets_fit_on_50_features(name: str) -> None:
    """Every preset fits on the feature matrix it reads: the 50 B & P features, plus the 10
    clearance cues and the horizon block for the presets with a member on them (CUE_PRESETS)
    and the range profile for those with the scan encoder (PROFILE_PRESETS)."""
    from placelab.features import N_CUES, N_PROFILE
    from placelab.models import CUE_PRESETS, PROFILE_PRESETS

    X, y, runs = markov_runs(length=40)
    rng = np.random.default_rng(3)
    width = 50 + (N_CUES + 50 if name in CUE_PRESETS else 0)
    width += N_PROFILE if name in PROFILE_PRESETS else 0
    X50 = np.hstack([X, rng.normal(size=(X.shape[0], width - X.shape[1]))])
    params = {"cv": 2} if name in ("dbmm", "dbmm-rgbd", "hmm") else {}
    if name == "dbmm-rgbd":
        params["mlp__mlp__max_iter"] = 50
    model = make_model(name, random_state=0, **params)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.fit(X50, y, runs)
    p = model.predict_proba(X50, runs)
    assert p.shape == (X50.shape[0], 3)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)


def test_make_model_errors_and_nested_params() -> None:
    with pytest.raises(ModelError, match="unknown model"):
        make_model("svm")
    m = make_model("dbmm", svm_b__C=10.0, time_slice=2)
    assert m.get_params()["svm_b__C"] == 10.0 and m.time_slice == 2
    assert make_model("svm-b", estimator__gamma=0.1).estimator.gamma == 0.1
    assert isinstance(make_model("svm-p"), SubsetClassifier)
    with pytest.raises(ModelError, match="dbmm"):
        make_model("dbmm", no_such_param=1)


def test_dbmm_beats_its_best_base_classifier_on_sequential_toy_data() -> None:
    """Seeded, real fits: two noisy calibrated SVMs on disjoint feature subsets of a sticky
    Markov chain of 3 classes. (Across seeds 0-9 of this set-up DBMM wins 9 times; seed 0 is
    the first, not a picked one.)"""
    from sklearn.metrics import f1_score

    X, y, runs = markov_runs(n_runs=3, length=100, k=3, noise=1.5, seed=0)
    Xt, yt, rt = markov_runs(n_runs=2, length=200, k=3, noise=1.5, seed=100)
    bases = [
        ("svm_a", CalibratedSVC(random_state=0), [0, 1, 2]),
        ("svm_b", CalibratedSVC(random_state=0), [3, 4, 5]),
    ]
    model = DBMMClassifier(bases, cv=3).fit(X, y, runs)

    def f_bar(proba: np.ndarray) -> float:
        return f1_score(yt, model.classes_[proba.argmax(axis=1)], average="macro")

    best_base = max(f_bar(p) for p in model.base_proba(Xt).values())
    static = f_bar(model.mixture_proba(Xt))
    dynamic = f_bar(model.predict_proba(Xt, rt))
    assert dynamic > best_base + 0.05, (dynamic, best_base)
    assert dynamic > static
    # Without runs the two test runs are glued into one: still a valid, different filter.
    assert not np.array_equal(model.predict_proba(Xt), model.predict_proba(Xt, rt))


def test_model_level_interleaved_runs_and_wrong_width() -> None:
    X, y, runs = markov_runs()
    model = two_lr(time_slice=2).fit(X, y, runs)
    batch = model.predict_proba(X, runs)
    # interleave the runs row by row (each run keeps its internal order)
    rows = np.argsort(np.arange(X.shape[0]) % 120, kind="stable")
    np.testing.assert_array_equal(model.predict_proba(X[rows], runs[rows]), batch[rows])
    with pytest.raises(ModelError, match="expecting 6 features"):
        model.predict_proba(X[:, :4])
    with pytest.raises(ModelError, match="NaN"):
        model.fit(np.full_like(X, np.nan), y)


_FITTED: dict[str, DBMMClassifier] = {}


def _fitted_model() -> DBMMClassifier:
    if "m" not in _FITTED:
        X, y, runs = markov_runs(length=60)
        _FITTED["m"] = two_lr(weighting="uniform", prior="empirical").fit(X, y, runs)
    return _FITTED["m"]


@given(
    seed=st.integers(0, 2**31 - 1),
    time_slice=st.integers(0, 4),
    alpha=st.floats(0.0, 0.9),
    n_rows=st.integers(1, 40),
)
@settings(max_examples=40, deadline=None)
def test_online_fusion_equals_batch_for_any_mixture(seed, time_slice, alpha, n_rows) -> None:
    # eq. 3 parameters are read at prediction time, so one fitted model serves all examples
    model = _fitted_model().set_params(time_slice=time_slice, alpha=alpha)
    rng = np.random.default_rng(seed)
    mix = rng.dirichlet([0.3, 0.3, 0.3], size=n_rows)
    mix[rng.random(n_rows) < 0.2] = [1.0, 0.0, 0.0]  # exact zeros too
    runs = rng.integers(0, 3, size=n_rows)
    batch = model._filter(mix, runs)
    filt = model.online()
    for r in np.unique(runs):
        filt.reset()
        rows = np.flatnonzero(runs == r)
        online = np.array([filt.update_mixture(mix[i]) for i in rows])
        np.testing.assert_array_equal(online, batch[rows])
