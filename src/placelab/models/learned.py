"""The learned DBMM (``../shared/spec/dbmm.md``, "Beyond the seed"): DBMM's structure with every
part learned out of fold from the training runs.

Structure kept from DBMM: base classifiers on their own feature subsets, a weighted static
mixture (eq. 1), a causal temporal term that never crosses runs, a posterior per scan. Learned
instead of fixed by hand, all from the same out-of-fold predictions of the base classifiers
(each base classifier is fitted k times on folds + once on all rows, as for DBMM's entropies):

1. weights minimising the out-of-fold log loss of the mixture (softmax parametrisation);
2. a forward filter ``post_t ∝ l_t^tau * (A^T post_{t-1})`` with the mixture as a scaled
   likelihood ``l_t = m_t / prior``, transitions ``A`` counted from the training label
   sequences with Dirichlet smoothing, and a tempering exponent ``tau`` in (0, 1] that minimises
   the log loss of the filtered out-of-fold posteriors (consecutive scans are strongly
   correlated, so the raw product of likelihoods is overconfident), tau being the exponent at
   the training runs' mean step and sparser scans discounted less (``temper_per="metre"``);
3. per-class additive offsets on the log posterior, tuned on the filtered out-of-fold
   posteriors to maximise the average F-measure, applied by ``predict`` only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from numba import njit
from scipy.optimize import minimize, minimize_scalar
from sklearn.model_selection import GroupKFold
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from placelab.models.base import validate_params
from placelab.models.capabilities import Capabilities, OutOfFold
from placelab.models.dbmm import EstimatorSpec, ForwardFilterModel
from placelab.models.errors import ModelError
from placelab.models.fusion import (
    PROB_FLOOR,
    _check_mixture,
    by_run,
    check_transmat,
    check_weights,
    count_transitions,
    entropy_weights,
    hmm_forward,
    mean_entropy,
    mix,
    per_row,
    run_codes,
    step_tempering,
    step_transmats,
    transition_generator,
)

LEARNED_WEIGHTINGS = ("logloss", "entropy", "uniform", "fixed")
TRANSITIONS = ("learned", "none")
DECISIONS = ("fbar", "argmax")
TEMPERINGS = ("fbar", "logloss")
TEMPER_PER = ("metre", "scan")

#: Exponents tried by ``tempering="fbar"``.
TAU_GRID = np.round(np.arange(0.1, 1.01, 0.1), 2)

#: Offsets tried per class by the coordinate search of the F-bar decision (log units). At most
#: a factor e on a class's odds: the offsets correct the calibration of the filtered posteriors
#: for the F-bar objective; larger ones (up to -3.4 with the earlier -4..4 grid on a two-run
#: simulated building) override the classifiers, do well on held-out simulated runs only and
#: cost up to 19 F-bar points on the real Intel log (docs/results.md).
OFFSET_GRID = np.linspace(-1.0, 1.0, 11)


# ---- the parts, on plain arrays (tested without classifiers) ----------------------------------
def logloss_weights(
    probas: Sequence[np.ndarray], y_idx: np.ndarray, sample_weight: np.ndarray | None = None
) -> np.ndarray:
    """Simplex weights (n,) minimising ``mean_t -log sum_i w_i p_i(y_t | x_t)``.

    Softmax parametrisation (``w = softmax(theta)``, theta_0 fixed at 0), L-BFGS on the
    analytic gradient; the log loss of a mixture is convex in ``w``, so the optimum is global.

    Parameters
    ----------
    probas : sequence of ndarray
        n arrays (M, K) of out-of-fold probabilities.
    y_idx : ndarray
        ``(M,)`` true class indices.
    sample_weight : ndarray or None, default=None
        ``(M,)``: the mean over rows is weighted by them (None: plain mean).

    Returns
    -------
    ndarray
        ``(n,)`` weights summing to 1 (``[1.0]`` for one array).
    """
    n = len(probas)
    if n == 1:
        return np.ones(1)
    # p_true[t, i] = p_i(y_t | x_t)
    p_true = np.stack([p[np.arange(y_idx.size), y_idx] for p in probas], axis=1)
    rw = (
        np.full(y_idx.size, 1.0 / y_idx.size)
        if sample_weight is None
        else np.asarray(sample_weight, dtype=np.float64) / np.sum(sample_weight)
    )

    def loss(theta_free: np.ndarray) -> tuple[float, np.ndarray]:
        theta = np.concatenate([[0.0], theta_free])
        w = np.exp(theta - theta.max())
        w /= w.sum()
        q = np.maximum(p_true @ w, PROB_FLOOR)
        value = float(-np.dot(rw, np.log(q)))
        # d/dw_i = -mean p_i / q; chain rule through the softmax
        g_w = -(rw @ (p_true / q[:, None]))
        g_theta = w * (g_w - np.dot(w, g_w))
        return value, g_theta[1:]

    res = minimize(loss, np.zeros(n - 1), jac=True, method="L-BFGS-B")
    theta = np.concatenate([[0.0], res.x])
    w = np.exp(theta - theta.max())
    return w / w.sum()


def weighted_transitions(
    y_idx: np.ndarray, codes: np.ndarray, k: int, smoothing: float, sample_weight: np.ndarray
) -> np.ndarray:
    """:func:`count_transitions` with each transition counted as the weight of the row it
    leads into (a row of weight w counts as w rows; unit weights give the same matrix).

    Parameters
    ----------
    y_idx, codes, k, smoothing
        As for :func:`count_transitions`.
    sample_weight : ndarray
        ``(M,)`` row weights.

    Returns
    -------
    ndarray
        ``(K, K)`` row-stochastic matrix.
    """
    order = np.argsort(codes, kind="stable")
    same = codes[order][1:] == codes[order][:-1]
    prev, nxt = y_idx[order][:-1][same], y_idx[order][1:][same]
    counts = np.full((k, k), float(smoothing))
    np.add.at(counts, (prev, nxt), np.asarray(sample_weight, dtype=np.float64)[order][1:][same])
    totals = counts.sum(axis=1, keepdims=True)
    return np.where(totals > 0, counts / np.where(totals > 0, totals, 1.0), 1.0 / k)


def _transitions(
    y_idx: np.ndarray, codes: np.ndarray, k: int, smoothing: float, w: np.ndarray | None
) -> np.ndarray:
    if w is None:
        return count_transitions(y_idx, codes, k, smoothing)
    return weighted_transitions(y_idx, codes, k, smoothing, w)


def static_transitions(prior: np.ndarray) -> np.ndarray:
    """The "no temporal term" transition matrix: every row is ``prior``, so ``A^T post = prior``
    and the filter returns the mixture itself (``(m / prior) * prior``).

    Parameters
    ----------
    prior : ndarray
        ``(K,)`` class prior.

    Returns
    -------
    ndarray
        ``(K, K)``.
    """
    return np.tile(np.asarray(prior, dtype=np.float64), (prior.size, 1))


def scaled_likelihood(
    mixture: np.ndarray, prior: np.ndarray, tau: float | np.ndarray
) -> np.ndarray:
    """``(m / prior) ** tau`` (M, K): the mixture as a tempered scaled likelihood.

    Parameters
    ----------
    mixture : ndarray
        ``(M, K)`` mixture ``m``.
    prior : ndarray
        ``(K,)`` class prior.
    tau : float or ndarray
        A number or one exponent per row (M,) (:func:`~placelab.models.fusion.step_tempering`).

    Returns
    -------
    ndarray
        ``(M, K)``.
    """
    t = np.asarray(tau, dtype=np.float64)
    return (mixture / np.maximum(prior, PROB_FLOOR)) ** (t[:, None] if t.ndim == 1 else t)


def macro_f(
    y_idx: np.ndarray, pred: np.ndarray, k: int, sample_weight: np.ndarray | None = None
) -> float:
    """Average F-measure (fraction, not percent) over the classes present in ``y_idx``.

    Parameters
    ----------
    y_idx : ndarray
        ``(M,)`` true class indices.
    pred : ndarray
        ``(M,)`` predicted class indices.
    k : int
        Number of classes K.
    sample_weight : ndarray or None, default=None
        ``(M,)``: every row counts as that many (weighted true/predicted counts).

    Returns
    -------
    float
        F-bar as a fraction.
    """
    w = None if sample_weight is None else np.asarray(sample_weight, dtype=np.float64)
    hit = pred == y_idx
    tp = np.bincount(y_idx[hit], None if w is None else w[hit], minlength=k).astype(np.float64)
    n_true = np.bincount(y_idx, w, minlength=k).astype(np.float64)
    n_pred = np.bincount(pred, w, minlength=k).astype(np.float64)
    present = n_true > 0
    denom = n_true + n_pred
    f = np.where(denom > 0, 2.0 * tp / np.where(denom > 0, denom, 1.0), 0.0)
    return float(f[present].mean())


def fbar_offsets(
    proba: np.ndarray, y_idx: np.ndarray, n_passes: int = 3, grid: np.ndarray = OFFSET_GRID,
    sample_weight: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """Per-class additive offsets (K,) on ``log proba`` maximising the average F-measure of
    ``argmax(log proba + offsets)`` against ``y_idx``: coordinate search over ``grid``, a few
    passes, ties kept at the smaller ``|offset|`` (no change without a gain).

    Parameters
    ----------
    proba : ndarray
        ``(M, K)`` posteriors.
    y_idx : ndarray
        ``(M,)`` true class indices.
    n_passes : int, default=3
        Most passes over the classes (fewer when a pass changes nothing).
    grid : ndarray, default=OFFSET_GRID
        Offsets tried per class (log units; -1..1 in steps of 0.2).
    sample_weight : ndarray or None, default=None
        ``(M,)``: F-measures weighted as in :func:`macro_f`.

    Returns
    -------
    ndarray
        ``(K,)`` offsets (log units).
    """
    k = proba.shape[1]
    logp = np.log(np.maximum(proba, 1e-300))
    w = (
        np.ones(y_idx.size)
        if sample_weight is None
        else np.ascontiguousarray(sample_weight, dtype=np.float64)
    )
    b = np.zeros(k)
    best = macro_f(y_idx, np.argmax(logp, axis=1), k, sample_weight)
    order = np.argsort(np.abs(grid), kind="stable")
    for _ in range(n_passes):
        changed = False
        for c in range(k):
            # with the other offsets fixed, row t predicts c iff logp_c + v beats the best
            # other class, so each candidate v costs one comparison instead of an arg-max
            shifted = logp + b
            shifted[:, c] = -np.inf
            other = np.argmax(shifted, axis=1)
            other_val = shifted[np.arange(other.size), other]
            first = c < other  # np.argmax keeps the first of tied classes
            cand = grid[order]
            # F-bar of every candidate in one compiled pass each (what macro_f gives for
            # the prediction below; a candidate's score does not depend on b[c])
            scores = _offset_scores(
                np.ascontiguousarray(logp[:, c]), other_val, other, first, y_idx, c, cand, k, w
            )
            for v, f in zip(cand, scores, strict=True):
                if v == b[c]:
                    continue
                if f > best + 1e-12:
                    best, b[c], changed = f, v, True
        if not changed:
            break
    return b


def shrink_offsets(
    proba: np.ndarray, y_idx: np.ndarray, offsets: np.ndarray, tolerance: float = 0.01,
    step: float = float(OFFSET_GRID[1] - OFFSET_GRID[0]), sample_weight: np.ndarray | None = None,
) -> np.ndarray:
    """The offsets (K,) moved towards 0 in ``step`` (log units) as long as the average
    F-measure of ``argmax(log proba + offsets)`` stays within ``tolerance`` (a fraction: 0.01
    = one F-bar point) of that of ``offsets``: the smallest offsets that do about as well.

    The F-bar surface of a few training runs is flat and noisy near its maximum, and offsets
    found there can be large (-3.4 on a two-run simulated building): fine on held-out
    simulated runs, harmful on real scans, whose posteriors differ. Among offsets within a
    point of the best, the smallest are the ones least specific to the training runs (the
    one-standard-error idea of model selection).

    Parameters
    ----------
    proba : ndarray
        ``(M, K)`` posteriors.
    y_idx : ndarray
        ``(M,)`` true class indices.
    offsets : ndarray
        ``(K,)`` the offsets to shrink (log units; :func:`fbar_offsets`).
    tolerance : float, default=0.01
        F-bar that may be given up, as a fraction (0.01 = one F-bar point).
    step : float, default=0.2
        Shrinking step (log units; the spacing of :data:`OFFSET_GRID`).
    sample_weight : ndarray or None, default=None
        ``(M,)``: F-measures weighted as in :func:`macro_f`.

    Returns
    -------
    ndarray
        ``(K,)`` shrunk offsets (rounded to 10 decimals).
    """
    k = proba.shape[1]
    logp = np.log(np.maximum(proba, 1e-300))
    b = np.asarray(offsets, dtype=np.float64).copy()
    floor = macro_f(y_idx, np.argmax(logp + b, axis=1), k, sample_weight) - float(tolerance)
    changed = True
    while changed:
        changed = False
        for c in np.argsort(-np.abs(b), kind="stable"):  # the largest offset first
            if abs(b[c]) < step / 2:
                b[c] = 0.0
                continue
            trial = b.copy()
            trial[c] -= np.sign(b[c]) * min(step, abs(b[c]))
            if macro_f(y_idx, np.argmax(logp + trial, axis=1), k, sample_weight) >= floor - 1e-12:
                b, changed = trial, True
    return np.round(b, 10)


@njit(cache=True)
def _offset_scores(logp_c, other_val, other, first, y_idx, c, cand, k, w):  # pragma: no cover
    """For each candidate offset v of ``cand``: the average F-measure (:func:`macro_f`, rows
    weighted by ``w``) of predicting class c where ``logp_c + v`` beats the best other class
    ``other_val`` (ties to the first class in index order, as ``np.argmax``), else
    ``other``."""
    m = logp_c.size
    n_true = np.zeros(k)
    for t in range(m):
        n_true[y_idx[t]] += w[t]
    out = np.empty(cand.size)
    tp = np.empty(k)
    n_pred = np.empty(k)
    for g in range(cand.size):
        tp[:] = 0.0
        n_pred[:] = 0.0
        v = cand[g]
        for t in range(m):
            val = logp_c[t] + v
            p = c if (val > other_val[t] or (val == other_val[t] and first[t])) else other[t]
            n_pred[p] += w[t]
            if p == y_idx[t]:
                tp[p] += w[t]
        total = 0.0
        n_present = 0
        for j in range(k):
            if n_true[j] > 0:
                denom = n_true[j] + n_pred[j]
                total += 2.0 * tp[j] / denom
                n_present += 1
        out[g] = total / n_present
    return out


@njit(cache=True)
def _backward(emission, transmats, starts):  # pragma: no cover
    """Normalised backward messages (M, K) of the forward-backward smoother, per run;
    ``transmats[t]`` (K, K) is the matrix from row t-1 into row t."""
    m, k_cls = emission.shape
    beta = np.empty((m, k_cls))
    for t in range(m - 1, -1, -1):
        last = t == m - 1 or starts[t + 1]
        if last:
            for c in range(k_cls):
                beta[t, c] = 1.0
            continue
        total = 0.0
        for j in range(k_cls):
            acc = 0.0
            for c in range(k_cls):
                acc += transmats[t + 1, j, c] * max(emission[t + 1, c], 1e-12) * beta[t + 1, c]
            beta[t, j] = acc
            total += acc
        for j in range(k_cls):
            beta[t, j] /= total
    return beta


def forward_backward(
    emission: np.ndarray, transmat: np.ndarray, init: np.ndarray, runs: object = None
) -> np.ndarray:
    """Smoothed (non-causal) posteriors (M, K): ``P(c_t | all scans of the run)``, the forward
    filter of :func:`hmm_forward` times the normalised backward messages, per run.

    Parameters
    ----------
    emission : ndarray
        ``(M, K)`` (scaled) likelihoods.
    transmat : ndarray
        ``(K, K)``, or ``(M, K, K)`` with row t's matrix into row t.
    init : ndarray
        ``(K,)`` the initial distribution.
    runs : array_like or None, default=None
        ``(M,)`` each row's run (None: one run); rows of a run in array order.

    Returns
    -------
    ndarray
        ``(M, K)`` rows that sum to 1.
    """
    forward = hmm_forward(emission, transmat, init, runs)
    e = _check_mixture(emission)
    codes = run_codes(runs, e.shape[0])
    order, starts = by_run(codes)
    trans = check_transmat(transmat, e.shape[0], e.shape[1])
    beta = _backward(np.ascontiguousarray(e[order]), per_row(trans, order), starts)
    out = np.empty_like(beta)
    out[order] = beta
    post = forward * out
    return post / post.sum(axis=1, keepdims=True)


def oof_groups(
    codes: np.ndarray, n_folds: int, segments: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """Groups and folds (both (M,)) of the out-of-fold split.

    With >= 2 runs the groups are the runs and the folds ``GroupKFold(min(n_folds, n_runs))``
    (as DBMM's out-of-fold entropies, so both fit the base classifiers as often). One run is
    cut into ``n_folds * segments`` contiguous segments, dealt to the folds in turn (segment i
    to fold ``i % n_folds``): held-out data keep their time order within a segment (the filter runs
    over each held-out segment as over a run), unlike a shuffled split of one run, and each
    fold's training part still covers the whole drive (with ``segments=1``: one contiguous
    block per fold, the harder "unseen part of the building" estimate).

    Parameters
    ----------
    codes : ndarray
        ``(M,)`` integer run codes (0..n_runs - 1).
    n_folds : int
        Number of folds.
    segments : int, default=8
        Segments per fold for a single run.

    Returns
    -------
    groups, folds : ndarray
        ``(M,)`` each row's group and fold.
    """
    n_runs = int(codes.max()) + 1
    if n_runs >= 2:
        groups = codes.copy()
        folds = np.empty_like(codes)
        dummy = np.zeros((codes.size, 1))
        splitter = GroupKFold(n_splits=min(n_folds, n_runs))
        for f, (_, te) in enumerate(splitter.split(dummy, groups=groups)):
            folds[te] = f
        return groups, folds
    per_run = n_folds * max(int(segments), 1)
    groups = np.empty_like(codes)
    folds = np.empty_like(codes)
    n_seg = min(per_run, codes.size)
    seg = (np.arange(codes.size) * n_seg) // max(codes.size, 1)
    groups[:] = seg
    folds[:] = seg % n_folds
    return groups, folds


# ---- the estimator -----------------------------------------------------------------------------
class LearnedDBMMClassifier(ForwardFilterModel):
    """DBMM with learned weights, a learned transition-aware filter and an F-bar decision.

    Parameters
    ----------
    estimators : sequence of (str, estimator, feature subset)
        ``[(name, estimator, feature_subset), ...]`` as for :class:`DBMMClassifier` (the
        base set; the preset uses SVM-B, SVM-P and SVM-B+P).
    weighting : {"logloss", "entropy", "uniform", "fixed"}, default="logloss"
        ``"logloss"`` (default: weights minimising the out-of-fold log loss of the mixture),
        ``"entropy"`` (DBMM's eq. 4/5 on the same out-of-fold probabilities), ``"uniform"``
        or ``"fixed"`` (``weights``).
    weights : sequence of float or None, default=None
        The n weights for ``"fixed"``.
    transitions : {"learned", "none"}, default="learned"
        ``"learned"`` (default): forward filter ``post_t ∝ (m_t / prior)^tau * (A^T
        post_{t-1})``, ``post_0 ∝ (m_0 / prior)^tau * prior``, with ``A`` counted from
        consecutive training labels within runs; ``"none"``: no temporal term (the posterior
        is the static mixture).
    transition_smoothing : float, default=1.0
        Dirichlet pseudo-count added to every cell of the transition counts (>= 0).
    tempering : {"fbar", "logloss"} or float, default="fbar"
        How the likelihood exponent tau is learned from the filtered out-of-fold posteriors:
        ``"fbar"`` (default): tau in {0.1, 0.2, ..., 1} with the best average F-measure after
        the decision (offsets tuned for each tau); ``"logloss"``: tau in [0.02, 1] minimising
        their log loss (best calibrated posteriors); a number in (0, 1] fixes tau (1: no
        tempering). Unused with ``transitions="none"``.
    temper_per : {"metre", "scan"}, default="metre"
        ``"metre"`` (default): tau is the exponent of a scan the training runs' mean step
        after the previous one, and a scan ``d`` metres on, ``d`` above that step, gets
        ``1 - (1 - tau) ** (d / step)`` (shorter steps keep tau;
        :func:`~placelab.models.fusion.step_tempering`: scans further apart share less, so
        their evidence is discounted less), in the fit and when applied, as the transitions
        follow the metres; ``"scan"``: the same tau for every scan, whatever the
        spacing (models saved before this parameter existed). Needs ``steps`` at fit (else
        per scan).
    decision : {"fbar", "argmax"}, default="fbar"
        ``"fbar"`` (default): ``predict`` takes ``argmax(log post + offsets_)`` with per-class
        offsets tuned on the filtered out-of-fold posteriors for the average F-measure;
        ``"argmax"``: plain arg-max. ``predict_proba`` never includes the offsets.
    cv : int or CV splitter, default=5
        Out-of-fold folds (int >= 2) or a splitter (``split(X, y, groups=runs)``). With an int:
        ``GroupKFold(min(cv, n_runs))`` over the runs when fit gets >= 2 runs (as DBMM), else
        contiguous segments of the one run dealt to ``cv`` folds in turn (:func:`oof_groups`).
    oof_segments : int, default=8
        Segments per fold for a single run (default 8: the run is cut into 40 segments,
        segment i held out in fold i % 5); 1 gives one contiguous block per fold.
    random_state : int or None, default=None
        Accepted for the common interface (the folds are deterministic); base classifiers
        carry their own seeds.
    n_jobs : int or None, default=None
        joblib workers for the base fits and the folds.

    Attributes
    ----------
    classes_ : ndarray
        ``(K,)`` the class labels.
    weights_ : ndarray
        ``(n,)`` the mixture weights.
    entropies_ : ndarray
        ``(n,)`` mean out-of-fold entropies (nats).
    estimators_ : list of estimator
        The base classifiers fitted on all rows.
    named_estimators_ : dict
        The same by name.
    feature_indices_ : dict
        The columns of each base classifier, by name.
    class_prior_ : ndarray
        ``(K,)`` class frequencies of the training rows.
    transmat_ : ndarray
        ``(K, K)`` transition matrix per scan.
    startprob_ : ndarray
        ``(K,)`` distribution at a run's start.
    tau_ : float
        The tempering exponent.
    offsets_ : ndarray
        ``(K,)`` log-space decision offsets (zeros with ``decision="argmax"``).
    oof_scores_ : dict
        Out-of-fold figures (log loss of the mixture and of the filter, F-bar of the filter
        with arg-max and with the offsets).
    """

    _own_params = (
        "weighting", "weights", "transitions", "transition_smoothing", "tempering", "temper_per",
        "decision", "cv", "oof_segments", "random_state", "n_jobs",
    )
    #: What a model saved before ``temper_per`` existed does (its file has no such attribute).
    temper_per: str = "scan"

    def __init__(
        self,
        estimators: Sequence[EstimatorSpec],
        *,
        weighting: str = "logloss",
        weights: Sequence[float] | None = None,
        transitions: str = "learned",
        transition_smoothing: float = 1.0,
        tempering: str | float = "fbar",
        temper_per: str = "metre",
        decision: str = "fbar",
        cv: int | Any = 5,
        oof_segments: int = 8,
        random_state: int | None = None,
        n_jobs: int | None = None,
    ) -> None:
        self.estimators = estimators
        self.weighting = weighting
        self.weights = weights
        self.transitions = transitions
        self.transition_smoothing = transition_smoothing
        self.tempering = tempering
        self.temper_per = temper_per
        self.decision = decision
        self.cv = cv
        self.oof_segments = oof_segments
        self.random_state = random_state
        self.n_jobs = n_jobs

    # ---- validation ------------------------------------------------------------------------
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "estimators": [list, tuple],
        "weighting": [StrOptions(set(LEARNED_WEIGHTINGS))],
        "weights": ["array-like", None],
        "transitions": [StrOptions(set(TRANSITIONS))],
        "transition_smoothing": [Interval(Real, 0, None, closed="left")],
        "tempering": [StrOptions(set(TEMPERINGS)), Interval(Real, 0, 1, closed="right")],
        "temper_per": [StrOptions(set(TEMPER_PER))],
        "decision": [StrOptions(set(DECISIONS))],
        "cv": ["cv_object"],
        "oof_segments": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
        "n_jobs": [Integral, None],
    }

    def placelab_capabilities(self) -> Capabilities:
        """Those of the forward filter, plus drives, the smoother and out-of-fold decisions."""
        return replace(super().placelab_capabilities(), drives=True, smooth=True, out_of_fold=True)

    def _check_params(self) -> None:
        validate_params(self)
        if self.weighting != "fixed" and self.weights is not None:
            raise ModelError(f'weights are only used with weighting="fixed", got {self.weights!r}')
        if not np.isfinite(float(self.transition_smoothing)):
            raise ModelError(
                f"transition_smoothing must be a finite number >= 0, got "
                f"{self.transition_smoothing!r}"
            )

    def _folds(self, X: np.ndarray, y: np.ndarray, codes: np.ndarray) -> tuple[list, np.ndarray]:
        """Out-of-fold splits and the pseudo-run of every row for filtering held-out data."""
        cv = self.cv
        if hasattr(cv, "split"):
            return list(cv.split(X, y, codes)), codes
        if isinstance(cv, bool) or not isinstance(cv, int | np.integer) or cv < 2:
            raise ModelError(f"cv must be an int >= 2 or a CV splitter, got {cv!r}")
        n_rows = X.shape[0]
        if n_rows < 2:
            raise ModelError(f"out-of-fold learning needs at least 2 rows, got {n_rows}")
        seg = self.oof_segments
        if isinstance(seg, bool) or not isinstance(seg, int | np.integer) or seg < 1:
            raise ModelError(f"oof_segments must be an int >= 1, got {seg!r}")
        groups, folds = oof_groups(codes, int(min(cv, n_rows)), int(seg))
        rows = np.arange(n_rows)
        splits = [(rows[folds != f], rows[folds == f]) for f in np.unique(folds)]
        return splits, groups

    # ---- fitting ---------------------------------------------------------------------------
    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        runs: object = None,
        drives: object = None,
        steps: object = None,
        sample_weight: np.ndarray | None = None,
    ) -> LearnedDBMMClassifier:
        """Fit on X (M, F), labels y (M,) and the run of each row.

        Each base classifier is fitted once per fold and once on all rows.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        y : ndarray
            ``(M,)`` labels.
        runs : array_like or None, default=None
            ``(M,)`` the run of each row (None: one run in row order).
        drives : array_like or None, default=None
            ``(M,)``: what the out-of-fold split keeps together, when it is not the runs: a
            drive cut into runs at unlabelled stretches (``PlaceClassifier`` cuts at them, so
            that no transition bridges a gap) is still one drive, and holding out whole
            pieces of it (a room visited once) would leave classes out of a fold's training
            part. The filter over held-out rows still restarts at every run.
        steps : array_like or None, default=None
            ``(M,)``: metres driven into each row since the previous row of its run (NaN:
            unknown). With them the transitions are per metre (:meth:`transition_matrices`): a
            log with another scan spacing than the training runs (most real logs keep a scan
            every 0.5-1 m) is filtered with the transitions of its own spacing; the
            out-of-fold tempering and offsets are tuned with the same per-row transitions.
        sample_weight : ndarray or None, default=None
            ``(M,)``, > 0: a row of weight w counts as w rows everywhere the fit counts rows:
            the base classifiers' fits (on all rows and on every fold; each SVM weighs its
            rows, thinned ones by the weight they stand for), the log-loss mixture weights, the
            class prior (the filter's scaled likelihood and start), the transition counts
            (each transition by the row it leads into) and the F-bar of the tempering and the
            decision offsets. Not weighted: the folds themselves (by drive, as without
            weights), the mean entropies of ``weighting="entropy"`` (DBMM's own definition)
            and the mean metres between scans of the per-metre transitions.

        Returns
        -------
        LearnedDBMMClassifier
            ``self``.
        """
        self._check_params()
        data = self._prepare(X, y, runs, sample_weight)
        X, codes, sw = data.X, data.codes, data.sample_weight
        if drives is None:
            splits, pseudo = self._folds(X, data.y, codes)
        else:
            splits, pseudo = self._folds(X, data.y, run_codes(drives, X.shape[0]))
            # held-out rows are filtered as runs: restart at fold pieces and at runs alike
            pseudo = pseudo * (int(codes.max()) + 1) + codes
        oof = self._fit_members(data, splits)
        counts = np.bincount(data.y_idx, sw, minlength=len(self.classes_)).astype(np.float64)
        self.class_prior_ = counts / counts.sum()
        self.startprob_ = self.class_prior_.copy()
        step_arr = None if steps is None else np.asarray(steps, dtype=np.float64)
        if step_arr is not None and step_arr.shape != (X.shape[0],):
            raise ModelError(
                f"steps must have shape ({X.shape[0]},) like the rows of X, got {step_arr.shape}"
            )
        self._learn(oof, data.y_idx, codes, splits, pseudo, step_arr, sw)
        return self

    def _learn(
        self,
        oof: list[np.ndarray],
        y_idx: np.ndarray,
        codes: np.ndarray,
        splits: list,
        groups: np.ndarray,
        steps: np.ndarray | None = None,
        sw: np.ndarray | None = None,
    ) -> None:
        """Weights, transitions, tempering and offsets from the out-of-fold probabilities
        (every objective and count weighted by the rows' ``sw`` (M,) when given)."""
        k = len(self.classes_)
        n = len(oof)
        # Rows whose class is absent from the training part of their fold (a hall seen in one
        # contiguous block only) cannot be predicted by any base classifier; they are filtered
        # in sequence but left out of every objective, where they would only add a constant
        # floor to the log loss and hide the offsets' effect on the learnable classes.
        ok = np.ones(y_idx.size, dtype=bool)
        for tr, te in splits:
            ok[te] = np.isin(y_idx[te], np.unique(y_idx[tr]))
        if not ok.any():
            ok[:] = True
        y_ok = y_idx[ok]
        w_ok = None if sw is None else sw[ok]
        self.entropies_ = np.array([mean_entropy(p) for p in oof])
        if self.weighting == "logloss":
            self.weights_ = logloss_weights([p[ok] for p in oof], y_ok, w_ok)
        elif self.weighting == "entropy":
            self.weights_ = entropy_weights(self.entropies_)
        elif self.weighting == "fixed":
            self.weights_ = check_weights(self.weights, n)
        else:
            self.weights_ = np.full(n, 1.0 / n)
        m_oof = mix(oof, self.weights_)
        smooth = float(self.transition_smoothing)
        if self.transitions == "learned":
            self.transmat_ = _transitions(y_idx, codes, k, smooth, sw)
        else:
            self.transmat_ = static_transitions(self.class_prior_)
        self._fit_steps(steps if self.transitions == "learned" else None, codes)
        # Filtered out-of-fold posteriors for a given tau: each held-out block is filtered as
        # a run, with transitions counted on the training part of its fold only (per metre
        # like the final model's when it has steps).
        fold_trans: list[np.ndarray] = []
        for tr, te in splits:
            if self.transitions != "learned":
                fold_trans.append(self.transmat_)
                continue
            a = _transitions(y_idx[tr], groups[tr], k, smooth, None if sw is None else sw[tr])
            g = None if self.step_length_ is None else transition_generator(a, self.step_length_)
            fold_trans.append(a if g is None or steps is None else step_transmats(g, steps[te], a))

        def filtered(tau: float) -> np.ndarray:
            post = np.zeros_like(m_oof)
            emit = scaled_likelihood(m_oof, self.class_prior_, self._taus(tau, steps, m_oof))
            for (_, te), trans in zip(splits, fold_trans, strict=True):
                post[te] = hmm_forward(emit[te], trans, self.startprob_, groups[te])
            return post

        def nll(p: np.ndarray) -> float:
            q = p[ok][np.arange(y_ok.size), y_ok]
            return float(-np.average(np.log(np.maximum(q, PROB_FLOOR)), weights=w_ok))

        if self.transitions == "none":
            self.tau_ = 1.0
        elif self.tempering == "fbar":
            # the exponent whose filtered out-of-fold posteriors, after their own offsets (or
            # arg-max), give the best F-bar; ties keep the larger tau (less tempering)
            best = -1.0
            for tau in TAU_GRID[::-1]:
                p = filtered(float(tau))[ok]
                off = (
                    fbar_offsets(p, y_ok, sample_weight=w_ok)
                    if self.decision == "fbar"
                    else np.zeros(k)
                )
                f = macro_f(y_ok, np.argmax(np.log(np.maximum(p, 1e-300)) + off, axis=1), k, w_ok)
                if f > best + 1e-12:
                    best, self.tau_ = f, float(tau)
        elif self.tempering == "logloss":
            res = minimize_scalar(
                lambda t: nll(filtered(float(t))),
                bounds=(0.02, 1.0),
                method="bounded",
                options={"xatol": 1e-3},
            )
            self.tau_ = float(res.x)
        else:
            self.tau_ = float(self.tempering)
        post = filtered(self.tau_)
        if self.decision == "fbar":
            self.offsets_ = shrink_offsets(
                post[ok],
                y_ok,
                fbar_offsets(post[ok], y_ok, sample_weight=w_ok),
                sample_weight=w_ok,
            )
        else:
            self.offsets_ = np.zeros(k)
        # What the model decides for each training row out of fold: a validation score for
        # free (PlaceClassifier.fit uses it instead of refitting the whole model per fold)
        self.oof_decisions_ = np.argmax(
            np.log(np.maximum(post, 1e-300)) + self.offsets_, axis=1
        ).astype(np.int64)
        self.oof_scored_ = ok
        self.oof_splits_ = len(splits)
        self.oof_by_run_ = bool(len(np.unique(codes)) >= 2)
        logp = np.log(np.maximum(post[ok], 1e-300))
        self.oof_scores_ = {
            "mixture_logloss": nll(m_oof),
            "filter_logloss": nll(post),
            "fbar_argmax": 100.0 * macro_f(y_ok, np.argmax(logp, axis=1), k, w_ok),
            "fbar_offsets": 100.0 * macro_f(y_ok, np.argmax(logp + self.offsets_, axis=1), k, w_ok),
            "rows_scored": float(ok.sum()),
        }

    def out_of_fold(self) -> OutOfFold:
        """The decisions the fit made for its training rows out of fold, and how (what it
        fitted on them: the weights, transitions, tempering and, with ``decision="fbar"``,
        the offsets)."""
        check_is_fitted(self, "oof_decisions_")
        fitted = ["weights", "transitions", "tempering"] + ["offsets"] * (self.decision == "fbar")
        return OutOfFold(
            decisions=np.asarray(self.oof_decisions_, dtype=np.int64),
            scored=np.asarray(self.oof_scored_, dtype=bool),
            n_splits=int(self.oof_splits_),
            by_run=bool(self.oof_by_run_),
            fitted_on=tuple(fitted),
        )

    # ---- outputs ---------------------------------------------------------------------------
    def _taus(self, tau: float, steps: object, mixture: np.ndarray) -> float | np.ndarray:
        """The exponent of every row (M,) of ``mixture`` (:attr:`temper_per`), or one number."""
        if self.temper_per != "metre" or steps is None or self.step_length_ is None:
            return tau
        return step_tempering(tau, steps, self.step_length_, mixture.shape[0])

    def _emission(self, mixture: np.ndarray, steps: object = None) -> np.ndarray:
        return scaled_likelihood(mixture, self.class_prior_, self._taus(self.tau_, steps, mixture))

    def predict_proba(
        self, X: np.ndarray, runs: object = None, *, smooth: bool = False, steps: object = None
    ) -> np.ndarray:
        """Calibrated posterior (M, K) of every row, without the decision offsets.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : array_like or None, default=None
            ``(M,)`` each row's run (None: one run in row order).
        smooth : bool, default=False
            False: the causal forward filter (row t depends only on rows <= t of its run;
            what the online filter gives). True: the NON-causal forward-backward smoother,
            each row conditioned on its whole run, for offline labelling of recorded logs
            only.
        steps : array_like or None, default=None
            ``(M,)``: metres driven into each row (see :meth:`fit`).

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        m = self.mixture_proba(X)
        codes = run_codes(runs, m.shape[0])
        if smooth:
            trans = self.transition_matrices(steps)
            return forward_backward(self._emission(m, steps), trans, self.startprob_, codes)
        return self._filter(m, codes, steps)

    def smooth_proba(self, X: np.ndarray, runs: object = None, steps: object = None) -> np.ndarray:
        """Non-causal smoothed posterior (M, K): ``predict_proba(X, runs, smooth=True)``.

        Parameters
        ----------
        X, runs, steps
            As for :meth:`predict_proba`.

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        return self.predict_proba(X, runs, smooth=True, steps=steps)

    def _decide(self, proba: np.ndarray) -> np.ndarray:
        logp = np.log(np.maximum(proba, 1e-300))
        return np.argmax(logp + self.offsets_, axis=-1)

    def predict(
        self, X: np.ndarray, runs: object = None, *, smooth: bool = False, steps: object = None
    ) -> np.ndarray:
        """Class (M,) of each row: ``argmax(log predict_proba + offsets_)``; with
        ``decision="argmax"`` the offsets are zero (plain arg-max).

        Parameters
        ----------
        X, runs, smooth, steps
            As for :meth:`predict_proba`.

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        check_is_fitted(self)
        p = self.predict_proba(X, runs, smooth=smooth, steps=steps)
        return self.classes_[self._decide(p)]


__all__ = [
    "LearnedDBMMClassifier",
    "count_transitions",
    "fbar_offsets",
    "forward_backward",
    "logloss_weights",
    "macro_f",
    "oof_groups",
    "shrink_offsets",
]
