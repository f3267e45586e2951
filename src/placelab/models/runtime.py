"""A compact runtime form of fitted models: plain arrays and vectorised NumPy, the same numbers
as scikit-learn's ``predict_proba`` without its per-call overhead.

One online update of the learned DBMM evaluates three calibrated SVMs on one row. Through
scikit-learn every call validates its input at each pipeline step (StandardScaler,
CalibratedClassifierCV, SVC, the calibrators), which costs milliseconds per scan on a loaded
core while the arithmetic takes tens of microseconds. :func:`compile_calibrated_svc` reads the
fitted arrays out of a :class:`~placelab.models.CalibratedSVC` once and evaluates, per
calibration fold,

1. standardisation ``(x - mean_) / scale_``;
2. the RBF kernel row against the support vectors, ``exp(-gamma ||x - sv||^2)`` with the
   squared distance as libsvm writes it (``x.x + sv.sv - 2 x.sv``), one matrix product for
   all rows and support vectors (batch: ``2 gamma`` folded into the support vectors, so the
   rounding differs from libsvm's by a few ulp, far below 1e-9);
3. libsvm's one-vs-one decision values (pair (i, j): the dual coefficients of class i's
   support vectors in row j - 1, class j's in row i, plus the intercept), negated for two
   classes, and turned into the one-vs-rest shape as
   ``sklearn.utils.multiclass._ovr_decision_function`` does (votes plus the confidences
   squashed into (-1/3, 1/3));
4. the sigmoid calibrators ``expit(-(a d + b))`` per class, then the normalisation of
   ``CalibratedClassifierCV`` (binary: ``p_0 = 1 - p_1``; otherwise divided by the row sum,
   uniform for an all-zero row; values within 1e-5 above 1 set to 1);

and averages the folds (``ensemble=True``). Only the RBF kernel and sigmoid calibration are
compiled; anything else (isotonic calibration, other kernels, other estimators) is evaluated
by scikit-learn (:func:`compile_estimator` falls back to ``predict_proba``). The runtime form
is never persisted: it is rebuilt from the fitted estimator (after loading too).
"""

from __future__ import annotations

import functools
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from scipy.special import expit
from threadpoolctl import ThreadpoolController  # type: ignore[import-untyped]

#: Rows per block of the batch evaluation (bounds the (rows, n_SV) kernel block in memory).
BLOCK_ROWS = 256


@dataclass(frozen=True)
class SVMFold:
    """One calibrated SVM (one calibration fold) as plain arrays.

    ``support_vectors`` (S, F) grouped by class (``class_slices``), ``sv_sq`` (S,) their
    squared norms, ``dual_coef`` (n_cls - 1, S) and ``intercept`` (n_pairs,) libsvm's raw
    one-vs-one coefficients (scikit-learn's ``_dual_coef_``, ``_intercept_``), ``gamma`` the
    kernel width (1 / feature unit^2), ``mean``/``scale`` (F,) the standardisation (None:
    none), ``calib_a``/``calib_b`` the sigmoid calibrators, ``pos`` (n_cal,) the column of
    every calibrator among the K classes of the model, ``n_classes`` K.
    """

    support_vectors: np.ndarray
    sv_sq: np.ndarray
    dual_coef: np.ndarray
    intercept: np.ndarray
    gamma: float
    class_slices: tuple[tuple[int, int], ...]
    mean: np.ndarray | None
    scale: np.ndarray | None
    calib_a: np.ndarray
    calib_b: np.ndarray
    pos: np.ndarray
    n_classes: int
    _mean: np.ndarray = field(init=False, repr=False)
    _scale: np.ndarray = field(init=False, repr=False)
    _starts: np.ndarray = field(init=False, repr=False)
    _sv2g: np.ndarray = field(init=False, repr=False)
    _gsv_sq: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        f = self.support_vectors.shape[1]
        # the one-row kernel takes plain arrays: no standardisation is mean 0, scale 1 (exact)
        object.__setattr__(self, "_mean", np.zeros(f) if self.mean is None else self.mean)
        object.__setattr__(self, "_scale", np.ones(f) if self.scale is None else self.scale)
        starts = np.array([a for a, _ in self.class_slices] + [self.class_slices[-1][1]])
        object.__setattr__(self, "_starts", starts.astype(np.int64))
        object.__setattr__(self, "_sv2g", (2.0 * self.gamma) * self.support_vectors)
        object.__setattr__(self, "_gsv_sq", self.gamma * self.sv_sq)

    def decision(self, X: np.ndarray) -> np.ndarray:
        """scikit-learn's ``SVC.decision_function`` (M, n_cls) or (M,) for 2 classes, on raw
        (unstandardised) rows X (M, F)."""
        Z = X
        if self.mean is not None:
            Z = X - self.mean
        if self.scale is not None:
            Z = Z / self.scale
        # exp(-gamma (z.z + sv.sv - 2 z.sv)) with the constants folded into the support
        # vectors: one product and two passes over the (M, S) block before the exp
        sq = np.einsum("ij,ij->i", Z, Z)
        k = Z @ self._sv2g.T
        k -= self._gsv_sq[None, :]
        k -= (self.gamma * sq)[:, None]
        np.exp(k, out=k)
        n_cls = len(self.class_slices)
        # part[c][:, r] = sum over class c's support vectors of dual_coef[r, s] * k[:, s]
        part = [k[:, a:b] @ self.dual_coef[:, a:b].T for a, b in self.class_slices]
        dec = np.empty((X.shape[0], n_cls * (n_cls - 1) // 2))
        p = 0
        for i in range(n_cls):
            for j in range(i + 1, n_cls):
                dec[:, p] = part[i][:, j - 1] + part[j][:, i] + self.intercept[p]
                p += 1
        if n_cls == 2:
            return -dec[:, 0]
        return ovr_decision(dec, n_cls)

    def proba(self, X: np.ndarray) -> np.ndarray:
        """``_CalibratedClassifier.predict_proba`` (M, K) of this fold on raw rows X (M, F)."""
        if X.shape[0] == 1:
            # one row (online): one compiled call instead of ~50 small NumPy operations
            out = np.empty((1, self.n_classes))
            _fold_row(
                np.ascontiguousarray(X[0]), self._mean, self._scale, self.support_vectors,
                self.sv_sq, self.dual_coef, self.intercept, self.gamma, self._starts,
                self.calib_a, self.calib_b, self.pos, out[0],
            )  # fmt: skip
            return out
        pred = self.decision(X)
        if pred.ndim == 1:
            pred = pred[:, None]
        out = np.zeros((X.shape[0], self.n_classes))
        n_cal = min(pred.shape[1], self.calib_a.size, self.pos.size)
        for c in range(n_cal):
            col = int(self.pos[c]) + (1 if self.n_classes == 2 else 0)
            out[:, col] = expit(-(self.calib_a[c] * pred[:, c] + self.calib_b[c]))
        if self.n_classes == 2:
            out[:, 0] = 1.0 - out[:, 1]
        else:
            den = out.sum(axis=1)[:, None]
            out = np.divide(
                out, den, out=np.full_like(out, 1.0 / self.n_classes), where=den != 0
            )
        out[(out > 1.0) & (out <= 1.0 + 1e-5)] = 1.0
        return out


@njit(cache=True)
def _fold_row(
    x, mean, scale, sv, sv_sq, dual, intercept, gamma, starts, a, b, pos, out
):  # pragma: no cover
    """:meth:`SVMFold.proba` of one raw row ``x`` (F,) into ``out`` (K,), the same steps in
    the same order as the NumPy path (tested equal to scikit-learn)."""
    f = x.size
    z = np.empty(f)
    for i in range(f):
        z[i] = (x[i] - mean[i]) / scale[i]
    sq = 0.0
    for i in range(f):
        sq += z[i] * z[i]
    k = np.dot(sv, z)
    n_sv = k.size
    for s in range(n_sv):
        k[s] = np.exp(((-2.0 * k[s] + sq) + sv_sq[s]) * -gamma)
    n_cls = starts.size - 1
    part = np.zeros((n_cls, dual.shape[0]))  # part[c, r]: class c's SVs, coefficient row r
    for c in range(n_cls):
        for r in range(dual.shape[0]):
            acc = 0.0
            for s in range(starts[c], starts[c + 1]):
                acc += dual[r, s] * k[s]
            part[c, r] = acc
    n_out = out.size
    for c in range(n_out):
        out[c] = 0.0
    if n_cls == 2:
        pred = np.empty(1)
        pred[0] = -(part[0, 0] + part[1, 0] + intercept[0])
    else:
        votes = np.zeros(n_cls)
        conf = np.zeros(n_cls)
        p = 0
        for i in range(n_cls):
            for j in range(i + 1, n_cls):
                d = part[i, j - 1] + part[j, i] + intercept[p]
                conf[i] += d
                conf[j] -= d
                if d < 0:
                    votes[j] += 1.0
                else:
                    votes[i] += 1.0
                p += 1
        pred = votes + conf / (3.0 * (np.abs(conf) + 1.0))
    n_cal = min(pred.size, a.size, pos.size)
    for c in range(n_cal):
        col = pos[c] + (1 if n_out == 2 else 0)
        out[col] = 1.0 / (1.0 + np.exp(a[c] * pred[c] + b[c]))
    if n_out == 2:
        out[0] = 1.0 - out[1]
    else:
        den = 0.0
        for c in range(n_out):
            den += out[c]
        for c in range(n_out):
            out[c] = out[c] / den if den != 0 else 1.0 / n_out
    for c in range(n_out):
        if out[c] > 1.0 and out[c] <= 1.0 + 1e-5:
            out[c] = 1.0


def ovr_decision(dec: np.ndarray, n_classes: int) -> np.ndarray:
    """One-vs-one decision values (M, n_pairs) in the one-vs-rest shape (M, n_classes), as
    ``SVC(decision_function_shape="ovr")``: votes (pair (i, j) votes i when its value is >= 0)
    plus the summed confidences mapped monotonically into (-1/3, 1/3) to break ties."""
    m = dec.shape[0]
    votes = np.zeros((m, n_classes))
    conf = np.zeros((m, n_classes))
    p = 0
    for i in range(n_classes):
        for j in range(i + 1, n_classes):
            d = dec[:, p]
            # scikit-learn: predictions = dec < 0, confidences = -dec
            conf[:, i] += d
            conf[:, j] -= d
            win_j = d < 0
            votes[:, i] += ~win_j
            votes[:, j] += win_j
            p += 1
    return votes + conf / (3.0 * (np.abs(conf) + 1.0))


@dataclass(frozen=True)
class CalibratedSVCRuntime:
    """A fitted :class:`~placelab.models.CalibratedSVC` as arrays: the mean of its folds'
    calibrated probabilities (one fold with ``ensemble=False``)."""

    folds: tuple[SVMFold, ...]
    n_features: int

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Probabilities (M, K) of rows X (M, F) (float64, finite: not checked here), in blocks
        of :data:`BLOCK_ROWS` rows."""
        X = np.asarray(X, dtype=np.float64)
        if X.shape[0] == 1:
            return self._proba(X)
        # One BLAS thread: the products are small, and on a loaded machine OpenBLAS's threads
        # made the batch 10x slower (measured, docs/models.md); parallelise over processes.
        with _blas_controller().limit(limits=1, user_api="blas"):
            return np.concatenate(
                [self._proba(X[s : s + BLOCK_ROWS]) for s in range(0, X.shape[0], BLOCK_ROWS)]
            )

    def _proba(self, X: np.ndarray) -> np.ndarray:
        out = self.folds[0].proba(X)
        for f in self.folds[1:]:
            out = out + f.proba(X)
        if len(self.folds) > 1:
            out /= len(self.folds)
        return out


@functools.cache
def _blas_controller() -> ThreadpoolController:
    # threadpoolctl is a dependency of scikit-learn; one controller, built once (it inspects
    # the loaded libraries)
    return ThreadpoolController()


def _scaler_arrays(scaler: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
    mean = getattr(scaler, "mean_", None) if scaler.with_mean else None
    scale = getattr(scaler, "scale_", None) if scaler.with_std else None
    return mean, scale


def _svm_fold(svc: Any, scaler: Any, cal: Any, classes: np.ndarray) -> SVMFold | None:
    from sklearn.svm import SVC

    if type(svc) is not SVC or svc.kernel != "rbf" or cal.method != "sigmoid":
        return None
    if getattr(svc, "_sparse", False):
        return None
    mean, scale = (None, None) if scaler is None else _scaler_arrays(scaler)
    sv = np.ascontiguousarray(svc.support_vectors_, dtype=np.float64)
    counts = np.asarray(svc.n_support_, dtype=np.int64)
    bounds = np.concatenate([[0], np.cumsum(counts)])
    slices = tuple((int(bounds[c]), int(bounds[c + 1])) for c in range(counts.size))
    calibrators = list(cal.calibrators)
    return SVMFold(
        support_vectors=sv,
        sv_sq=np.einsum("ij,ij->i", sv, sv),
        dual_coef=np.ascontiguousarray(svc._dual_coef_, dtype=np.float64),
        intercept=np.asarray(svc._intercept_, dtype=np.float64),
        gamma=float(svc._gamma),
        class_slices=slices,
        mean=mean,
        scale=scale,
        calib_a=np.array([float(c.a_) for c in calibrators]),
        calib_b=np.array([float(c.b_) for c in calibrators]),
        pos=np.searchsorted(np.asarray(classes), np.asarray(svc.classes_)),
        n_classes=len(classes),
    )


def compile_calibrated_svc(est: Any) -> CalibratedSVCRuntime | None:
    """The runtime form of a fitted :class:`~placelab.models.CalibratedSVC`, or None when a
    part of it is not compiled (isotonic calibration, a kernel other than RBF)."""
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.frozen import FrozenEstimator
    from sklearn.pipeline import Pipeline

    model = est.model_
    outer_scaler = None
    if isinstance(model, Pipeline):
        steps = [s for _, s in model.steps]
        if len(steps) != 2:
            return None
        outer_scaler, model = steps
    if not isinstance(model, CalibratedClassifierCV):
        return None
    folds = []
    for cal in model.calibrated_classifiers_:
        inner, scaler = cal.estimator, outer_scaler
        if isinstance(inner, FrozenEstimator):
            inner = inner.estimator
        if isinstance(inner, Pipeline):
            steps = [s for _, s in inner.steps]
            if len(steps) == 2 and scaler is None:
                scaler, inner = steps
            elif len(steps) == 1:
                inner = steps[0]
            else:
                return None
        fold = _svm_fold(inner, scaler, cal, model.classes_)
        if fold is None:
            return None
        folds.append(fold)
    return CalibratedSVCRuntime(tuple(folds), int(est.n_features_in_))


#: fitted ``model_`` of a CalibratedSVC -> its runtime form (None: not compilable). Keyed by
#: the fitted object, so a refit (a new ``model_``) compiles again and nothing is added to the
#: estimator (whose attributes are what is saved and what scikit-learn's checks compare).
_CACHE: weakref.WeakKeyDictionary[Any, CalibratedSVCRuntime | None] = weakref.WeakKeyDictionary()


def cached_runtime(est: Any) -> CalibratedSVCRuntime | None:
    """:func:`compile_calibrated_svc` of a fitted CalibratedSVC, compiled once per fit."""
    key = est.model_
    try:
        return _CACHE[key]
    except KeyError:
        rt = _CACHE[key] = compile_calibrated_svc(est)
        return rt


def compile_estimator(est: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``predict_proba`` of a fitted base classifier on validated float64 rows (M, F): the
    runtime form for a compilable :class:`~placelab.models.CalibratedSVC`, else the
    estimator's own ``predict_proba``."""
    from placelab.models.base import CalibratedSVC

    if isinstance(est, CalibratedSVC):
        rt = est.runtime()
        if rt is not None:
            return rt.predict_proba
    return est.predict_proba


@dataclass(frozen=True)
class MixtureRuntime:
    """The static mixture ``sum_i w_i p_i`` (eq. 1) of a fitted mixture model, each base
    classifier on its feature subset, columns aligned with the model's ``classes_``."""

    parts: tuple[tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, np.ndarray | None], ...]
    weights: np.ndarray
    n_classes: int

    def mixture(self, X: np.ndarray) -> np.ndarray:
        """Mixture (M, K) of validated float64 rows X (M, F)."""
        out = np.zeros((X.shape[0], self.n_classes))
        for (fn, idx, pos), w in zip(self.parts, self.weights, strict=True):
            p = fn(X[:, idx])
            if pos is None:
                out += w * p
            else:
                out[:, pos] += w * p
        return out


def compile_mixture(model: Any) -> MixtureRuntime:
    """The runtime mixture of a fitted :class:`~placelab.models.dbmm.MixtureModel`."""
    classes = np.asarray(model.classes_)
    parts = []
    for name, est in zip(model.names_, model.estimators_, strict=True):
        est_classes = np.asarray(est.classes_)
        same = len(est_classes) == len(classes) and np.array_equal(est_classes, classes)
        pos = None if same else np.searchsorted(classes, est_classes)
        parts.append((compile_estimator(est), np.asarray(model.feature_indices_[name]), pos))
    return MixtureRuntime(tuple(parts), np.asarray(model.weights_, dtype=np.float64), len(classes))


__all__ = [
    "BLOCK_ROWS",
    "CalibratedSVCRuntime",
    "MixtureRuntime",
    "SVMFold",
    "cached_runtime",
    "compile_calibrated_svc",
    "compile_estimator",
    "compile_mixture",
    "ovr_decision",
]
