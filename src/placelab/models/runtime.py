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
   squared distance as libsvm writes it (``x.x + sv.sv - 2 x.sv``); in a batch the whole
   exponent is one matrix product, rows ``[z, 1, z.z]`` against ``[2 gamma sv, -gamma sv.sv,
   -gamma]`` (so the rounding differs from libsvm's by a few ulp, far below 1e-9), then one
   in-place ``exp``;
3. libsvm's one-vs-one decision values (pair (i, j): the dual coefficients of class i's
   support vectors in row j - 1, class j's in row i, plus the intercept; in a batch one
   product with an (n_SV, n_pairs) coefficient matrix), negated for two classes, and turned
   into the one-vs-rest shape as
   ``sklearn.utils.multiclass._ovr_decision_function`` does (votes plus the confidences
   squashed into (-1/3, 1/3));
4. the sigmoid calibrators ``expit(-(a d + b))`` per class, then the normalisation of
   ``CalibratedClassifierCV`` (binary: ``p_0 = 1 - p_1``; otherwise divided by the row sum,
   uniform for an all-zero row; values within 1e-5 above 1 set to 1);

and averages the folds (``ensemble=True``). A batch is evaluated in blocks of rows whose
kernel block fits a core's cache (:data:`BLOCK_BYTES`), with one BLAS thread, optionally on
several threads (:func:`batch_jobs`: NumPy's products and ``exp`` release the GIL, the numba
steps too). Only the RBF kernel and sigmoid calibration are
compiled; anything else (isotonic calibration, other kernels, other estimators) is evaluated
by scikit-learn (:func:`compile_estimator` falls back to ``predict_proba``). The runtime form
is never persisted: it is rebuilt from the fitted estimator (after loading too).
"""

from __future__ import annotations

import contextvars
import functools
import itertools
import os
import weakref
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from threadpoolctl import ThreadpoolController  # type: ignore[import-untyped]

from placelab.models.errors import ModelError

#: Bytes of the (rows, n_SV) kernel block of the batch evaluation: the exponent is written,
#: exponentiated in place and read again, so the block should stay in a core's L2 cache
#: (measured on the recommended model, docs/models.md).
BLOCK_BYTES = 1 << 20

#: Rows below which a batch is not split over threads (thread start-up would dominate).
MIN_ROWS_PER_JOB = 512

_JOBS: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "placelab_batch_jobs", default=None
)
_BUDGET: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "placelab_svm_budget", default=None
)


def resolve_jobs(n_jobs: int | None) -> int:
    """Threads for ``n_jobs`` as joblib counts them.

    Parameters
    ----------
    n_jobs : int or None
        None -> 1, -1 -> every core, -2 -> all but one, a positive int as given.

    Returns
    -------
    int
        Threads (>= 1).

    Raises
    ------
    ModelError
        For anything else (0, a bool, a non-int).
    """
    if n_jobs is None:
        return 1
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int | np.integer) or n_jobs == 0:
        raise ModelError(f"n_jobs must be a non-zero int or None, got {n_jobs!r}")
    n = int(n_jobs)
    return max(1, (os.cpu_count() or 1) + 1 + n) if n < 0 else n


class batch_jobs:  # lower case: used like a function, ``with batch_jobs(2): ...``
    """Context manager: within it, the batch evaluation of compiled SVMs
    (``CalibratedSVC.predict_proba`` and every model built on it) splits its rows over
    ``n_jobs`` threads. The numbers do not depend on it (beyond the last ulp).

    Parameters
    ----------
    n_jobs : int or None
        Threads, joblib's convention: None = 1, -1 = every core, -2 = all but one.

    Raises
    ------
    ModelError
        At once, for a bad ``n_jobs`` (not a non-zero int or None).
    """

    def __init__(self, n_jobs: int | None) -> None:
        resolve_jobs(n_jobs)
        self.n_jobs = n_jobs
        self._token: contextvars.Token[int | None] | None = None

    def __enter__(self) -> None:
        self._token = _JOBS.set(self.n_jobs)

    def __exit__(self, *exc: object) -> None:
        if self._token is not None:
            _JOBS.reset(self._token)
            self._token = None


class reduced_set:  # lower case: used like a function, ``with reduced_set(256): ...``
    """Context manager: within it, compiled SVMs are evaluated by a reduced-set approximation
    with at most ``budget`` kernel centres per calibration fold (:func:`reduce_fold`) instead
    of every support vector, for batch and online alike. The posteriors are NOT scikit-learn's
    any more (how far they move and what it costs in F-bar: ``benchmarks/bench_online.py
    --budgets``).

    Parameters
    ----------
    budget : int or None
        Kernel centres per calibration fold; None: exact.

    Raises
    ------
    ModelError
        At once, for a budget that is not a positive int (or None).
    """

    def __init__(self, budget: int | None) -> None:
        if budget is not None and (
            isinstance(budget, bool) or not isinstance(budget, int | np.integer) or budget < 1
        ):
            raise ModelError(f"budget must be a positive int or None, got {budget!r}")
        self.budget = None if budget is None else int(budget)
        self._token: contextvars.Token[int | None] | None = None

    def __enter__(self) -> None:
        self._token = _BUDGET.set(self.budget)

    def __exit__(self, *exc: object) -> None:
        if self._token is not None:
            _BUDGET.reset(self._token)
            self._token = None


@dataclass(frozen=True)
class SVMFold:
    """One calibrated SVM (one calibration fold) as plain arrays.

    Attributes
    ----------
    support_vectors : ndarray
        ``(S, F)`` support vectors, grouped by class (``class_slices``).
    sv_sq : ndarray
        ``(S,)`` their squared norms.
    dual_coef : ndarray
        ``(n_cls - 1, S)`` libsvm's raw one-vs-one coefficients (scikit-learn's
        ``_dual_coef_``).
    intercept : ndarray
        ``(n_pairs,)`` libsvm's raw one-vs-one intercepts (scikit-learn's ``_intercept_``).
    gamma : float
        The kernel width (1 / feature unit^2).
    class_slices : tuple of (int, int)
        ``(start, stop)`` of each class's support vectors.
    mean, scale : ndarray or None
        ``(F,)`` the standardisation (None: none).
    calib_a, calib_b : ndarray
        The sigmoid calibrators.
    pos : ndarray
        ``(n_cal,)`` the column of every calibrator among the K classes of the model.
    n_classes : int
        K.
    pair_coef : ndarray or None, default=None
        ``(S, n_pairs)`` kernel-row -> pair decision weights; None: from ``dual_coef`` (exact
        libsvm); given by :func:`reduce_fold`, whose centres have no class structure.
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
    #: (S, n_pairs) kernel-row -> pair decision weights; None: from ``dual_coef`` (exact
    #: libsvm); given by :func:`reduce_fold`, whose centres have no class structure
    pair_coef: np.ndarray | None = None
    _mean: np.ndarray = field(init=False, repr=False)
    _scale: np.ndarray = field(init=False, repr=False)
    _sv_aug: np.ndarray = field(init=False, repr=False)
    _pair_coef: np.ndarray = field(init=False, repr=False)
    _pair_coef_t: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        f = self.support_vectors.shape[1]
        # the one-row kernel takes plain arrays: no standardisation is mean 0, scale 1 (exact)
        object.__setattr__(self, "_mean", np.zeros(f) if self.mean is None else self.mean)
        object.__setattr__(self, "_scale", np.ones(f) if self.scale is None else self.scale)
        # the whole exponent -gamma (z.z + sv.sv - 2 z.sv) as one product: [z, 1, z.z] (F + 2)
        # against [2 gamma sv, -gamma sv.sv, -gamma]
        s_n = self.support_vectors.shape[0]
        aug = np.empty((s_n, f + 2))
        aug[:, :f] = (2.0 * self.gamma) * self.support_vectors
        aug[:, f] = -self.gamma * self.sv_sq
        aug[:, f + 1] = -self.gamma
        object.__setattr__(self, "_sv_aug", aug)
        pc = self.pair_coef
        object.__setattr__(
            self, "_pair_coef",
            pair_coefficients(self.dual_coef, self.class_slices) if pc is None else pc,
        )  # fmt: skip
        # the one-row path: n_pairs contiguous dot products (a row vector times the (S,
        # n_pairs) matrix walks it with a stride, 4x slower at S = 2600, measured)
        object.__setattr__(self, "_pair_coef_t", np.ascontiguousarray(self._pair_coef.T))

    @property
    def block_rows(self) -> int:
        """Rows per block of the batch evaluation (kernel block of about :data:`BLOCK_BYTES`)."""
        return max(16, BLOCK_BYTES // (8 * max(self.support_vectors.shape[0], 1)))

    def ovo(self, X: np.ndarray) -> np.ndarray:
        """libsvm's one-vs-one decision values (M, n_pairs), intercepts included.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` raw (unstandardised) rows.

        Returns
        -------
        ndarray
            ``(M, n_pairs)``.
        """
        z, k = self._buffers(min(X.shape[0], self.block_rows))
        out = np.empty((X.shape[0], self.intercept.size))
        for s in range(0, X.shape[0], self.block_rows):
            e = min(s + self.block_rows, X.shape[0])
            out[s:e] = self._ovo_block(X[s:e], z, k) + self.intercept
        return out

    def decision(self, X: np.ndarray) -> np.ndarray:
        """scikit-learn's ``SVC.decision_function``.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` raw (unstandardised) rows.

        Returns
        -------
        ndarray
            ``(M, n_cls)``, or ``(M,)`` for 2 classes.
        """
        dec = self.ovo(X)
        n_cls = len(self.class_slices)
        if n_cls == 2:
            return -dec[:, 0]
        return ovr_decision(dec, n_cls)

    def _buffers(self, rows: int) -> tuple[np.ndarray, np.ndarray]:
        # per call (hence per thread): the augmented rows and the kernel block
        return np.empty((rows, self._sv_aug.shape[1])), np.empty((rows, self._sv_aug.shape[0]))

    def _ovo_block(self, X: np.ndarray, zbuf: np.ndarray, kbuf: np.ndarray) -> np.ndarray:
        """One-vs-one decision values (m, n_pairs) without the intercepts of a block of m
        rows, in the given buffers (zbuf (>= m, F + 2), kbuf (>= m, S))."""
        m, f = X.shape
        z = zbuf[:m]
        np.subtract(X, self._mean, out=z[:, :f])
        np.divide(z[:, :f], self._scale, out=z[:, :f])
        z[:, f] = 1.0
        np.einsum("ij,ij->i", z[:, :f], z[:, :f], out=z[:, f + 1])
        k = kbuf[:m]
        np.matmul(z, self._sv_aug.T, out=k)
        np.exp(k, out=k)
        return k @ self._pair_coef

    def proba_into(self, X: np.ndarray, out: np.ndarray, add: bool = False) -> None:
        """``_CalibratedClassifier.predict_proba`` of this fold written into ``out``, block by
        block.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` raw rows.
        out : ndarray
            ``(M, K)`` the output.
        add : bool, default=False
            Add to ``out`` instead of writing it.
        """
        rows = self.block_rows
        z, k = self._buffers(min(X.shape[0], rows))
        tmp = np.empty((min(X.shape[0], rows), self.n_classes))
        for s in range(0, X.shape[0], rows):
            e = min(s + rows, X.shape[0])
            dec = self._ovo_block(X[s:e], z, k)
            dst = tmp[: e - s] if add else out[s:e]
            _ovo_proba(
                dec, self.intercept, len(self.class_slices), self.calib_a, self.calib_b,
                self.pos, dst,
            )  # fmt: skip
            if add:
                out[s:e] += dst

    def proba(self, X: np.ndarray) -> np.ndarray:
        """``_CalibratedClassifier.predict_proba`` (M, K) of this fold.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` raw rows.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        if X.shape[0] == 1:
            # one row (online): the kernel row as one matrix-vector product and NumPy's
            # vectorised exp (faster than a compiled scalar loop, measured), then one
            # compiled call for the pairs and the calibration
            f = X.shape[1]
            z = np.empty(f + 2)
            np.subtract(X[0], self._mean, out=z[:f])
            np.divide(z[:f], self._scale, out=z[:f])
            z[f] = 1.0
            z[f + 1] = z[:f] @ z[:f]
            k = self._sv_aug @ z
            np.exp(k, out=k)
            out = np.empty((1, self.n_classes))
            _row_proba(
                self._pair_coef_t @ k, self.intercept, len(self.class_slices), self.calib_a,
                self.calib_b, self.pos, out[0],
            )  # fmt: skip
            return out
        out = np.empty((X.shape[0], self.n_classes))
        self.proba_into(X, out)
        return out


def pair_coefficients(
    dual_coef: np.ndarray, class_slices: tuple[tuple[int, int], ...]
) -> np.ndarray:
    """libsvm's dual coefficients (n_cls - 1, S) as an (S, n_pairs) matrix whose column p is
    pair p = (i, j) (i < j, in libsvm's order): class i's support vectors weighted by their
    coefficients in row j - 1, class j's by theirs in row i, every other support vector 0, so
    that the kernel rows times it are the pairs' decision values (without intercepts).

    Parameters
    ----------
    dual_coef : ndarray
        ``(n_cls - 1, S)`` libsvm's dual coefficients.
    class_slices : tuple of (int, int)
        ``(start, stop)`` of each class's support vectors.

    Returns
    -------
    ndarray
        ``(S, n_pairs)``.
    """
    n_cls = len(class_slices)
    out = np.zeros((dual_coef.shape[1], n_cls * (n_cls - 1) // 2))
    p = 0
    for i in range(n_cls):
        for j in range(i + 1, n_cls):
            a, b = class_slices[i]
            out[a:b, p] = dual_coef[j - 1, a:b]
            a, b = class_slices[j]
            out[a:b, p] = dual_coef[i, a:b]
            p += 1
    return out


@njit(cache=True, nogil=True)
def _ovo_proba(dec, intercept, n_cls, a, b, pos, out):  # pragma: no cover
    """Calibrated probabilities ``out`` (m, K) of one-vs-one decision values ``dec`` (m,
    n_pairs) without the intercepts, row by row (:func:`_row_proba`)."""
    for r in range(dec.shape[0]):
        _row_proba(dec[r], intercept, n_cls, a, b, pos, out[r])


@njit(cache=True, nogil=True)
def _row_proba(dec, intercept, n_cls, a, b, pos, out):  # pragma: no cover
    """One row: decision values ``dec + intercept`` (n_pairs,) -> scikit-learn's
    ``decision_function`` (negated for two classes, else :func:`ovr_decision`'s votes plus
    squashed confidences) -> the sigmoid calibrators ``expit(-(a d + b))`` in the columns
    ``pos`` -> ``CalibratedClassifierCV``'s normalisation, into ``out`` (K,)."""
    n_out = out.size
    for c in range(n_out):
        out[c] = 0.0
    if n_cls == 2:
        pred = np.empty(1)
        pred[0] = -(dec[0] + intercept[0])
    else:
        votes = np.zeros(n_cls)
        conf = np.zeros(n_cls)
        p = 0
        for i in range(n_cls):
            for j in range(i + 1, n_cls):
                d = dec[p] + intercept[p]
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
    plus the summed confidences mapped monotonically into (-1/3, 1/3) to break ties.

    Parameters
    ----------
    dec : ndarray
        ``(M, n_pairs)`` one-vs-one decision values.
    n_classes : int
        Number of classes.

    Returns
    -------
    ndarray
        ``(M, n_classes)``.
    """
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


def reduce_fold(fold: SVMFold, budget: int, *, ridge: float = 1e-8, seed: int = 0) -> SVMFold:
    """A reduced-set approximation of one fold with ``budget`` kernel centres.

    The centres are the k-means centres of the (standardised) support vectors; the weights
    from kernel rows to the pairs' decision values are the ridge least-squares fit of the
    exact decision values (intercepts excluded) at the support vectors themselves (where the
    decision boundary is), ``(K^T K + ridge tr(K^T K)/m I) B = K^T D`` with K the (S, m)
    kernel between support vectors and centres. Standardisation, intercepts and calibrators
    are the fold's own. A fold with at most ``budget`` support vectors is returned as it is.

    Parameters
    ----------
    fold : SVMFold
        The exact fold.
    budget : int
        Kernel centres.
    ridge : float, default=1e-8
        The ridge, relative to ``tr(K^T K) / m``.
    seed : int, default=0
        Seed of the k-means.

    Returns
    -------
    SVMFold
        The reduced fold.
    """
    from sklearn.cluster import KMeans

    sv = fold.support_vectors
    if sv.shape[0] <= budget:
        return fold
    centres = KMeans(budget, n_init=1, random_state=seed, max_iter=50).fit(sv).cluster_centers_
    centres = np.ascontiguousarray(centres, dtype=np.float64)
    c_sq = np.einsum("ij,ij->i", centres, centres)
    raw = sv * fold._scale + fold._mean  # the rows whose decision values are fitted
    target = fold.ovo(raw) - fold.intercept  # (S, n_pairs)
    d2 = fold.sv_sq[:, None] + c_sq[None, :] - 2.0 * (sv @ centres.T)
    k = np.exp(-fold.gamma * np.maximum(d2, 0.0))
    gram = k.T @ k
    gram[np.diag_indices_from(gram)] += ridge * np.trace(gram) / budget
    coef = np.linalg.solve(gram, k.T @ target)
    return SVMFold(
        support_vectors=centres,
        sv_sq=c_sq,
        dual_coef=np.zeros((max(len(fold.class_slices) - 1, 1), budget)),
        intercept=fold.intercept,
        gamma=fold.gamma,
        class_slices=fold.class_slices,
        mean=fold.mean,
        scale=fold.scale,
        calib_a=fold.calib_a,
        calib_b=fold.calib_b,
        pos=fold.pos,
        n_classes=fold.n_classes,
        pair_coef=np.ascontiguousarray(coef),
    )


@dataclass(frozen=True)
class CalibratedSVCRuntime:
    """A fitted :class:`~placelab.models.CalibratedSVC` as arrays: the mean of its folds'
    calibrated probabilities (one fold with ``ensemble=False``).

    Attributes
    ----------
    folds : tuple of SVMFold
        The calibration folds.
    n_features : int
        F, the number of input columns.
    """

    folds: tuple[SVMFold, ...]
    n_features: int
    _reduced: dict[int, CalibratedSVCRuntime] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def reduced(self, budget: int) -> CalibratedSVCRuntime:
        """This runtime with every fold reduced to ``budget`` centres (:func:`reduce_fold`),
        built once per budget.

        Parameters
        ----------
        budget : int
            Kernel centres per fold.

        Returns
        -------
        CalibratedSVCRuntime
            The reduced runtime.
        """
        rt = self._reduced.get(budget)
        if rt is None:
            rt = CalibratedSVCRuntime(
                tuple(reduce_fold(f, budget) for f in self.folds), self.n_features
            )
            self._reduced[budget] = rt
        return rt

    def predict_proba(self, X: np.ndarray, n_jobs: int | None = None) -> np.ndarray:
        """Probabilities (M, K) of rows X, in blocks of rows; within :class:`reduced_set`, by
        its approximation.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows (float64, finite: not checked here).
        n_jobs : int or None, default=None
            Threads (None: the :func:`batch_jobs` setting, else 1).

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        budget = _BUDGET.get()
        if budget is not None and any(f.support_vectors.shape[0] > budget for f in self.folds):
            return self.reduced(budget).predict_proba(X, n_jobs)
        X = np.asarray(X, dtype=np.float64)
        if X.shape[0] == 1:
            return self._proba(X)
        jobs = resolve_jobs(_JOBS.get() if n_jobs is None else n_jobs)
        jobs = max(1, min(jobs, X.shape[0] // MIN_ROWS_PER_JOB))
        out = np.empty((X.shape[0], self.folds[0].n_classes))
        # One BLAS thread: the products are small, and on a loaded machine OpenBLAS's threads
        # made the batch 10x slower (measured, docs/models.md); threads of our own split rows.
        with _blas_controller().limit(limits=1, user_api="blas"):
            if jobs == 1:
                self._fill(X, out)
            else:
                edges = np.linspace(0, X.shape[0], jobs + 1).astype(np.int64)
                with ThreadPoolExecutor(jobs) as pool:
                    done = [
                        pool.submit(self._fill, X[a:b], out[a:b])
                        for a, b in itertools.pairwise(edges)
                    ]
                    for d in done:
                        d.result()
        return out

    def _fill(self, X: np.ndarray, out: np.ndarray) -> None:
        # the folds' mean in the order scikit-learn sums them (f0 + f1 + ..., then / n)
        for i, f in enumerate(self.folds):
            f.proba_into(X, out, add=i > 0)
        if len(self.folds) > 1:
            out /= len(self.folds)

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
    """The runtime form of a fitted :class:`~placelab.models.CalibratedSVC`.

    Parameters
    ----------
    est : CalibratedSVC
        The fitted estimator.

    Returns
    -------
    CalibratedSVCRuntime or None
        None when a part of it is not compiled (isotonic calibration, a kernel other than
        RBF).
    """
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
    """:func:`compile_calibrated_svc` of a fitted CalibratedSVC, compiled once per fit.

    Parameters
    ----------
    est : CalibratedSVC
        The fitted estimator.

    Returns
    -------
    CalibratedSVCRuntime or None
        As :func:`compile_calibrated_svc`.
    """
    key = est.model_
    try:
        return _CACHE[key]
    except KeyError:
        rt = _CACHE[key] = compile_calibrated_svc(est)
        return rt


def compile_estimator(est: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``predict_proba`` of a fitted base classifier on validated float64 rows (M, F): the
    runtime form of an estimator with a ``runtime()`` (a compilable
    :class:`~placelab.models.CalibratedSVC`), the estimator's
    ``proba_rows`` where it has one (:class:`~placelab.models.BoostedTreesClassifier`), else
    its own ``predict_proba``.

    Parameters
    ----------
    est : Any
        A fitted base classifier.

    Returns
    -------
    callable
        ``(M, F) rows -> (M, K)`` probabilities.
    """
    # by what the estimator offers, not its class: base.py (CalibratedSVC) builds on this
    # module, so importing it here would close an import cycle
    runtime = getattr(est, "runtime", None)
    if callable(runtime):
        rt = runtime()
        if rt is not None:
            return rt.predict_proba
    # a member with a path for validated rows (the boosted trees: no per-call validation)
    fast = getattr(est, "proba_rows", None)
    if callable(fast):
        return lambda X: fast(np.ascontiguousarray(X, dtype=np.float64))
    return est.predict_proba


@dataclass(frozen=True)
class MixtureRuntime:
    """The static mixture ``sum_i w_i p_i`` (eq. 1) of a fitted mixture model, each base
    classifier on its feature subset, columns aligned with the model's ``classes_``.

    Attributes
    ----------
    parts : tuple of (callable, ndarray, ndarray or None)
        Per base classifier: its probabilities of validated rows
        (:func:`compile_estimator`), its feature columns and the positions of its classes
        among the model's (None: the same classes).
    weights : ndarray
        ``(n,)`` the mixture weights.
    n_classes : int
        K.
    """

    parts: tuple[tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, np.ndarray | None], ...]
    weights: np.ndarray
    n_classes: int

    def mixture(self, X: np.ndarray) -> np.ndarray:
        """Mixture (M, K) of validated float64 rows X (M, F).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` validated float64 rows.

        Returns
        -------
        ndarray
            ``(M, K)``.
        """
        out = np.zeros((X.shape[0], self.n_classes))
        for (fn, idx, pos), w in zip(self.parts, self.weights, strict=True):
            p = fn(X[:, idx])
            if pos is None:
                out += w * p
            else:
                out[:, pos] += w * p
        return out


def compile_mixture(model: Any) -> MixtureRuntime:
    """The runtime mixture of a fitted :class:`~placelab.models.dbmm.MixtureModel`.

    Parameters
    ----------
    model : MixtureModel
        The fitted model.

    Returns
    -------
    MixtureRuntime
        Its base classifiers' runtime forms and weights.
    """
    classes = np.asarray(model.classes_)
    parts = []
    for name, est in zip(model.names_, model.estimators_, strict=True):
        est_classes = np.asarray(est.classes_)
        same = len(est_classes) == len(classes) and np.array_equal(est_classes, classes)
        pos = None if same else np.searchsorted(classes, est_classes)
        parts.append((compile_estimator(est), np.asarray(model.feature_indices_[name]), pos))
    return MixtureRuntime(tuple(parts), np.asarray(model.weights_, dtype=np.float64), len(classes))


__all__ = [
    "BLOCK_BYTES",
    "CalibratedSVCRuntime",
    "MixtureRuntime",
    "SVMFold",
    "batch_jobs",
    "cached_runtime",
    "compile_calibrated_svc",
    "compile_estimator",
    "compile_mixture",
    "ovr_decision",
    "pair_coefficients",
    "reduce_fold",
    "reduced_set",
    "resolve_jobs",
]
