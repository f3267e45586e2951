"""Validation of a classifier on its own labelled scans: folds that keep runs together, runs
cut at unlabelled stretches, and the out-of-fold score (refitting per fold, or the decisions a
model made out of fold while fitting)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.errors import ClassifierError
from placelab.classifier.estimators import fit_estimator, proba_for
from placelab.classifier.records import Validation
from placelab.models import capabilities_of


def labelled_segments(runs: ArrayLike, labelled: ArrayLike) -> NDArray[np.int64]:
    """Run codes (M,) of the labelled stretches of each run; -1 for unlabelled rows.

    Leaving unlabelled scans out of a temporal fit must not join the scans on either side of
    the gap into one sequence: each contiguous labelled stretch of a run (in stored order)
    gets its own code. Runs may be interleaved in the input.

    Parameters
    ----------
    runs : ArrayLike
        ``(M,)`` the run of each row.
    labelled : ArrayLike
        ``(M,)`` bool, which rows are labelled.

    Returns
    -------
    NDArray[np.int64]
        ``(M,)`` segment codes, -1 for unlabelled rows.
    """
    r = np.asarray(runs)
    keep = np.asarray(labelled, dtype=bool)
    if r.shape != keep.shape or r.ndim != 1:
        raise ClassifierError(f"runs {r.shape} and labelled mask {keep.shape} must be (M,) alike")
    out = np.full(r.shape[0], -1, dtype=np.int64)
    next_code = 0
    for run in dict.fromkeys(r.tolist()):
        idx = np.flatnonzero(r == run)
        k = keep[idx]
        # a new segment starts at every labelled row whose predecessor in the run is unlabelled
        start = k & np.concatenate([[True], ~k[:-1]])
        seg = np.cumsum(start) - 1 + next_code
        out[idx[k]] = seg[k]
        next_code += int(start.sum())
    return out


def validation_folds(runs: ArrayLike, labelled: ArrayLike) -> tuple[NDArray[np.int64], str]:
    """Fold of every labelled scan (-1 for unlabelled ones) and the protocol in words.

    With two or more runs the folds group whole runs (scikit-learn's ``GroupKFold`` with
    ``min(3, n_runs)`` folds), so a scan is never scored by a model that saw its run. With one
    run its labelled scans are cut into 3 contiguous blocks (in stored order), each a fold.

    Parameters
    ----------
    runs : ArrayLike
        ``(M,)`` the run of each scan.
    labelled : ArrayLike
        ``(M,)`` bool, which scans are labelled.

    Returns
    -------
    folds : NDArray[np.int64]
        ``(M,)`` the fold of every labelled scan, -1 for unlabelled ones.
    protocol : str
        How the folds were formed, in words.

    Raises
    ------
    ClassifierError
        For one run with fewer than 3 labelled scans.
    """
    from sklearn.model_selection import GroupKFold

    r = np.asarray(runs).astype(str)
    keep = np.asarray(labelled, dtype=bool)
    folds = np.full(r.shape[0], -1, dtype=np.int64)
    idx = np.flatnonzero(keep)
    names = list(dict.fromkeys(r[idx].tolist()))
    if len(names) >= 2:
        k = min(3, len(names))
        for f, (_, test) in enumerate(GroupKFold(n_splits=k).split(idx, groups=r[idx])):
            folds[idx[test]] = f
        return folds, f"GroupKFold over runs, {k} folds ({len(names)} runs)"
    if idx.size < 3:
        raise ClassifierError(f"{idx.size} labelled scan(s): too few for 3 validation folds")
    for f, block in enumerate(np.array_split(idx, 3)):
        folds[block] = f
    return folds, "one run: 3 contiguous blocks of its scans, each held out in turn"


def own_out_of_fold(est: Any, y: NDArray[np.str_]) -> Validation | None:
    """The validation score from the out-of-fold decisions an estimator made while fitting
    (the learned DBMM's :class:`~placelab.models.OutOfFold` over its own folds).

    Parameters
    ----------
    est : Any
        The fitted estimator.
    y : NDArray[np.str_]
        ``(M,)`` the class names of its training rows.

    Returns
    -------
    Validation or None
        The score, or None when the estimator makes no out-of-fold decisions (or they do
        not match ``y``'s rows).
    """
    if not capabilities_of(est).out_of_fold:
        return None
    oof = est.out_of_fold()
    if len(oof.decisions) != len(y):
        return None
    classes = [str(c) for c in np.asarray(est.classes_).tolist()]
    pred = np.asarray(classes, dtype=str)[oof.decisions]
    return Validation.from_predictions(
        oof.describe(), y[oof.scored].astype(str).tolist(), pred[oof.scored].tolist(), classes
    )


def out_of_fold(
    make_estimator: Any,
    X: NDArray[np.float64],
    names: NDArray[np.str_],
    runs: NDArray[Any],
    labelled: NDArray[np.bool_],
    sample_weight: NDArray[np.float64] | None = None,
) -> Validation:
    """Out-of-fold score of the labelled scans: for each fold of :func:`validation_folds`, a
    fresh estimator is fitted on the other folds and predicts this one; each side's runs are
    split where scans are missing (:func:`labelled_segments`), so no transition joins scans
    that were not neighbours. The score counts every scan once.

    Parameters
    ----------
    make_estimator : callable
        ``make_estimator() -> (estimator, name)``: a fresh unfitted estimator and its name
        (for the error messages).
    X : NDArray[np.float64]
        ``(M, F)`` features.
    names : NDArray[np.str_]
        ``(M,)`` class names.
    runs : NDArray[Any]
        ``(M,)`` the run of each scan.
    labelled : NDArray[np.bool_]
        ``(M,)`` which scans are labelled (only they are fitted and scored).
    sample_weight : NDArray[np.float64] or None, default=None
        ``(M,)``: the training folds' weights are passed to each fit.

    Returns
    -------
    Validation
        The out-of-fold score.

    Raises
    ------
    ClassifierError
        When the other folds of a fold hold fewer than two classes, or a fit or prediction
        fails.
    """
    folds, protocol = validation_folds(runs, labelled)
    classes = sorted(set(names[labelled].tolist()))
    pred = np.empty(names.shape[0], dtype=object)
    for f in range(int(folds.max()) + 1):
        train, test = (folds >= 0) & (folds != f), folds == f
        if len(set(names[train].tolist())) < 2:
            raise ClassifierError(
                f"validation fold {f + 1} ({protocol}): the other folds hold fewer than two "
                f"classes; give more runs"
            )
        est, model_name = make_estimator()
        seg_train = labelled_segments(runs, train)[train]
        seg_test = labelled_segments(runs, test)[test]
        try:
            fit_estimator(
                est, X[train], names[train], seg_train, np.asarray(runs)[train],
                sample_weight=None if sample_weight is None else sample_weight[train],
            )  # fmt: skip
            fn = est.predict_proba
            raw = fn(X[test], runs=seg_test) if capabilities_of(est).runs else fn(X[test])
        except ValueError as exc:
            raise ClassifierError(
                f"validation fold {f + 1} ({protocol}): {model_name} failed: {exc}"
            ) from exc
        if capabilities_of(est).decision_rule:  # the model's own (the learned DBMM's offsets)
            pred[test] = np.asarray(est.decide(np.asarray(raw))).astype(str)
        else:
            p = proba_for(raw, np.asarray(est.classes_).astype(str), classes)
            pred[test] = np.asarray(classes)[np.argmax(p, axis=1)]
    sel = folds >= 0
    return Validation.from_predictions(
        protocol, names[sel].tolist(), pred[sel].astype(str).tolist(), classes
    )
