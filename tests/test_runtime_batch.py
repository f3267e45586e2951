"""The batch evaluation of the runtime form: blocks, the pair-coefficient product, threads
(``batch_jobs`` / ``n_jobs``), all equal to scikit-learn and to each other."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.svm import SVC

from placelab.classifier import ClassifierError, PlaceClassifier
from placelab.models import CalibratedSVC, ModelError, batch_jobs, make_model
from placelab.models import runtime as rt_mod
from placelab.models.runtime import pair_coefficients, resolve_jobs
from placelab.scan import ScanSet


def _data(k: int, n: int = 300, f: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed + k)
    y = np.arange(n) % k
    X = rng.normal(size=(n, f)) + 0.5 * y[:, None] * rng.normal(size=f)
    return X, y, rng.normal(size=(3000, f)) * 2.0


@pytest.mark.parametrize("k", [2, 3, 5])
def test_one_vs_one_values_are_libsvms(k: int) -> None:
    """The (S, n_pairs) coefficient product gives SVC's own one-vs-one decision values."""
    X, y, Xt = _data(k)
    svc = SVC(gamma=0.3, decision_function_shape="ovo").fit(X, y)
    fold = rt_mod._svm_fold(svc, None, _FakeCal(k if k > 2 else 1), np.unique(y))
    assert fold is not None
    ref = svc.decision_function(Xt)
    ref = ref[:, None] if k == 2 else ref
    # libsvm's sign convention for two classes: decision_function is -dec (tested below too)
    got = fold.ovo(Xt)
    np.testing.assert_allclose(-got if k == 2 else got, ref, rtol=0, atol=1e-10)
    np.testing.assert_allclose(
        fold.decision(Xt), svc.decision_function(Xt) if k == 2 else _ovr(svc, Xt),
        rtol=0, atol=1e-10,
    )  # fmt: skip
    coef = pair_coefficients(fold.dual_coef, fold.class_slices)
    assert coef.shape == (svc.support_vectors_.shape[0], k * (k - 1) // 2)


class _Sig:
    a_, b_ = -1.0, 0.0


class _FakeCal:
    """Stands in for a fitted calibration fold (only method and the calibrators are read)."""

    method = "sigmoid"

    def __init__(self, n: int) -> None:
        self.calibrators = [_Sig() for _ in range(n)]


def _ovr(svc: SVC, X: np.ndarray) -> np.ndarray:
    return SVC.decision_function(svc.set_params(decision_function_shape="ovr"), X)


@pytest.mark.parametrize("block_bytes", [1, 4096, 1 << 20])
@pytest.mark.parametrize("ensemble", [False, True])
def test_blocks_and_threads_equal_sklearn(
    block_bytes: int, ensemble: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Any block size (16 rows up to all rows) and any thread count give scikit-learn's
    numbers; threads give the single thread's numbers."""
    monkeypatch.setattr(rt_mod, "BLOCK_BYTES", block_bytes)
    X, y, Xt = _data(4)
    est = CalibratedSVC(ensemble=ensemble, random_state=0).fit(X, y)
    rt = est.runtime()
    assert rt is not None
    ref = est.model_.predict_proba(Xt)
    one = rt.predict_proba(Xt)
    np.testing.assert_allclose(one, ref, rtol=0, atol=1e-9)
    for jobs in (2, 3, -1):
        np.testing.assert_allclose(rt.predict_proba(Xt, n_jobs=jobs), one, rtol=0, atol=1e-12)
        with batch_jobs(jobs):
            np.testing.assert_allclose(est.predict_proba(Xt), one, rtol=0, atol=1e-12)
    # short inputs stay on one thread; the setting ends with the block
    assert rt_mod._JOBS.get() is None
    np.testing.assert_allclose(rt.predict_proba(Xt[:7], n_jobs=2), ref[:7], rtol=0, atol=1e-9)


def test_resolve_jobs() -> None:
    assert resolve_jobs(None) == 1 and resolve_jobs(3) == 3
    assert resolve_jobs(-1) >= 1 and resolve_jobs(-1000) == 1
    for bad in (0, 1.5, True, "2"):
        with pytest.raises(ModelError, match="n_jobs must be a non-zero int"):
            batch_jobs(bad)  # type: ignore[arg-type]


def test_classifier_n_jobs_equals_one_thread() -> None:
    """PlaceClassifier.predict_proba / classify with n_jobs: the numbers of one thread."""
    from placelab.sim import simulate_building

    scans = simulate_building("compact", seed=3, n_runs=2, scale=0.05, name="b")
    clf = PlaceClassifier("dbmm-learned", params={"cv": 2}, random_state=0).fit(
        scans.by_run(scans.run_names[0])
    )
    test = scans.by_run(scans.run_names[1])
    big = ScanSet.concat([test.with_runs(np.full(len(test), f"c{i}")) for i in range(8)])
    assert len(big) >= 2 * rt_mod.MIN_ROWS_PER_JOB
    one = clf.predict_proba(big)
    np.testing.assert_allclose(clf.predict_proba(big, n_jobs=2), one, rtol=0, atol=1e-12)
    preds = clf.classify(big, n_jobs=2)
    np.testing.assert_allclose(preds.proba, one, rtol=0, atol=1e-12)
    with pytest.raises(ClassifierError, match="n_jobs must be a non-zero int"):
        clf.predict_proba(big, n_jobs=0)


def test_mixture_runtime_uses_the_batch_path() -> None:
    """The compiled mixture of a learned DBMM is the batch mixture (threads included)."""
    rng = np.random.default_rng(4)
    X = rng.normal(size=(1200, 110))  # the 50 features, the 10 cues, the horizon block
    y = np.arange(1200) % 3
    X[:, :4] += y[:, None]
    model = make_model("dbmm-learned", random_state=0, cv=2).fit(X, y)
    ref = model.mixture_proba(X)
    with batch_jobs(2):
        np.testing.assert_allclose(model.mixture_proba(X), ref, rtol=0, atol=1e-12)
    mix = rt_mod.compile_mixture(model).mixture
    np.testing.assert_allclose(mix(X), ref, rtol=0, atol=1e-12)
