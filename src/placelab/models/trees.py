"""Gradient-boosted trees as a base classifier, evaluated by a compact compiled kernel.

:class:`BoostedTreesClassifier` fits scikit-learn's ``HistGradientBoostingClassifier`` and
keeps only its trees, flattened into a few NumPy arrays (:class:`FlatTrees`). Two reasons:

* speed: scikit-learn's ``predict_proba`` costs ~0.5 ms per call for one row (validation,
  binning threads), beyond the online budget of 0.2 ms per scan; the flat trees evaluate one
  row in a few microseconds (a numba loop over the nodes);
* files: a model file then holds plain arrays, no private scikit-learn types to trust when
  loading (``placelab.models.persistence``).

The flat trees give the same probabilities as the fitted scikit-learn model (tested to 1e-9).

The boosting's fit runs on one OpenMP thread (:data:`FIT_THREADS`): scikit-learn's histogram
trees spin their OpenMP threads while they wait for each other, so with another process on one
of two cores a dbmm-learned fit on the default path's scans took 139 s instead of 79 s; on an
idle machine one thread costs 81 s against 70 s. The trees are the same bit for bit
(``benchmarks/bench_trees_threads.py``, docs/models.md).
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.utils.class_weight import compute_sample_weight
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import ThreadpoolController  # type: ignore[import-untyped]

from placelab.models.base import check_data, check_sample_weight
from placelab.models.errors import ModelError


@njit(cache=True)
def _raw_scores(
    X, feature, threshold, left, right, leaf, value, missing_left, roots, tree_class, baseline, out
):  # pragma: no cover
    """Raw scores (M, C) = baseline + the sum of every tree's leaf value for its class."""
    m = X.shape[0]
    n_trees = roots.size
    for i in range(m):
        for c in range(baseline.size):
            out[i, c] = baseline[c]
        for t in range(n_trees):
            node = roots[t]
            while not leaf[node]:
                x = X[i, feature[node]]
                if x != x:  # NaN: the side the training rows without a value went
                    node = left[node] if missing_left[node] else right[node]
                elif x <= threshold[node]:
                    node = left[node]
                else:
                    node = right[node]
            out[i, tree_class[t]] += value[node]


class FlatTrees:
    """The trees of a fitted ``HistGradientBoostingClassifier`` as flat arrays.

    Parameters
    ----------
    arrays : dict of str to ndarray
        The arrays below by name (:meth:`to_arrays`; what a model file stores).

    Attributes
    ----------
    feature, threshold, left, right, leaf, value, missing_left : ndarray, shape (n_nodes,)
        Every node of every tree; ``left``/``right`` are global node indices.
    roots, tree_class : ndarray, shape (n_trees,)
        Root node of each tree and the raw-score column it adds to.
    baseline : ndarray, shape (C,)
        Raw score before any tree (C = 1 for two classes, else the number of classes).
    """

    __slots__ = (
        "baseline",
        "feature",
        "leaf",
        "left",
        "missing_left",
        "right",
        "roots",
        "threshold",
        "tree_class",
        "value",
    )  # fmt: skip

    baseline: np.ndarray
    feature: np.ndarray
    left: np.ndarray
    leaf: np.ndarray
    missing_left: np.ndarray
    right: np.ndarray
    roots: np.ndarray
    threshold: np.ndarray
    tree_class: np.ndarray
    value: np.ndarray

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        for name in self.__slots__:
            setattr(self, name, np.ascontiguousarray(arrays[name]))

    @classmethod
    def from_sklearn(cls, est: HistGradientBoostingClassifier) -> FlatTrees:
        """Flatten a fitted model (reads its ``_predictors`` and ``_baseline_prediction``,
        present from scikit-learn 1.0 to at least 1.9).

        Parameters
        ----------
        est : HistGradientBoostingClassifier
            A fitted model without categorical splits.

        Returns
        -------
        FlatTrees
            Its trees.

        Raises
        ------
        ModelError
            When the trees cannot be read or have categorical splits.
        """
        try:
            predictors = est._predictors
            baseline = np.asarray(est._baseline_prediction, dtype=np.float64).ravel()
        except AttributeError as exc:  # a scikit-learn that stores its trees otherwise
            raise ModelError(
                f"cannot read the trees of this scikit-learn's HistGradientBoostingClassifier "
                f"({exc}); placelab reads _predictors / _baseline_prediction"
            ) from exc
        parts: dict[str, list[np.ndarray]] = {k: [] for k in cls.__slots__ if k != "baseline"}
        offset = 0
        for iteration in predictors:
            for c, tree in enumerate(iteration):
                nodes = tree.nodes
                if np.any(nodes["is_categorical"]):
                    raise ModelError("categorical splits are not supported by FlatTrees")
                parts["feature"].append(nodes["feature_idx"].astype(np.int64))
                parts["threshold"].append(nodes["num_threshold"].astype(np.float64))
                parts["left"].append(nodes["left"].astype(np.int64) + offset)
                parts["right"].append(nodes["right"].astype(np.int64) + offset)
                parts["leaf"].append(nodes["is_leaf"].astype(np.bool_))
                parts["value"].append(nodes["value"].astype(np.float64))
                parts["missing_left"].append(nodes["missing_go_to_left"].astype(np.bool_))
                parts["roots"].append(np.array([offset], dtype=np.int64))
                parts["tree_class"].append(np.array([c], dtype=np.int64))
                offset += nodes.shape[0]
        arrays = {k: np.concatenate(v) for k, v in parts.items()}
        arrays["baseline"] = baseline
        return cls(arrays)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The arrays by name (what a model file stores)."""
        return {name: getattr(self, name) for name in self.__slots__}

    def raw(self, X: np.ndarray) -> np.ndarray:
        """Raw scores (M, C) of float64 rows X (M, F).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` C-contiguous float64 rows.

        Returns
        -------
        ndarray
            ``(M, C)`` raw scores.
        """
        out = np.empty((X.shape[0], self.baseline.size))
        _raw_scores(
            X, self.feature, self.threshold, self.left, self.right, self.leaf, self.value,
            self.missing_left, self.roots, self.tree_class, self.baseline, out,
        )  # fmt: skip
        return out


#: OpenMP threads of the boosting's fit (the module docstring says why one; None: OpenMP's own
#: number, every core).
FIT_THREADS: int | None = 1


@functools.cache
def _openmp_controller() -> ThreadpoolController:
    # threadpoolctl comes with scikit-learn; one controller, built once (it inspects the loaded
    # libraries)
    return ThreadpoolController()


def raw_to_proba(raw: np.ndarray) -> np.ndarray:
    """Class probabilities (M, K) of raw scores (M, C): the logistic of one column for two
    classes, the softmax otherwise (as scikit-learn's log loss).

    Parameters
    ----------
    raw : ndarray
        ``(M, C)`` raw scores (C = 1 for two classes).

    Returns
    -------
    ndarray
        ``(M, K)`` probabilities.
    """
    if raw.shape[1] == 1:
        p1 = 1.0 / (1.0 + np.exp(-raw[:, 0]))
        return np.column_stack([1.0 - p1, p1])
    z = np.exp(raw - raw.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)


class BoostedTreesClassifier(ClassifierMixin, BaseEstimator):
    """Gradient boosting (scikit-learn's histogram trees, log loss) kept as flat trees.

    Parameters
    ----------
    max_iter : int, default=150
        As ``HistGradientBoostingClassifier`` (boosting rounds). This default and those of
        ``max_leaf_nodes``, ``min_samples_leaf`` and ``l2_regularization`` (150 rounds of at
        most 15 leaves, 40 rows per leaf, L2 1.0) are kept small: consecutive scans are
        nearly copies, so larger trees memorise a drive rather than a building.
    learning_rate : float, default=0.1
        As ``HistGradientBoostingClassifier``.
    max_leaf_nodes : int, default=15
        As ``HistGradientBoostingClassifier``.
    min_samples_leaf : int, default=40
        As ``HistGradientBoostingClassifier``.
    l2_regularization : float, default=1.0
        As ``HistGradientBoostingClassifier``.
    class_weight : dict, "balanced" or None, default=None
        None (every class as its rows count), ``"balanced"`` (each class's rows weighted
        inversely to its frequency, so a rare class such as doorways carries as much of the
        loss as a common one) or a dict class -> weight; multiplies ``sample_weight``.
    max_features : float, default=1.0
        Fraction of the features each split may consider (as ``HistGradientBoostingClassifier``;
        1.0: all of them).
    random_state : int or None, default=None
        Seed of the boosting (used only by its subsampling; fixed rounds, no early stopping).

    Attributes
    ----------
    classes_ : ndarray
        ``(K,)`` the training classes.
    n_features_in_ : int
        F, the number of input columns.
    trees_ : dict of ndarray
        The flat trees (:meth:`FlatTrees.to_arrays`).
    """

    def __init__(
        self,
        *,
        max_iter: int = 150,
        learning_rate: float = 0.1,
        max_leaf_nodes: int = 15,
        min_samples_leaf: int = 40,
        l2_regularization: float = 1.0,
        class_weight: dict | str | None = None,
        max_features: float = 1.0,
        random_state: int | None = None,
    ) -> None:
        self.max_iter = max_iter
        self.learning_rate = learning_rate
        self.max_leaf_nodes = max_leaf_nodes
        self.min_samples_leaf = min_samples_leaf
        self.l2_regularization = l2_regularization
        self.class_weight = class_weight
        self.max_features = max_features
        self.random_state = random_state

    def fit(
        self, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None = None
    ) -> BoostedTreesClassifier:
        """Fit on rows X (M, F) and labels y (M,).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.
        y : ndarray
            ``(M,)`` labels.
        sample_weight : ndarray or None, default=None
            ``(M,)`` > 0, each row counts as that many in the boosting's loss (None: every
            row once); multiplied by the weights of ``class_weight``.

        Returns
        -------
        BoostedTreesClassifier
            ``self``.
        """
        X, y = check_data(self, X, y)
        sample_weight = check_sample_weight(sample_weight, X.shape[0])
        check_classification_targets(y)
        if self.class_weight is not None:
            # as sample weights (the boosting's own class_weight does the same), so that they
            # combine with the caller's
            try:
                cw = compute_sample_weight(self.class_weight, y)
            except ValueError as exc:
                raise ModelError(
                    f"{type(self).__name__}: class_weight {self.class_weight!r}: {exc}"
                ) from exc
            sample_weight = cw if sample_weight is None else sample_weight * cw
        est = HistGradientBoostingClassifier(
            max_iter=self.max_iter, learning_rate=self.learning_rate,
            max_leaf_nodes=self.max_leaf_nodes, min_samples_leaf=self.min_samples_leaf,
            l2_regularization=self.l2_regularization, max_features=self.max_features,
            early_stopping=False, random_state=self.random_state,
        )  # fmt: skip
        try:
            with _openmp_controller().limit(limits=FIT_THREADS, user_api="openmp"):
                est.fit(X, y, sample_weight=sample_weight)
        except ValueError as exc:
            raise ModelError(f"{type(self).__name__}: {exc}") from exc
        self.classes_ = est.classes_
        self.trees_ = FlatTrees.from_sklearn(est).to_arrays()
        return self

    def _flat(self) -> FlatTrees:
        flat = getattr(self, "_flat_cache", None)
        # checked only when the cache is (re)built: this is the online filter's per-scan path
        if flat is None or flat.value is not getattr(self, "trees_", {}).get("value"):
            check_is_fitted(self)
            flat = FlatTrees(self.trees_)
            self._flat_cache = flat
        return flat

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Class probabilities (M, K) of rows X (M, F), columns in ``classes_`` order.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        check_is_fitted(self)
        X = check_data(self, X, reset=False)
        return self.proba_rows(np.ascontiguousarray(X, dtype=np.float64))

    def proba_rows(self, X: np.ndarray) -> np.ndarray:
        """:meth:`predict_proba` on rows the caller validated: the per-scan path of the online
        filter.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` C-contiguous float64 rows, validated by the caller.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        return raw_to_proba(self._flat().raw(X))

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Most probable class (M,) of every row.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("_flat_cache", None)  # rebuilt from trees_ on first use
        return state

    #: Parameters added after model files were first written, with the value such a file's
    #: trees were fitted with (so that get_params and clone work on a loaded older file).
    _ADDED_PARAMS: ClassVar[dict[str, Any]] = {"class_weight": None, "max_features": 1.0}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update({k: v for k, v in self._ADDED_PARAMS.items() if k not in state})
        self.__dict__.update(state)


__all__ = ["BoostedTreesClassifier", "FlatTrees", "raw_to_proba"]
