"""How the classifier layer talks to an estimator: its decision rule, its columns in a given
class order, and a fit with the keyword arguments it declares it takes
(:func:`placelab.models.capabilities_of`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.errors import ClassifierError
from placelab.models import align_proba, capabilities_of


def decide_by_estimator(
    estimator: Any, proba: NDArray[np.float64], classes: NDArray[np.str_], perm: NDArray[Any]
) -> NDArray[np.str_]:
    """Class names (M,) for posteriors (M, K) in the sorted ``classes`` order: the estimator's
    own decision rule where it has one (``decide``: the learned DBMM's F-bar offsets), else
    the most probable class.

    Parameters
    ----------
    estimator : Any
        The fitted estimator.
    proba : NDArray[np.float64]
        ``(M, K)`` posteriors, columns in ``classes`` order.
    classes : NDArray[np.str_]
        ``(K,)`` sorted class names.
    perm : NDArray[Any]
        Sorts the estimator's columns into ``classes``.

    Returns
    -------
    NDArray[np.str_]
        ``(M,)`` class names.
    """
    if proba.ndim != 2 or proba.shape[1] != len(classes):
        raise ClassifierError(f"posteriors: expected shape (M, {len(classes)}), got {proba.shape}")
    if not capabilities_of(estimator).decision_rule:
        return classes[np.argmax(proba, axis=1)]
    # the estimator's columns are in its own class order: undo the sort of classes
    raw = np.empty_like(proba)
    raw[:, perm] = proba
    return np.asarray(estimator.decide(raw), dtype=str)


def proba_for(proba: ArrayLike, classes: ArrayLike, target: Sequence[str]) -> NDArray[np.float64]:
    """Columns of ``proba`` (M, k) over ``classes`` rearranged into (M, K) over ``target``;
    target classes the model does not know get 0.

    Parameters
    ----------
    proba : ArrayLike
        ``(M, k)`` probabilities.
    classes : ArrayLike
        ``(k,)`` the class names of its columns.
    target : sequence of str
        ``K`` class names, any order, a superset of ``classes``, no repeats.

    Returns
    -------
    NDArray[np.float64]
        ``(M, K)``, columns in ``target`` order.

    Raises
    ------
    ClassifierError
        For repeated target names or a class of ``classes`` missing from ``target``.
    """
    cls = np.asarray(classes).astype(str)
    tgt = np.asarray(list(target), dtype=str)
    order = np.argsort(tgt, kind="stable")
    sorted_tgt = tgt[order]
    if len(np.unique(sorted_tgt)) != len(sorted_tgt):
        raise ClassifierError(f"class list {tgt.tolist()} has repeated names")
    try:
        full = align_proba(np.asarray(proba), cls, sorted_tgt)
    except ValueError as exc:
        raise ClassifierError(
            f"the model's classes {cls.tolist()} are not all in {tgt.tolist()}"
        ) from exc
    out = np.empty_like(full)
    out[:, order] = full
    return out


def fit_estimator(
    est: Any,
    X: NDArray[np.float64],
    y: NDArray[np.str_],
    segments: NDArray[Any],
    runs: NDArray[Any],
    steps: NDArray[np.float64] | None = None,
    sample_weight: NDArray[np.float64] | None = None,
) -> None:
    """Fit ``est`` with the keyword arguments it declares it takes.

    Parameters
    ----------
    est : Any
        The unfitted estimator (fitted in place).
    X : NDArray[np.float64]
        ``(M, F)`` features.
    y : NDArray[np.str_]
        ``(M,)`` class names.
    segments : NDArray[Any]
        ``(M,)`` the runs cut at unlabelled gaps (no transition bridges one), passed as
        ``runs`` to an estimator that takes runs.
    runs : NDArray[Any]
        ``(M,)`` the input runs: an estimator that builds out-of-fold splits over drives
        (``drives``) keeps each input run together there.
    steps : NDArray[np.float64] or None, default=None
        ``(M,)`` metres driven into each row, for an estimator with ``steps`` (transitions
        per metre instead of per scan).
    sample_weight : NDArray[np.float64] or None, default=None
        ``(M,)``, passed as scikit-learn's ``sample_weight`` (an estimator without one is an
        error, never a silent unweighted fit).
    """
    can = capabilities_of(est)
    extra: dict[str, Any] = {}
    if sample_weight is not None:
        if not can.sample_weight:
            raise ClassifierError(
                f"{type(est).__name__} cannot take sample weights (its fit has no "
                f"sample_weight); train it without weights, or use a model that takes them "
                f"(dbmm-learned, dbmm, hmm, svm-b/p/bp, voting)"
            )
        extra["sample_weight"] = sample_weight
    if not can.runs:
        est.fit(X, y, **extra)
        return
    if can.drives:
        extra["drives"] = runs
    if steps is not None and can.steps:
        extra["steps"] = steps
    est.fit(X, y, runs=segments, **extra)
