"""Base classifiers and their feature subsets.

``CalibratedSVC`` is the seed's base classifier: an RBF SVM on standardised inputs whose
decision values are calibrated into probabilities by ``CalibratedClassifierCV`` (Platt sigmoid
on internal cross-validation, like libsvm's ``-b 1``; ``SVC(probability=True)`` is deprecated
in scikit-learn 1.9). ``SubsetClassifier`` applies any classifier to a feature subset and is the
single-classifier baseline (``svm-b``, ``svm-p``, ``svm-bp``).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import StratifiedKFold
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.utils._param_validation import InvalidParameterError
from sklearn.utils.class_weight import compute_sample_weight
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from placelab.models.capabilities import Capabilities, capabilities_of
from placelab.models.errors import ModelError
from placelab.models.runtime import CalibratedSVCRuntime, cached_runtime

#: A feature subset: a name of placelab.features ("B", "P", "BP"), column indices, or None (all).
FeatureSubset = str | Sequence[int] | np.ndarray | None

#: Number of features of placelab.features; named subsets need at least this many columns
#: (``"C"`` and ``"BPC"`` also the clearance cues after them).
N_LASER_FEATURES = 50


def resolve_subset(subset: FeatureSubset, n_features: int) -> np.ndarray:
    """Column indices (int64, sorted as given) of ``subset`` for a matrix with ``n_features``.

    Parameters
    ----------
    subset : str, sequence of int, ndarray or None
        A named subset (``"B"``, ``"P"``, ``"BP"``, ...), which comes from
        :func:`placelab.features.subset_indices` and needs the 50 laser features; a list of
        indices, which works for any matrix; or None, which takes every column.
    n_features : int
        Number of columns of the matrix.

    Returns
    -------
    ndarray
        ``(k,)`` int64 column indices.

    Raises
    ------
    ModelError
        For an unknown name, a name whose columns ``X`` lacks, or indices outside
        ``0..n_features - 1``.
    """
    if subset is None:
        return np.arange(n_features, dtype=np.int64)
    if isinstance(subset, str):
        if n_features < N_LASER_FEATURES:
            raise ModelError(
                f"feature subset {subset!r} names columns of the {N_LASER_FEATURES} laser "
                f"features, "
                f"but X has {n_features} columns; give column indices instead"
            )
        # Imported here: models otherwise depends on NumPy matrices only (docs/architecture.md).
        from placelab.features import subset_indices

        try:
            named = np.asarray(subset_indices(subset, n_features), dtype=np.int64)
        except Exception as exc:  # the features package raises its own error class
            raise ModelError(str(exc)) from exc
        if named.max() >= n_features:
            raise ModelError(
                f"feature subset {subset!r} needs {named.max() + 1} columns (the 50 features "
                f"and the clearance cues: FeatureConfig(cues=True)), but X has {n_features}"
            )
        return named
    idx = np.asarray(subset)
    if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
        raise ModelError(
            f"feature subset must be a name or a non-empty list of ints, got {subset!r}"
        )
    if idx.min() < 0 or idx.max() >= n_features:
        raise ModelError(
            f"feature subset {idx.tolist()} has indices outside 0..{n_features - 1} (X has "
            f"{n_features} columns)"
        )
    return idx.astype(np.int64)


def align_proba(proba: np.ndarray, est_classes: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """Columns of ``proba`` (M, k) for ``est_classes`` placed into (M, K) columns of ``classes``
    (sorted); classes the estimator never saw get probability 0.

    Parameters
    ----------
    proba : ndarray
        ``(M, k)`` probabilities of an estimator.
    est_classes : ndarray
        ``(k,)`` the estimator's classes (the columns of ``proba``).
    classes : ndarray
        ``(K,)`` sorted classes of the output columns; must hold every one of ``est_classes``.

    Returns
    -------
    ndarray
        ``(M, K)`` float64.
    """
    if len(est_classes) == len(classes) and np.array_equal(est_classes, classes):
        return np.asarray(proba, dtype=np.float64)
    pos = np.searchsorted(classes, est_classes)
    if np.any(pos >= len(classes)) or not np.array_equal(classes[pos], est_classes):
        raise ModelError(f"estimator classes {est_classes.tolist()} not in {classes.tolist()}")
    out = np.zeros((proba.shape[0], len(classes)))
    out[:, pos] = proba
    return out


def check_data(est: BaseEstimator, X: object, *y: object, reset: bool = True):
    """scikit-learn's input validation (shapes, finite values, feature count against the
    fitted model; ``check_data(est, X, y)`` at fit), raising :class:`ModelError` (a ValueError,
    same message) so callers get a placelab error, e.g. "X has 39 features, but
    DBMMClassifier is expecting 50".

    Parameters
    ----------
    est : BaseEstimator
        The estimator validating its input.
    X : object
        The feature matrix.
    *y : object
        The labels, at fit.
    reset : bool, default=True
        True at fit (records the feature count), False when predicting (checks it).

    Returns
    -------
    ndarray or tuple of ndarray
        ``X``, or ``(X, y)``, validated.
    """
    try:
        return validate_data(est, X, *y, reset=reset)
    except ModelError:
        raise
    except ValueError as exc:
        raise ModelError(str(exc)) from exc


#: Solvers of :class:`CalibratedSVC`.
SOLVERS = ("exact", "subset", "auto")

#: How the subset solver sets the SVM's C (:class:`CalibratedSVC`, ``subset_c``).
SUBSET_C = ("same", "scaled")

#: Training rows of the subset solver and the threshold of ``solver="auto"``
#: (docs/models.md, "Fast training").
DEFAULT_MAX_SAMPLES = 5000


def thin_rows(y: np.ndarray, n: int) -> np.ndarray:
    """Indices of at most ``n`` rows spread evenly over the M rows of ``y`` (in row order),
    keeping at least one row of every class (a class thinned away entirely would vanish from
    ``classes_``).

    Parameters
    ----------
    y : ndarray
        ``(M,)`` labels.
    n : int
        Rows to keep (a few more when a class needs its first row added).

    Returns
    -------
    ndarray
        Sorted row indices.
    """
    m = y.shape[0]
    if m <= n:
        return np.arange(m)
    keep = np.unique(np.floor(np.arange(n) * (m / n)).astype(np.int64))
    present = np.unique(y[keep])
    missing = np.setdiff1d(np.unique(y), present)
    if missing.size:
        first = [int(np.flatnonzero(y == c)[0]) for c in missing]
        keep = np.unique(np.concatenate([keep, first]))
    return keep


def thin_weighted_rows(
    y: np.ndarray, sample_weight: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of at most ``n`` rows (about) of ``y`` spread evenly over the cumulative
    ``sample_weight`` (M,) (in row order) and the weight each kept row stands for: its own and
    that of the rows after it up to the next kept row.

    With unit weights the rows are those of :func:`thin_rows` and each kept row stands for
    about M / n rows (the factor of ``subset_c="scaled"``); a row heavier than the spacing
    (a real scan among many simulated ones) is always kept. Every class keeps a row.

    Parameters
    ----------
    y : ndarray
        ``(M,)`` labels.
    sample_weight : ndarray
        ``(M,)`` row weights (> 0).
    n : int
        Rows to keep (about).

    Returns
    -------
    keep : ndarray
        Sorted row indices.
    stands : ndarray
        The weight each kept row stands for.
    """
    w = np.asarray(sample_weight, dtype=np.float64)
    m = y.shape[0]
    if m <= n:
        return np.arange(m), w.copy()
    cum = np.cumsum(w)
    targets = np.arange(n) * (cum[-1] / n)
    keep = np.unique(np.minimum(np.searchsorted(cum, targets, side="right"), m - 1))
    missing = np.setdiff1d(np.unique(y), np.unique(y[keep]))
    if missing.size:
        first = [int(np.flatnonzero(y == c)[0]) for c in missing]
        keep = np.unique(np.concatenate([keep, first]))
    keep = np.unique(np.concatenate([[0], keep]))  # the rows before the first kept one
    # kept row j stands for rows keep[j] .. keep[j+1]-1
    stands = np.add.reduceat(w, keep)
    return keep, stands


def check_sample_weight(sample_weight: object, n_rows: int) -> np.ndarray | None:
    """``sample_weight`` as (M,) float64, or None.

    Parameters
    ----------
    sample_weight : array_like or None
        Per-row weights, or None (no weights).
    n_rows : int
        M, the number of rows of ``X``.

    Returns
    -------
    ndarray or None
        ``(M,)`` float64, or None when ``sample_weight`` is None.

    Raises
    ------
    ModelError
        Naming what was received unless it is M finite numbers > 0 (leave a row out instead
        of weighing it 0).
    """
    if sample_weight is None:
        return None
    try:
        w = np.asarray(sample_weight, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"sample_weight must be {n_rows} numbers, got {sample_weight!r}") from exc
    if w.shape != (n_rows,):
        raise ModelError(
            f"sample_weight must have shape ({n_rows},) like the rows of X, got {w.shape}"
        )
    bad = np.flatnonzero(~(np.isfinite(w) & (w > 0)))
    if bad.size:
        raise ModelError(
            f"sample_weight must be finite and > 0 (for a weight of zero, leave the row out: a "
            f"class whose rows all weigh zero cannot be learned); "
            f"rows {bad[:10].tolist()} have {w[bad[:10]].tolist()}"
        )
    return w


def takes_sample_weight(est: object) -> bool:
    """Whether ``est.fit`` takes ``sample_weight`` (a Pipeline has none of its own: its steps
    take ``<step>__sample_weight``, which a member cannot know).

    Parameters
    ----------
    est : object
        Any estimator.

    Returns
    -------
    bool
        Its :func:`capabilities_of` ``sample_weight``.
    """
    return capabilities_of(est).sample_weight


def validate_params(est: BaseEstimator) -> None:
    """Check ``est``'s parameters against its declared ``_parameter_constraints`` (as
    scikit-learn's estimators do at the top of ``fit``).

    Parameters
    ----------
    est : BaseEstimator
        An estimator with ``_parameter_constraints``.

    Raises
    ------
    ModelError
        Naming the parameter, what it must be and what it got.
    """
    try:
        est._validate_params()
    except InvalidParameterError as exc:
        raise ModelError(str(exc)) from exc


def fit_weighted(
    est: BaseEstimator, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None, name: str
) -> BaseEstimator:
    """``est.fit(X, y)``, with ``sample_weight`` when given.

    Parameters
    ----------
    est : BaseEstimator
        The estimator to fit (in place).
    X : ndarray
        ``(M, F)`` features.
    y : ndarray
        ``(M,)`` labels.
    sample_weight : ndarray or None
        ``(M,)`` row weights, or None.
    name : str
        The estimator's name in the error message.

    Returns
    -------
    BaseEstimator
        What ``est.fit`` returns.

    Raises
    ------
    ModelError
        Naming the estimator when weights are given and it cannot take them.
    """
    if sample_weight is None:
        return est.fit(X, y)
    if not takes_sample_weight(est):
        raise ModelError(
            f"{name} ({type(est).__name__}) cannot take sample weights (its fit has no "
            f"sample_weight); fit without weights or use a model whose members take them"
        )
    return est.fit(X, y, sample_weight=sample_weight)


class CalibratedSVC(ClassifierMixin, BaseEstimator):
    """RBF SVM with standardised inputs and calibrated probabilities (the seed's base classifier).

    Parameters
    ----------
    C : float, default=1.0
        Passed to :class:`sklearn.svm.SVC`.
    gamma : float or str, default="scale"
        Passed to :class:`sklearn.svm.SVC`.
    kernel : str, default="rbf"
        Passed to :class:`sklearn.svm.SVC`.
    class_weight : dict, str or None, default=None
        As :class:`sklearn.svm.SVC`'s, applied as sample weights so that the calibration
        honours it too.
    method : str, default="sigmoid"
        Calibration, ``"sigmoid"`` (Platt, as libsvm) or ``"isotonic"``.
    cv : int, default=3
        Folds of the internal calibration split (reduced to the smallest class count; with a
        class of a single sample the SVM is calibrated on its own training data).
    ensemble : bool, default=False
        False (default): one SVM on all data, calibrated on cross-validated decision values
        (libsvm ``-b 1``; one SVM to evaluate at prediction). True: average of ``cv`` SVMs.
    standardize : bool, default=True
        Standardise each feature (zero mean, unit variance) before the SVM.
    cache_size : float, default=500.0
        Passed to :class:`sklearn.svm.SVC` (MB).
    random_state : int or None, default=None
        Seed of the calibration folds' shuffling.
    solver : {"exact", "subset", "auto"}, default="exact"
        ``"exact"`` (default): the SVMs on every training row. ``"subset"``: on
        ``max_samples`` rows thinned evenly in row order (consecutive scans of a run are
        near duplicates, so every s-th row keeps the class proportions and the spread over
        the drive). ``"auto"``: ``"subset"`` when there are more than ``max_samples`` rows,
        else exact. The exact SVM's cost grows about as n^2 (docs/models.md).
    max_samples : int, default=DEFAULT_MAX_SAMPLES
        Rows of the ``"subset"`` solver (and the ``"auto"`` threshold); 5000, an int >= 2.
    subset_c : {"scaled", "same"}, default="scaled"
        ``"scaled"`` (default): the subset's SVM uses ``C`` times the thinning factor
        (training rows / kept rows), so that each kept row carries the hinge loss of the rows
        it stands for and the balance of loss and margin is that of the SVM on all rows
        (consecutive scans are near duplicates; measured better than ``"same"``,
        docs/models.md). ``"same"``: ``C`` as given. Unused when no row is thinned away.
    """

    def __init__(
        self,
        C: float = 1.0,
        gamma: float | str = "scale",
        kernel: str = "rbf",
        class_weight: dict | str | None = None,
        method: str = "sigmoid",
        cv: int = 3,
        ensemble: bool = False,
        standardize: bool = True,
        cache_size: float = 500.0,
        random_state: int | None = None,
        solver: str = "exact",
        max_samples: int = DEFAULT_MAX_SAMPLES,
        subset_c: str = "scaled",
    ) -> None:
        self.C = C
        self.gamma = gamma
        self.kernel = kernel
        self.class_weight = class_weight
        self.method = method
        self.cv = cv
        self.ensemble = ensemble
        self.standardize = standardize
        self.cache_size = cache_size
        self.random_state = random_state
        self.solver = solver
        self.max_samples = max_samples
        self.subset_c = subset_c

    def fit(
        self, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None = None
    ) -> CalibratedSVC:
        """Fit on X (M, F) and labels y (M,).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        y : ndarray
            ``(M,)`` labels (at least 2 classes).
        sample_weight : ndarray or None, default=None
            ``(M,)``: each row counts as that many rows, in the SVM's hinge loss (C per row)
            and in the Platt calibration (> 0). With the subset solver the rows are thinned
            evenly in cumulative weight (:func:`thin_weighted_rows`) and each kept row carries
            the weight of the rows it stands for: the mechanism of ``subset_c="scaled"``, per
            row (``"same"`` divides the weights by their mean and keeps C).

        Returns
        -------
        CalibratedSVC
            ``self``.
        """
        X, y = check_data(self, X, y)
        check_classification_targets(y)
        weights = check_sample_weight(sample_weight, X.shape[0])
        if self.solver not in SOLVERS:
            raise ModelError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        m = self.max_samples
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 2:
            raise ModelError(f"max_samples must be an int >= 2, got {m!r}")
        if self.subset_c not in SUBSET_C:
            raise ModelError(f"subset_c must be one of {SUBSET_C}, got {self.subset_c!r}")
        self.n_train_ = X.shape[0]
        c_value = float(self.C)
        if weights is not None and (
            self.solver == "subset" or (self.solver == "auto" and X.shape[0] > m)
        ):
            keep, stands = thin_weighted_rows(y, weights, int(m))
            # relative weights of mean 1 and C times their mean: with unit weights exactly the
            # unweighted path (C times the thinning factor); "same": as if each kept row
            # stood for itself alone on average
            factor = float(stands.mean())
            weights = stands / factor
            if self.subset_c == "scaled":
                c_value *= factor
            X, y = X[keep], y[keep]
        elif self.solver == "subset" or (self.solver == "auto" and X.shape[0] > m):
            keep = thin_rows(y, int(m))
            if self.subset_c == "scaled":
                c_value *= X.shape[0] / keep.size
            X, y = X[keep], y[keep]
        classes, counts = np.unique(y, return_counts=True)
        if len(classes) < 2:
            raise ModelError(
                f"CalibratedSVC needs at least 2 classes in y, got {len(classes)} class"
            )
        svc = SVC(C=c_value, kernel=self.kernel, gamma=self.gamma, cache_size=self.cache_size)
        # class_weight as sample weights, so that the calibration honours it too (SVC's own
        # class_weight would shift the SVM only, and Platt scaling on unweighted labels undoes
        # the shift).
        sw = None if self.class_weight is None else compute_sample_weight(self.class_weight, y)
        if weights is not None:
            sw = weights if sw is None else sw * weights
        pre = [("scaler", StandardScaler())] if self.standardize else []
        n_cv = int(min(self.cv, counts.min()))
        if n_cv >= 2:
            folds = StratifiedKFold(n_cv, shuffle=True, random_state=self.random_state)
            cal = CalibratedClassifierCV(
                svc, method=self.method, cv=folds, ensemble=bool(self.ensemble)
            )
            if pre:
                model = Pipeline([*pre, ("calibrated", cal)])
                model.fit(X, y, calibrated__sample_weight=sw)
            else:
                model = cal.fit(X, y, sample_weight=sw)
        else:
            # No fold can hold out a one-sample class: calibrate on the training decisions.
            inner = Pipeline([*pre, ("svc", svc)]).fit(X, y, svc__sample_weight=sw)
            # A frozen model ignores the folds (so the warning about the one-sample class is
            # moot), and ensemble=False fits one calibrator on all rows.
            cal = CalibratedClassifierCV(FrozenEstimator(inner), method=self.method, ensemble=False)
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", "The least populated class", UserWarning)
                model = cal.fit(X, y, sample_weight=sw)
        self.model_ = model
        self.classes_ = model.classes_
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Calibrated class probabilities (M, K), columns in ``classes_`` order.

        Evaluated by the compact runtime form (:meth:`runtime`; the same numbers to ~1e-12,
        several times faster) when the model is an RBF SVM with sigmoid calibration, else by
        scikit-learn.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        check_is_fitted(self)
        X = check_data(self, X, reset=False)
        rt = self.runtime()
        if rt is None:
            return self.model_.predict_proba(X)
        return rt.predict_proba(X)

    def runtime(self) -> CalibratedSVCRuntime | None:
        """The fitted model as plain arrays (:mod:`placelab.models.runtime`), built at the first
        call after each fit or load and never saved (kept beside the fitted ``model_``, not in
        the estimator's attributes); None when a part is not compiled (isotonic calibration,
        a non-RBF kernel)."""
        check_is_fitted(self)
        return cached_runtime(self)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Arg-max class of :meth:`predict_proba` (M,).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        check_is_fitted(self)
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]


def make_mlp(
    hidden_layer_sizes: tuple[int, ...] = (64,),
    alpha: float = 1e-3,
    max_iter: int = 500,
    random_state: int | None = None,
) -> Pipeline:
    """Standardised-input MLP with probabilities (the RGB-D DBMM's second base classifier).

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, default=(64,)
        Passed to :class:`sklearn.neural_network.MLPClassifier`.
    alpha : float, default=1e-3
        L2 penalty, passed to the MLP.
    max_iter : int, default=500
        Passed to the MLP (no early stopping).
    random_state : int or None, default=None
        Seed of the MLP's initialisation and shuffling.

    Returns
    -------
    Pipeline
        A :class:`~sklearn.preprocessing.StandardScaler` and the MLP.
    """
    return Pipeline(
        [
            ("scaler", StandardScaler()),
            (
                "mlp",
                MLPClassifier(
                    hidden_layer_sizes=hidden_layer_sizes,
                    alpha=alpha,
                    max_iter=max_iter,
                    early_stopping=False,
                    random_state=random_state,
                ),
            ),
        ]
    )


class SubsetClassifier(ClassifierMixin, BaseEstimator):
    """Any probabilistic classifier applied to a feature subset: the single-classifier baseline.

    ``fit(X, y, runs=None)`` / ``predict_proba(X, runs=None)``: ``runs`` is accepted for the
    common interface and ignored (the baseline has no temporal model).

    Parameters
    ----------
    estimator : BaseEstimator
        The classifier (it must have ``predict_proba``); a clone is fitted.
    feature_subset : str, sequence of int, ndarray or None, default=None
        The columns it sees (:func:`resolve_subset`; None = all).
    """

    def __init__(self, estimator: BaseEstimator, feature_subset: FeatureSubset = None) -> None:
        self.estimator = estimator
        self.feature_subset = feature_subset

    def placelab_capabilities(self) -> Capabilities:
        """``runs`` (accepted, ignored) and the wrapped estimator's ``sample_weight``."""
        return Capabilities(runs=True, sample_weight=takes_sample_weight(self.estimator))

    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        runs: object = None,
        sample_weight: np.ndarray | None = None,
    ) -> SubsetClassifier:
        """Fit a clone of ``estimator`` on the subset's columns of X (M, F).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        y : ndarray
            ``(M,)`` labels.
        runs : object, default=None
            Ignored (the common interface).
        sample_weight : ndarray or None, default=None
            ``(M,)``, passed to the clone (a :class:`ModelError` if it cannot take weights).

        Returns
        -------
        SubsetClassifier
            ``self``.
        """
        X, y = check_data(self, X, y)
        check_classification_targets(y)
        weights = check_sample_weight(sample_weight, X.shape[0])
        self.feature_indices_ = resolve_subset(self.feature_subset, X.shape[1])
        est = fit_weighted(
            clone(self.estimator), X[:, self.feature_indices_], y, weights, "estimator"
        )
        if not hasattr(est, "predict_proba"):
            raise ModelError(f"{type(est).__name__} has no predict_proba")
        self.estimator_ = est
        self.classes_ = est.classes_
        return self

    def predict_proba(self, X: np.ndarray, runs: object = None) -> np.ndarray:
        """Class probabilities (M, K) in ``classes_`` order.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features (all columns; the subset is taken here).
        runs : object, default=None
            Ignored (the common interface).

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        check_is_fitted(self)
        X = check_data(self, X, reset=False)
        return self.estimator_.predict_proba(X[:, self.feature_indices_])

    def predict(self, X: np.ndarray, runs: object = None) -> np.ndarray:
        """Arg-max class (M,).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : object, default=None
            Ignored (the common interface).

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        check_is_fitted(self)
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
