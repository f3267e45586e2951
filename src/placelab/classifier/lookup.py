"""A base classifier on a map lookup: the class a segmented map gives at the scan's pose.

:class:`MapLookupClassifier` reads the one-hot columns of a per-scan lookup (which class of the
segmented map lies at the scan's pose; all zeros where the lookup found none) and predicts the
true class through a confusion learned by counting, ``P(y = k | lookup = l)``, with Dirichlet
smoothing. As a member of the learned DBMM (``[(name, estimator, column indices), ...]``) its
weight is learned out of fold like the others', so the mixture trusts the map as much as it
earned on the training rows (``placelab.mapping.fused`` builds such a model).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from placelab.classifier.errors import ClassifierError


def lookup_one_hot(names: ArrayLike, lookup_classes: Sequence[str]) -> NDArray[np.float64]:
    """One-hot columns ``(M, L)`` of per-scan lookup classes, in ``lookup_classes`` order.

    Parameters
    ----------
    names : ArrayLike
        ``(M,)``: the lookup's class per scan, ``""`` where it found none (that row is all
        zeros). A name outside ``lookup_classes`` is an error.
    lookup_classes : sequence of str
        The L column classes (distinct, non-empty names).

    Returns
    -------
    NDArray[np.float64]
        ``(M, L)`` one-hot rows.
    """
    arr = np.asarray(names, dtype=str)
    classes = list(lookup_classes)
    if len(set(classes)) != len(classes) or "" in classes:
        raise ClassifierError(f"lookup_classes {classes}: expected distinct non-empty names")
    bad = sorted(set(arr.tolist()) - set(classes) - {""})
    if bad:
        raise ClassifierError(
            f"map lookup classes {bad} are not among the lookup columns {classes}"
        )
    out = np.zeros((arr.shape[0], len(classes)))
    for j, c in enumerate(classes):
        out[arr == c, j] = 1.0
    return out


class MapLookupClassifier(ClassifierMixin, BaseEstimator):
    """The true class given the map lookup's class: a smoothed, counted confusion.

    Parameters
    ----------
    lookup_classes : sequence of str, default=()
        The class of each input column (the one-hot lookup of :func:`lookup_one_hot`).
    smoothing : float, default=1.0
        Dirichlet pseudo-count added to every cell of the confusion counts (> 0, so that no
        class is ever impossible: a lookup is wrong where the segmentation is).

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        The true classes of the training rows.
    confusion_ : ndarray, shape (L + 1, K)
        ``P(y = classes_[k] | lookup = lookup_classes[l])``, rows sum to 1; the last row is for
        scans the lookup found no class for.
    """

    def __init__(self, lookup_classes: Sequence[str] = (), smoothing: float = 1.0) -> None:
        self.lookup_classes = lookup_classes
        self.smoothing = smoothing

    def _rows(self, X: ArrayLike) -> NDArray[np.int64]:
        x = np.asarray(X, dtype=np.float64)
        n = len(self.lookup_classes)
        if x.ndim != 2 or x.shape[1] != n:
            raise ClassifierError(
                f"MapLookupClassifier: expected {n} one-hot lookup columns "
                f"({list(self.lookup_classes)}), got an array of shape {x.shape}"
            )
        if not np.isin(x, (0.0, 1.0)).all() or (x.sum(axis=1) > 1).any():
            raise ClassifierError(
                "MapLookupClassifier: expected one-hot rows (0/1, at most one 1 per row)"
            )
        hit = x.sum(axis=1) > 0
        return np.where(hit, np.argmax(x, axis=1), n).astype(np.int64)

    def fit(
        self, X: ArrayLike, y: ArrayLike, sample_weight: ArrayLike | None = None
    ) -> MapLookupClassifier:
        """Count the confusion of lookup ``X`` (M, L) against the true classes ``y`` (M,).

        Parameters
        ----------
        X : ArrayLike
            ``(M, L)`` one-hot lookup rows (at most one 1 per row).
        y : ArrayLike
            ``(M,)`` true classes.
        sample_weight : ArrayLike or None, default=None
            ``(M,)`` finite weights >= 0: each row counted that many times (default 1).

        Returns
        -------
        MapLookupClassifier
            ``self``.
        """
        s = self.smoothing
        if isinstance(s, bool) or not isinstance(s, int | float) or not (np.isfinite(s) and s > 0):
            raise ClassifierError(f"smoothing must be a number > 0, got {s!r}")
        rows = self._rows(X)
        yy = np.asarray(y)
        if yy.shape != (rows.shape[0],):
            raise ClassifierError(f"y: expected shape ({rows.shape[0]},), got {yy.shape}")
        w = np.ones(len(yy)) if sample_weight is None else np.asarray(sample_weight, float)
        if w.shape != yy.shape or not (np.isfinite(w).all() and (w >= 0).all()):
            raise ClassifierError("sample_weight: expected one finite weight >= 0 per row")
        self.classes_, codes = np.unique(yy, return_inverse=True)
        counts = np.full((len(self.lookup_classes) + 1, len(self.classes_)), float(s))
        np.add.at(counts, (rows, codes), w)
        self.confusion_ = counts / counts.sum(axis=1, keepdims=True)
        return self

    def predict_proba(self, X: ArrayLike) -> NDArray[np.float64]:
        """``(M, K)`` posteriors, columns in :attr:`classes_` order.

        Parameters
        ----------
        X : ArrayLike
            ``(M, L)`` one-hot lookup rows.

        Returns
        -------
        NDArray[np.float64]
            ``(M, K)`` rows of :attr:`confusion_`.
        """
        check_is_fitted(self, "confusion_")
        return np.asarray(self.confusion_[self._rows(X)], dtype=np.float64)

    def predict(self, X: ArrayLike) -> NDArray[np.str_]:
        """The most probable class per row.

        Parameters
        ----------
        X : ArrayLike
            ``(M, L)`` one-hot lookup rows.

        Returns
        -------
        NDArray[np.str_]
            ``(M,)`` class names.
        """
        return np.asarray(self.classes_[np.argmax(self.predict_proba(X), axis=1)])
