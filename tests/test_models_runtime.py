"""The compact runtime form of calibrated SVMs equals scikit-learn's predict_proba."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.calibration import CalibratedClassifierCV
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.utils.multiclass import _ovr_decision_function

from placelab.models import CalibratedSVC, load_model, make_model, save_model
from placelab.models.runtime import (
    CalibratedSVCRuntime,
    compile_calibrated_svc,
    compile_mixture,
    ovr_decision,
)


def _data(k: int, n_per: int = 40, f: int = 7, seed: int = 0):
    rng = np.random.default_rng(seed + k)
    y = np.repeat(np.arange(k), n_per)
    X = rng.normal(size=(y.size, f)) + 0.4 * y[:, None] * rng.normal(size=f)
    return X, y, rng.normal(size=(200, f)) * 2.0


def _check(est: CalibratedSVC, Xt: np.ndarray) -> None:
    rt = est.runtime()
    assert rt is not None
    ref = est.model_.predict_proba(Xt)
    np.testing.assert_allclose(rt.predict_proba(Xt), ref, rtol=0, atol=1e-9)
    # the one-row (online) kernel and the public predict_proba too
    rows = np.vstack([rt.predict_proba(r[None, :]) for r in Xt[:30]])
    np.testing.assert_allclose(rows, ref[:30], rtol=0, atol=1e-9)
    np.testing.assert_allclose(est.predict_proba(Xt), ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("k", range(2, 10))
@pytest.mark.parametrize("ensemble", [False, True])
def test_runtime_equals_sklearn_on_random_data(k: int, ensemble: bool) -> None:
    X, y, Xt = _data(k)
    est = CalibratedSVC(ensemble=ensemble, random_state=1).fit(X, y)
    assert len(est.runtime().folds) == (3 if ensemble else 1)
    _check(est, Xt)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_runtime_without_standardisation_and_with_class_weight(k: int) -> None:
    X, y, Xt = _data(k, seed=3)
    _check(CalibratedSVC(standardize=False, C=3.0, gamma=0.2).fit(X, y), Xt)
    _check(CalibratedSVC(class_weight="balanced").fit(X[5:], y[5:]), Xt)


def test_runtime_with_a_one_sample_class() -> None:
    # calibrated on its own training decisions (FrozenEstimator of a scaler + SVC pipeline)
    X, y, Xt = _data(3)
    X, y = np.vstack([X, Xt[:1]]), np.r_[y, 3]
    _check(CalibratedSVC().fit(X, y), Xt)


@pytest.mark.parametrize("k", [3, 4])
def test_runtime_with_a_class_missing_from_a_calibration_fold(k: int) -> None:
    """A fold's SVM never saw one class: its probabilities land in the right columns (the
    missing class gets 0 in that fold) and the folds are averaged, as scikit-learn does."""
    X, y, Xt = _data(k)
    rows = np.arange(y.size)
    last = y == k - 1
    # fold 0 trains without the last class; fold 1 trains on everything but a few rows
    cv = [(rows[~last], rows[last][:5]), (rows[5:], rows[:5])]
    cal = CalibratedClassifierCV(SVC(), method="sigmoid", cv=cv, ensemble=True)
    est = CalibratedSVC().fit(X, y)
    est.model_ = Pipeline([("scaler", StandardScaler()), ("calibrated", cal)]).fit(X, y)
    assert len(est.model_[-1].calibrated_classifiers_[0].estimator.classes_) == k - 1
    _check(est, Xt)


def test_ovr_decision_is_sklearns() -> None:
    rng = np.random.default_rng(0)
    for k in range(3, 9):
        dec = rng.normal(size=(50, k * (k - 1) // 2))
        dec[:5] = 0.0  # ties vote for the first class of the pair
        ref = _ovr_decision_function(dec < 0, -dec, k)
        np.testing.assert_allclose(ovr_decision(dec, k), ref, rtol=0, atol=1e-12)


def test_uncompiled_models_fall_back_to_sklearn() -> None:
    X, y, Xt = _data(3)
    for est in (CalibratedSVC(method="isotonic"), CalibratedSVC(kernel="linear")):
        est.fit(X, y)
        assert compile_calibrated_svc(est) is None and est.runtime() is None
        np.testing.assert_array_equal(est.predict_proba(Xt), est.model_.predict_proba(Xt))


def test_runtime_is_rebuilt_after_refit_and_never_saved(tmp_path) -> None:
    X, y, Xt = _data(3)
    est = CalibratedSVC().fit(X, y)
    first = est.runtime()
    assert est.runtime() is first  # cached
    est.set_params(C=5.0).fit(X, y)
    assert est.runtime() is not first
    _check(est, Xt)
    state = pickle.loads(pickle.dumps(est)).__dict__
    assert not any(isinstance(v, CalibratedSVCRuntime) for v in state.values())
    model = make_model("svm-b", random_state=0)
    X50 = np.random.default_rng(1).normal(size=(120, 50))
    y50 = np.arange(120) % 3
    X50[:, 0] += y50
    model.fit(X50, y50)
    model.estimator_.runtime()
    path = tmp_path / "m.skops"
    save_model(model, path, {})
    loaded, _ = load_model(path)  # refused if the runtime cache were in the file
    np.testing.assert_allclose(
        loaded.predict_proba(X50), model.estimator_.model_.predict_proba(X50[:, :39]),
        rtol=0, atol=1e-9,
    )  # fmt: skip


def test_mixture_runtime_equals_mixture_proba() -> None:
    """The learned DBMM's runtime mixture (SVMs and trees) equals its batch mixture, and
    online = batch."""
    rng = np.random.default_rng(2)
    X = rng.normal(size=(240, 110))  # the 50 features, the 10 cues, the horizon block
    y = np.arange(240) % 4
    X[:, :5] += y[:, None]
    model = make_model("dbmm-learned", random_state=0, cv=2).fit(X, y)
    rt = compile_mixture(model)
    np.testing.assert_allclose(rt.mixture(X), model.mixture_proba(X), rtol=0, atol=1e-12)
    filt = model.online()
    online = np.vstack([filt.update(x) for x in X])
    np.testing.assert_allclose(online, model.predict_proba(X), rtol=0, atol=1e-12)


# ---- the subset solver (fast training) ---------------------------------------------------------
def test_thin_rows_spreads_evenly_and_keeps_every_class() -> None:
    from placelab.models.base import thin_rows

    y = np.zeros(1000, dtype=int)
    y[501] = 1  # a class of one row that an even stride would miss
    keep = thin_rows(y, 100)
    assert 100 <= keep.size <= 101 and 501 in keep
    assert np.all(np.diff(keep) > 0) and keep[0] == 0 and keep[-1] >= 980
    np.testing.assert_array_equal(thin_rows(y, 5000), np.arange(1000))


def test_auto_solver_subsets_above_max_samples_only() -> None:
    X, y, Xt = _data(3, n_per=100)
    exact = CalibratedSVC(random_state=0).fit(X, y)
    auto_small = CalibratedSVC(random_state=0, solver="auto", max_samples=1000).fit(X, y)
    np.testing.assert_array_equal(exact.predict_proba(Xt), auto_small.predict_proba(Xt))
    auto = CalibratedSVC(random_state=0, solver="auto", max_samples=90).fit(X, y)
    svc = auto.model_[-1].calibrated_classifiers_[0].estimator
    assert auto.n_train_ == 300 and svc.support_vectors_.shape[0] <= 90
    assert auto.runtime() is not None  # the same model form: compiled as the exact one
    _check(auto, Xt)
    with pytest.raises(ValueError, match="solver must be one of"):
        CalibratedSVC(solver="fast").fit(X, y)
    with pytest.raises(ValueError, match="max_samples"):
        CalibratedSVC(max_samples=1).fit(X, y)


def test_subset_c_scales_c_by_the_thinning_factor() -> None:
    X, y, Xt = _data(3, n_per=100)
    scaled = CalibratedSVC(random_state=0, solver="subset", max_samples=100).fit(X, y)
    svc = scaled.model_[-1].calibrated_classifiers_[0].estimator
    # ensemble=False: the calibrated SVM is the one fitted on all kept rows
    assert svc.shape_fit_[0] == 100 and svc.C == 3.0  # 300 rows / 100 kept
    _check(scaled, Xt)
    same = CalibratedSVC(random_state=0, solver="subset", max_samples=100, subset_c="same")
    same.fit(X, y)
    assert same.model_[-1].calibrated_classifiers_[0].estimator.C == 1.0
    # nothing thinned: C as given
    full = CalibratedSVC(random_state=0, solver="auto", max_samples=1000)
    assert full.fit(X, y).model_[-1].calibrated_classifiers_[0].estimator.C == 1.0
    with pytest.raises(ValueError, match="subset_c must be one of"):
        CalibratedSVC(subset_c="double").fit(X, y)


def test_presets_solver() -> None:
    """The recommended model trains its SVMs with solver="auto"; the paper's dbmm stays exact."""
    learned = make_model("dbmm-learned")
    params = learned.get_params()
    assert all(params[f"{b}__solver"] == "auto" for b in ("svm_b", "svm_p", "svm_bp"))
    assert all(params[f"{b}__subset_c"] == "scaled" for b in ("svm_b", "svm_p", "svm_bp"))
    dbmm = make_model("dbmm")
    assert dbmm.get_params()["svm_b__solver"] == dbmm.get_params()["svm_p__solver"] == "exact"
