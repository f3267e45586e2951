"""DBMM (``../shared/spec/dbmm.md``) and the HMM-style baseline, as scikit-learn estimators.

Both share :class:`MixtureModel`: base classifiers on their own feature subsets, combined by a
static mixture (eq. 1) whose weights come from out-of-fold entropies (eq. 4/5), a fixed list, or
are uniform. They differ in the temporal model applied to the mixture: DBMM's eq. 3 product of
smoothed previous posteriors, or an HMM forward filter with a learned transition matrix.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.metrics import accuracy_score
from sklearn.model_selection import GroupKFold, StratifiedKFold
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted

from placelab.models.base import (
    FeatureSubset,
    align_proba,
    check_data,
    check_sample_weight,
    fit_weighted,
    resolve_subset,
    validate_params,
)
from placelab.models.capabilities import Capabilities
from placelab.models.errors import ModelError
from placelab.models.fusion import (
    GeneratorExp,
    _dbmm_step,
    _hmm_step,
    check_filter_params,
    check_weights,
    count_transitions,
    dynamic_posterior,
    entropy_weights,
    fixed_lag,
    hmm_forward,
    lag_distances,
    mean_entropy,
    mean_step,
    mix,
    run_codes,
    step_transmats,
    transition_generator,
)
from placelab.models.runtime import compile_mixture

#: One base classifier: (name, estimator, feature subset); a 2-tuple means all columns.
EstimatorSpec = tuple[str, Any, FeatureSubset] | tuple[str, Any]

WEIGHTINGS = ("entropy", "uniform", "fixed")
PRIORS = ("uniform", "empirical")


@dataclass(frozen=True)
class _Training:
    """Checked training data of one fit, passed between the fit hooks of
    :class:`MixtureModel` and its subclasses.

    ``X`` (M, F), ``y`` (M,), ``y_idx`` (M,) indices into ``classes_``, ``codes`` (M,) run
    codes, ``sample_weight`` (M,) or None, ``specs`` the checked (name, estimator, subset)
    members and ``columns`` the feature columns of each member."""

    X: np.ndarray
    y: np.ndarray
    y_idx: np.ndarray
    codes: np.ndarray
    sample_weight: np.ndarray | None
    specs: list[tuple[str, Any, FeatureSubset]]
    columns: list[np.ndarray]


def _fit_one(
    est: Any, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None = None,
    name: str = "base classifier",
) -> Any:  # fmt: skip
    return fit_weighted(clone(est), X, y, sample_weight, name)


def _fold_proba(
    est: Any, X_tr, y_tr, X_te, classes: np.ndarray, sample_weight: np.ndarray | None = None,
    name: str = "base classifier",
) -> np.ndarray:  # fmt: skip
    """Probabilities (n_te, K) on a held-out fold, columns aligned with ``classes``;
    ``sample_weight``: of the fold's training rows."""
    present = np.unique(y_tr)
    if len(present) == 1:
        # Most classifiers refuse one class; the honest prediction is that class for sure.
        out = np.zeros((X_te.shape[0], len(classes)))
        out[:, np.searchsorted(classes, present[0])] = 1.0
        return out
    fitted = fit_weighted(clone(est), X_tr, y_tr, sample_weight, name)
    return align_proba(fitted.predict_proba(X_te), fitted.classes_, classes)


class MixtureModel(ClassifierMixin, BaseEstimator):
    """Base classifiers on feature subsets and their weighted static mixture (spec eq. 1, 4, 5).

    Not used directly: :class:`DBMMClassifier` and :class:`HMMClassifier` add the temporal part.
    """

    # Names that cannot be used for base classifiers (they are constructor parameters).
    _own_params: tuple[str, ...] = ()

    def placelab_capabilities(self) -> Capabilities:
        """Runs, sample weights, an online filter and a decision rule (:meth:`decide`)."""
        return Capabilities(runs=True, sample_weight=True, online=True, decision_rule=True)

    # ---- parameters (nested keys like ``svm_b__C`` for grid searches) ----------------------
    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Constructor parameters.

        Parameters
        ----------
        deep : bool, default=True
            Also ``<name>`` and ``<name>__<param>`` for every base classifier.

        Returns
        -------
        dict
            Parameter names to values.
        """
        out = super().get_params(deep=False)
        if not deep or not isinstance(self.estimators, list | tuple):
            return out
        for spec in self.estimators:
            if not isinstance(spec, tuple) or len(spec) not in (2, 3):
                continue
            name, est = spec[0], spec[1]
            out[name] = est
            if hasattr(est, "get_params"):
                for key, value in est.get_params(deep=True).items():
                    out[f"{name}__{key}"] = value
        return out

    def set_params(self, **params: Any) -> MixtureModel:
        """Set parameters.

        Parameters
        ----------
        **params : Any
            Constructor parameters; ``<name>=est`` replaces a base classifier (in a new list,
            the caller's list is not modified), ``<name>="drop"`` leaves it out of the fit
            (as in scikit-learn's ensembles), ``<name>__<param>`` sets one of its parameters.

        Returns
        -------
        MixtureModel
            ``self``.
        """
        if "estimators" in params:
            self.estimators = params.pop("estimators")
        specs = self.estimators if isinstance(self.estimators, list | tuple) else []
        names = [s[0] for s in specs if isinstance(s, tuple) and s]
        for key in [k for k in params if k in names]:
            new = params.pop(key)
            self.estimators = [
                (s[0], new, *s[2:]) if isinstance(s, tuple) and s and s[0] == key else s
                for s in self.estimators
            ]
        super().set_params(**params)
        return self

    # ---- fitting -----------------------------------------------------------------------------
    def _check_estimators(self) -> list[tuple[str, Any, FeatureSubset]]:
        ests = self.estimators
        if not isinstance(ests, list | tuple) or len(ests) == 0:
            raise ModelError(
                f"estimators must be a non-empty list of (name, estimator, feature_subset), "
                f"got {ests!r}"
            )
        specs = []
        for spec in ests:
            if not isinstance(spec, tuple) or len(spec) not in (2, 3):
                raise ModelError(
                    f"each estimator must be (name, estimator, feature_subset), got {spec!r}"
                )
            name, est = spec[0], spec[1]
            if isinstance(est, str) and est == "drop":  # scikit-learn's ensembles' convention
                continue
            subset = spec[2] if len(spec) == 3 else None
            if not isinstance(name, str) or not name or "__" in name:
                raise ModelError(f"estimator name must be a non-empty str without '__': {name!r}")
            if name in self._own_params or name == "estimators":
                raise ModelError(f"estimator name {name!r} clashes with a parameter name")
            if not hasattr(est, "fit") or not hasattr(est, "predict_proba"):
                raise ModelError(
                    f"base classifier {name!r} ({type(est).__name__}) needs fit and predict_proba"
                )
            specs.append((name, est, subset))
        names = [s[0] for s in specs]
        if not specs:
            raise ModelError(
                f"every base classifier is 'drop' ({[s[0] for s in ests]}); expected at least one"
            )
        if len(set(names)) != len(names):
            raise ModelError(f"estimator names must be unique, got {names}")
        return specs

    def _splits(self, X: np.ndarray, y: np.ndarray, codes: np.ndarray) -> list:
        """Out-of-fold splits: grouped by run with >= 2 runs, stratified otherwise."""
        cv = self.cv
        if hasattr(cv, "split"):
            return list(cv.split(X, y, codes))
        if isinstance(cv, bool) or not isinstance(cv, int | np.integer) or cv < 2:
            raise ModelError(f"cv must be an int >= 2 or a CV splitter, got {cv!r}")
        n_runs = int(codes.max()) + 1
        if n_runs >= 2:
            return list(GroupKFold(n_splits=int(min(cv, n_runs))).split(X, y, codes))
        _, counts = np.unique(y, return_counts=True)
        n_splits = int(min(cv, counts.max(), X.shape[0]))
        if n_splits < 2:
            raise ModelError(
                f"out-of-fold entropies need at least 2 samples of some class, got class counts "
                f"{counts.tolist()}; pass X_val or use weighting='uniform'"
            )
        folds = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=self.random_state)
        return list(folds.split(X, y))

    def _prepare(
        self, X: np.ndarray, y: np.ndarray, runs: object, sample_weight: object
    ) -> _Training:
        """Checked training data (the first hook of every fit): sets ``classes_``."""
        specs = self._check_estimators()
        X, y = check_data(self, X, y)
        check_classification_targets(y)
        self.classes_ = np.unique(y)
        if len(self.classes_) < 2:
            raise ModelError(f"{type(self).__name__} needs >= 2 classes in y, got 1 class")
        return _Training(
            X=X,
            y=y,
            y_idx=np.searchsorted(self.classes_, y),
            codes=run_codes(runs, X.shape[0]),
            sample_weight=check_sample_weight(sample_weight, X.shape[0]),
            specs=specs,
            columns=[resolve_subset(subset, X.shape[1]) for _, _, subset in specs],
        )

    def _fit_members(self, data: _Training, splits: list | None) -> list[np.ndarray]:
        """Fit every base classifier on all rows (stored in ``estimators_``) and, with
        ``splits``, once per fold: returns each one's out-of-fold probabilities (M, K),
        columns in ``classes_`` order (none without splits). ``sample_weight`` goes to every
        one of these fits."""
        X, y, sw, k = data.X, data.y, data.sample_weight, len(self.classes_)
        members = list(zip(data.specs, data.columns, strict=True))
        jobs = [delayed(_fit_one)(est, X[:, ix], y, sw, name) for (name, est, _), ix in members]
        for (name, est, _), ix in members:
            jobs += [
                delayed(_fold_proba)(
                    est, X[tr][:, ix], y[tr], X[te][:, ix], self.classes_,
                    None if sw is None else sw[tr], name,
                )
                for tr, te in splits or []
            ]  # fmt: skip
        results = Parallel(n_jobs=self.n_jobs)(jobs)
        n = len(members)
        self.estimators_ = list(results[:n])
        self.names_ = [spec[0] for spec in data.specs]
        self.named_estimators_ = dict(zip(self.names_, self.estimators_, strict=True))
        self.feature_indices_ = dict(zip(self.names_, data.columns, strict=True))
        oof: list[np.ndarray] = []
        if splits is None:
            return oof
        for i in range(n):
            p = np.zeros((X.shape[0], k))
            first = n + i * len(splits)
            for (_, te), q in zip(splits, results[first : first + len(splits)], strict=True):
                p[te] = q
            oof.append(p)
        return oof

    def _fit_mixture(
        self,
        X: np.ndarray,
        y: np.ndarray,
        runs: object,
        X_val: np.ndarray | None,
        sample_weight: object = None,
    ) -> np.ndarray:
        """Fit base classifiers and weights (DBMM's and the HMM's); returns the run codes.

        ``sample_weight`` (M,) goes to the base classifiers (their fits on all rows and on
        the folds) only: the entropies of eq. 4, the class prior and the transitions are
        those of the rows as the spec defines them."""
        data = self._prepare(X, y, runs, sample_weight)
        n = len(data.specs)
        if self.weighting == "fixed":
            weights = check_weights(self.weights, n)
        elif self.weights is not None:
            raise ModelError(f'weights are only used with weighting="fixed", got {self.weights!r}')
        by_entropy = self.weighting == "entropy" and n > 1
        splits = self._splits(data.X, data.y, data.codes) if by_entropy and X_val is None else None
        probas = self._fit_members(data, splits)
        self.entropies_: np.ndarray | None = None
        if by_entropy:
            if splits is None:  # X_val given: the entropies are measured there
                X_val = check_data(self, X_val, reset=False)
                probas = [
                    align_proba(f.predict_proba(X_val[:, ix]), f.classes_, self.classes_)
                    for f, ix in zip(self.estimators_, data.columns, strict=True)
                ]
            self.entropies_ = np.array([mean_entropy(p) for p in probas])
            weights = entropy_weights(self.entropies_)
        elif self.weighting != "fixed":
            weights = np.full(n, 1.0 / n)
        self.weights_ = weights
        counts = np.bincount(data.y_idx, minlength=len(self.classes_))
        self.class_prior_ = counts / counts.sum()
        return data.codes

    # ---- outputs -----------------------------------------------------------------------------
    def base_proba(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Each base classifier's probabilities.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features (all columns; each member reads its subset).

        Returns
        -------
        dict of str to ndarray
            Name -> ``(M, K)``, columns in ``classes_`` order.
        """
        check_is_fitted(self)
        X = check_data(self, X, reset=False)
        return {
            name: align_proba(
                est.predict_proba(X[:, self.feature_indices_[name]]), est.classes_, self.classes_
            )
            for name, est in zip(self.names_, self.estimators_, strict=True)
        }

    def mixture_proba(self, X: np.ndarray) -> np.ndarray:
        """Static mixture of eq. 1, ``sum_i w_i p_i`` (M, K); no temporal model.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        return mix(list(self.base_proba(X).values()), self.weights_)

    def predict_proba(self, X: np.ndarray, runs: object = None) -> np.ndarray:
        """Filtered posterior (M, K) of every row. Causal: row t depends only on earlier rows of
        its run.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : array_like or None, default=None
            ``(M,)`` each row's run (None: all rows are one run, in row order).

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        m = self.mixture_proba(X)
        return self._filter(m, run_codes(runs, m.shape[0]))

    def predict(self, X: np.ndarray, runs: object = None) -> np.ndarray:
        """Arg-max class (M,) of :meth:`predict_proba`.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : array_like or None, default=None
            ``(M,)`` each row's run (None: one run in row order).

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        check_is_fitted(self)
        return self.classes_[self._decide(self.predict_proba(X, runs))]

    def score(
        self, X: np.ndarray, y: np.ndarray, sample_weight: object = None, runs: object = None
    ) -> float:
        """Accuracy of :meth:`predict` with the rows' runs; with metadata routing a grid search
        passes each test fold's runs here.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        y : ndarray
            ``(M,)`` true labels.
        sample_weight : array_like or None, default=None
            ``(M,)`` weights of the accuracy.
        runs : array_like or None, default=None
            ``(M,)`` each row's run (None: one run in row order).

        Returns
        -------
        float
            Accuracy (fraction).
        """
        return float(accuracy_score(y, self.predict(X, runs), sample_weight=sample_weight))

    def decide(self, proba: np.ndarray) -> np.ndarray:
        """Class labels (M,) for posteriors (M, K) of :meth:`predict_proba`, by the model's
        decision rule: the arg-max here, with the learned DBMM's F-bar offsets there, so that
        a caller holding the posteriors gets what :meth:`predict` would return.

        Parameters
        ----------
        proba : ndarray
            ``(M, K)`` posteriors, columns in ``classes_`` order.

        Returns
        -------
        ndarray
            ``(M,)`` class labels.
        """
        check_is_fitted(self)
        p = np.asarray(proba, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != len(self.classes_):
            raise ModelError(
                f"decide expects posteriors of shape (M, {len(self.classes_)}), got {p.shape}"
            )
        return self.classes_[self._decide(p)]

    def _decide(self, proba: np.ndarray) -> np.ndarray:
        """Class indices of posteriors (..., K); the arg-max (the learned DBMM adds offsets)."""
        return np.argmax(proba, axis=-1)

    def online(self) -> OnlineFilter:
        """A causal filter that takes one scan's features at a time (same numbers as batch)."""
        check_is_fitted(self)
        return OnlineFilter(self)

    # Implemented by subclasses.
    def _filter(self, mixture: np.ndarray, codes: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _new_state(self) -> dict[str, Any]:
        raise NotImplementedError

    def _step(
        self, state: dict[str, Any], mixture_t: np.ndarray, step: float | None = None
    ) -> np.ndarray:
        raise NotImplementedError


class DBMMClassifier(MixtureModel):
    """Dynamic Bayesian Mixture Model (``../shared/spec/dbmm.md``).

    Parameters
    ----------
    estimators : sequence of (str, estimator, feature subset)
        ``[(name, estimator, feature_subset), ...]``: any classifiers with ``predict_proba``;
        each is cloned at fit (the given objects are never fitted). ``feature_subset`` is
        ``"B"``, ``"P"`` or ``"BP"`` for the 50 laser features, a list of column indices, or
        None (all columns); a 2-tuple ``(name, estimator)`` means all columns.
    weighting : {"entropy", "uniform", "fixed"}, default="entropy"
        ``"entropy"`` (eq. 4/5, from out-of-fold probabilities), ``"uniform"`` or ``"fixed"``.
    weights : sequence of float or None, default=None
        The n weights for ``"fixed"`` (normalised to sum 1).
    time_slice : int, default=1
        T >= 0, number of previous posteriors multiplied in (0: static mixture times prior).
    alpha : float, default=0.1
        Additive smoothing of previous posteriors toward uniform, in [0, 1).
    prior : {"uniform", "empirical"}, default="uniform"
        ``"uniform"`` or ``"empirical"`` (training class frequencies).
    cv : int or CV splitter, default=5
        Folds (int) or a splitter for the out-of-fold entropies: ``GroupKFold(min(cv, n_runs))``
        over runs when fit gets >= 2 runs, else ``StratifiedKFold(cv, shuffle=True)``.
    random_state : int or None, default=None
        Seed of the stratified (single-run) folds.
    n_jobs : int or None, default=None
        joblib workers for fitting base classifiers and folds.

    Attributes
    ----------
    classes_ : ndarray
        ``(K,)`` the class labels.
    weights_ : ndarray
        ``(n,)`` the mixture weights.
    entropies_ : ndarray or None
        ``(n,)`` mean out-of-fold entropies in nats (None unless ``weighting="entropy"`` with
        n >= 2).
    estimators_ : list of estimator
        The fitted base classifiers.
    named_estimators_ : dict
        The same by name.
    feature_indices_ : dict
        The columns of each base classifier, by name.
    class_prior_ : ndarray
        ``(K,)`` training class frequencies.
    prior_ : ndarray
        ``(K,)`` the prior used by eq. 3.
    """

    _own_params = (
        "weighting", "weights", "time_slice", "alpha", "prior", "cv", "random_state", "n_jobs",
    )
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "estimators": [list, tuple],
        "weighting": [StrOptions(set(WEIGHTINGS))],
        "weights": ["array-like", None],
        "time_slice": [Interval(Integral, 0, None, closed="left")],
        "alpha": [Interval(Real, 0, 1, closed="left")],
        "prior": [StrOptions(set(PRIORS))],
        "cv": ["cv_object"],
        "random_state": ["random_state"],
        "n_jobs": [Integral, None],
    }

    def __init__(
        self,
        estimators: Sequence[EstimatorSpec],
        *,
        weighting: str = "entropy",
        weights: Sequence[float] | None = None,
        time_slice: int = 1,
        alpha: float = 0.1,
        prior: str = "uniform",
        cv: int | Any = 5,
        random_state: int | None = None,
        n_jobs: int | None = None,
    ) -> None:
        self.estimators = estimators
        self.weighting = weighting
        self.weights = weights
        self.time_slice = time_slice
        self.alpha = alpha
        self.prior = prior
        self.cv = cv
        self.random_state = random_state
        self.n_jobs = n_jobs

    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        runs: object = None,
        sample_weight: np.ndarray | None = None,
        *,
        X_val: np.ndarray | None = None,
    ) -> DBMMClassifier:
        """Fit on X (M, F), labels y (M,) and the run of each row.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        y : ndarray
            ``(M,)`` labels (>= 2 classes).
        runs : array_like or None, default=None
            ``(M,)`` the run of each row (None: one run).
        sample_weight : ndarray or None, default=None
            ``(M,)``, > 0: passed to the base classifiers (each SVM weighs its rows by them);
            the rest of the model is the paper's as specified (the entropies of eq. 4 are
            plain means over the out-of-fold rows, the prior of eq. 3 is uniform or the plain
            class frequencies), so the weights change DBMM only through its SVMs.
        X_val : ndarray or None, default=None
            ``(V, F)``, if given, replaces the out-of-fold predictions as the data on which
            the entropies of eq. 4 are measured (the base classifiers are then fitted once).

        Returns
        -------
        DBMMClassifier
            ``self``.
        """
        validate_params(self)
        self._fit_mixture(X, y, runs, X_val, sample_weight)
        k = len(self.classes_)
        self.prior_ = self.class_prior_.copy() if self.prior == "empirical" else np.full(k, 1 / k)
        return self

    def _filter(self, mixture: np.ndarray, codes: np.ndarray) -> np.ndarray:
        return dynamic_posterior(
            mixture, codes, time_slice=self.time_slice, alpha=self.alpha, prior=self.prior_
        )

    def _new_state(self) -> dict[str, Any]:
        t_slice, alpha = check_filter_params(self.time_slice, self.alpha)
        k = len(self.classes_)
        return {
            "hist": np.zeros((max(t_slice, 1), k)),
            "n_hist": 0,
            "pos": 0,
            "T": t_slice,
            "alpha": alpha,
            "log_prior": np.log(np.maximum(self.prior_, 1e-12)),
        }

    def _step(
        self, state: dict[str, Any], mixture_t: np.ndarray, step: float | None = None
    ) -> np.ndarray:
        # DBMM's temporal term counts scans, not metres: ``step`` is not used (spec eq. 3)
        out = np.empty(mixture_t.shape[0])
        state["pos"] = _dbmm_step(
            mixture_t, state["log_prior"], state["hist"], state["n_hist"], state["T"],
            state["alpha"], state["pos"], out,
        )
        state["n_hist"] = min(state["n_hist"] + 1, state["T"])
        return out


class ForwardFilterModel(MixtureModel):
    """A mixture filtered by a forward recursion ``post_t ∝ e_t * (A^T post_{t-1})``,
    ``post_0 ∝ e_0 * startprob_``: the common temporal part of :class:`HMMClassifier` and the
    learned DBMM. Subclasses set ``transmat_``, ``startprob_`` and define ``_emission``."""

    transmat_: np.ndarray
    startprob_: np.ndarray
    #: Mean metres between the training scans the transitions were counted on (None: fitted
    #: without ``steps``, or on a model saved before they existed).
    step_length_: float | None = None
    #: Generator (K, K) per metre of ``transmat_`` (:func:`transition_generator`), or None.
    generator_: np.ndarray | None = None

    def placelab_capabilities(self) -> Capabilities:
        """Those of :class:`MixtureModel`, plus metres per row and fixed-lag posteriors."""
        return replace(super().placelab_capabilities(), steps=True, lag=True)

    def _emission(self, mixture: np.ndarray, steps: object = None) -> np.ndarray:
        """Emissions (M, K) of mixture rows (M, K); ``steps`` (M,) the metres into each row
        (NaN unknown; None: all unknown), for emissions that depend on the spacing."""
        raise NotImplementedError

    def _fit_steps(self, steps: object, codes: np.ndarray) -> None:
        """Set ``step_length_`` and ``generator_`` from the training rows' ``steps`` (M,)
        (metres driven since the previous row of the run; NaN unknown) after ``transmat_``."""
        self.step_length_, self.generator_ = None, None
        if steps is None:
            return
        unit = mean_step(np.asarray(steps, dtype=np.float64), codes)
        g = transition_generator(self.transmat_, unit)
        if g is not None:
            self.step_length_, self.generator_ = unit, g

    def transition_matrices(self, steps: object = None) -> np.ndarray:
        """Transition matrix (K, K) per scan, or with ``steps`` one matrix per row (M, K, K),
        ``expm(generator_ * step)``, when the model was fitted with steps (else the per-scan
        matrix for every row).

        Parameters
        ----------
        steps : array_like or None, default=None
            ``(M,)`` metres driven into each row (NaN unknown).

        Returns
        -------
        ndarray
            ``(K, K)`` or ``(M, K, K)``.
        """
        check_is_fitted(self)
        if steps is None or self.generator_ is None:
            return self.transmat_
        d = np.asarray(steps, dtype=np.float64)
        if d.ndim != 1:
            raise ModelError(f"steps must be one number per row (M,), got shape {d.shape}")
        if np.any(d < 0):
            raise ModelError("steps must be >= 0 metres (or NaN for unknown)")
        return step_transmats(self.generator_, d, self.transmat_)

    def predict_proba(
        self, X: np.ndarray, runs: object = None, *, steps: object = None
    ) -> np.ndarray:
        """Filtered posterior (M, K) of every row.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : array_like or None, default=None
            ``(M,)``, as in :meth:`MixtureModel.predict_proba`.
        steps : array_like or None, default=None
            ``(M,)``: metres driven into each row (the transitions then follow the distance,
            not the scan count: see :meth:`transition_matrices`).

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        m = self.mixture_proba(X)
        return self._filter(m, run_codes(runs, m.shape[0]), steps)

    def _filter(self, mixture: np.ndarray, codes: np.ndarray, steps: object = None) -> np.ndarray:
        trans = self.transition_matrices(steps)
        return hmm_forward(self._emission(mixture, steps), trans, self.startprob_, codes)

    def lagged_proba(
        self, X: np.ndarray, runs: object = None, *, steps: object = None, lag_m: float
    ) -> np.ndarray:
        """Fixed-lag posterior (M, K): each row conditioned on the rows of its run up to the
        first one ``lag_m`` metres further on (:func:`placelab.models.fusion.fixed_lag`).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` features.
        runs : array_like or None, default=None
            ``(M,)``, as in :meth:`predict_proba`.
        steps : array_like or None, default=None
            ``(M,)`` as in :meth:`predict_proba`; unknown steps count as the training scans'
            mean step (``step_length_``).
        lag_m : float
            The lag (m). ``lag_m=0`` is :meth:`predict_proba`; ``lag_m=inf`` (or longer than
            every run) the forward-backward smoother.

        Returns
        -------
        ndarray
            ``(M, K)``, columns in ``classes_`` order.
        """
        m = self.mixture_proba(X)
        codes = run_codes(runs, m.shape[0])
        trans = self.transition_matrices(steps)
        dists = lag_distances(steps, m.shape[0], self.step_length_)
        return fixed_lag(
            self._emission(m, steps), trans, self.startprob_, codes, dists=dists, lag_m=lag_m
        )

    def _new_state(self) -> dict[str, Any]:
        return {
            "prev": np.zeros(len(self.classes_)),
            "first": True,
            "log_init": np.log(np.maximum(self.startprob_, 1e-12)),
            "transmat": np.ascontiguousarray(self.transmat_, dtype=np.float64),
            # per-metre transitions: the generator's decomposition, built once per filter
            "gexp": None if self.generator_ is None else GeneratorExp(self.generator_),
        }

    def _step(
        self, state: dict[str, Any], mixture_t: np.ndarray, step: float | None = None
    ) -> np.ndarray:
        out = np.empty(mixture_t.shape[0])
        d = None if step is None else np.array([float(step)])
        emit = np.ascontiguousarray(self._emission(mixture_t[None, :], d)[0])
        trans = state["transmat"]
        if d is not None and state["gexp"] is not None:
            # the rows of transition_matrices(steps), without its per-call checks
            trans = np.ascontiguousarray(state["gexp"](d)[0])
        _hmm_step(emit, state["log_init"], trans, state["prev"], state["first"], out)
        state["prev"] = out
        state["first"] = False
        state["terms"] = (emit, trans)  # what a fixed-lag smoother needs of this step
        return out


class HMMClassifier(ForwardFilterModel):
    """HMM-style forward filter on the static mixture (a baseline beyond the seed paper).

    The transition matrix ``transmat_[j, c] = P(c_t = c | c_{t-1} = j)`` is counted from
    consecutive training labels within each run, plus ``transition_smoothing`` pseudo-counts per
    cell. The mixture is turned into an emission either by dividing by the class prior
    (``emission="scaled"``, the hybrid-HMM scaled likelihood ``p(c|x)/p(c) ∝ p(x|c)``) or used
    as is (``"mixture"``). The initial distribution of a run is the training class prior.

    Parameters
    ----------
    estimators : sequence of (str, estimator, feature subset)
        As for :class:`DBMMClassifier`.
    weighting : {"entropy", "uniform", "fixed"}, default="entropy"
        As for :class:`DBMMClassifier`.
    weights : sequence of float or None, default=None
        As for :class:`DBMMClassifier`.
    transition_smoothing : float, default=1.0
        Pseudo-count added to every cell of the transition counts (>= 0).
    emission : {"scaled", "mixture"}, default="scaled"
        ``"scaled"``: the mixture divided by the class prior; ``"mixture"``: the mixture as is.
    cv : int or CV splitter, default=5
        As for :class:`DBMMClassifier`.
    random_state : int or None, default=None
        As for :class:`DBMMClassifier`.
    n_jobs : int or None, default=None
        As for :class:`DBMMClassifier`.
    """

    _own_params = (
        "weighting", "weights", "transition_smoothing", "emission", "cv", "random_state", "n_jobs",
    )
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "estimators": [list, tuple],
        "weighting": [StrOptions(set(WEIGHTINGS))],
        "weights": ["array-like", None],
        "transition_smoothing": [Interval(Real, 0, None, closed="left")],
        "emission": [StrOptions({"scaled", "mixture"})],
        "cv": ["cv_object"],
        "random_state": ["random_state"],
        "n_jobs": [Integral, None],
    }

    def __init__(
        self,
        estimators: Sequence[EstimatorSpec],
        *,
        weighting: str = "entropy",
        weights: Sequence[float] | None = None,
        transition_smoothing: float = 1.0,
        emission: str = "scaled",
        cv: int | Any = 5,
        random_state: int | None = None,
        n_jobs: int | None = None,
    ) -> None:
        self.estimators = estimators
        self.weighting = weighting
        self.weights = weights
        self.transition_smoothing = transition_smoothing
        self.emission = emission
        self.cv = cv
        self.random_state = random_state
        self.n_jobs = n_jobs

    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        runs: object = None,
        sample_weight: np.ndarray | None = None,
        *,
        X_val: np.ndarray | None = None,
        steps: object = None,
    ) -> HMMClassifier:
        """Fit base classifiers, weights and the transition matrix. Transitions are counted
        between consecutive rows of the same run.

        Parameters
        ----------
        X, y, runs, X_val
            As for :meth:`DBMMClassifier.fit`.
        sample_weight : ndarray or None, default=None
            ``(M,)``, > 0: passed to the base classifiers only, as in
            :class:`DBMMClassifier` (the baseline's entropies, prior and transitions stay
            unweighted).
        steps : array_like or None, default=None
            ``(M,)``: metres driven into each row, which makes the transitions per metre
            (:meth:`ForwardFilterModel.transition_matrices`).

        Returns
        -------
        HMMClassifier
            ``self``.
        """
        validate_params(self)
        smooth = float(self.transition_smoothing)
        if not np.isfinite(smooth):
            raise ModelError(f"transition_smoothing must be >= 0, got {self.transition_smoothing}")
        codes = self._fit_mixture(X, y, runs, X_val, sample_weight)
        y_enc = np.searchsorted(self.classes_, np.asarray(y).ravel())
        self.transmat_ = count_transitions(y_enc, codes, len(self.classes_), smooth)
        self.startprob_ = self.class_prior_.copy()
        self._fit_steps(steps, codes)
        return self

    def _emission(self, mixture: np.ndarray, steps: object = None) -> np.ndarray:
        if self.emission == "scaled":
            return mixture / np.maximum(self.class_prior_, 1e-12)
        return mixture


class OnlineFilter:
    """Causal filter over one run, one scan at a time, built by ``model.online()``.

    ``update(x)`` takes one scan's feature vector (F,) and returns the posterior (K,) over
    ``classes_``; ``update_mixture(m)`` does the same from a mixture (K,) already computed;
    ``reset()`` starts a new run. Results equal the batch ``predict_proba`` of the same run.

    Parameters
    ----------
    model : MixtureModel
        The fitted model whose filter this is.
    """

    def __init__(self, model: MixtureModel) -> None:
        self.model = model
        self.classes_ = model.classes_
        # the base classifiers as plain arrays (placelab.models.runtime): the numbers of
        # mixture_proba without scikit-learn's per-call validation, rebuilt for every filter
        self._mixture = compile_mixture(model).mixture
        self.reset()

    def reset(self) -> None:
        """Forget the past: the next scan starts a new run."""
        self._state = self.model._new_state()
        self.n_steps = 0
        self.posterior: np.ndarray | None = None

    def update(self, x: np.ndarray, step: float | None = None) -> np.ndarray:
        """Posterior (K,) after one more scan.

        Parameters
        ----------
        x : ndarray
            The scan's features, ``(F,)`` or ``(1, F)`` (finite).
        step : float or None, default=None
            Metres driven since the previous scan (from odometry), for models whose
            transitions follow the distance (None: the training scans' mean step).

        Returns
        -------
        ndarray
            ``(K,)`` over ``classes_``.

        Raises
        ------
        ModelError
            For a wrong shape or non-finite features (the filter state is unchanged).
        """
        try:
            row = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"update expects one scan's features as numbers: {exc}") from exc
        if row.ndim == 1:
            row = row[None, :]
        n_feat = self.model.n_features_in_
        if row.shape != (1, n_feat):
            raise ModelError(f"update expects one scan's {n_feat} features, got shape {row.shape}")
        bad = np.flatnonzero(~np.isfinite(row[0]))
        if bad.size:
            raise ModelError(
                f"update got non-finite features at columns {bad[:10].tolist()} (values "
                f"{row[0, bad[:10]].tolist()}); the filter state is unchanged"
            )
        m = self._mixture(row)[0]
        if not m.sum() > 0:  # the members' own probabilities: only an all-zero row can poison
            m = check_mixture_row(m, len(self.classes_))
        return self._advance(m, step)

    def update_mixture(self, mixture_t: np.ndarray, step: float | None = None) -> np.ndarray:
        """Posterior (K,) after one more scan whose static mixture is ``mixture_t`` (K,).

        Parameters
        ----------
        mixture_t : ndarray
            ``(K,)`` finite probabilities >= 0, not all 0.
        step : float or None, default=None
            As for :meth:`update`.

        Returns
        -------
        ndarray
            ``(K,)`` over ``classes_``.
        """
        return self._advance(check_mixture_row(mixture_t, len(self.classes_)), step)

    def _advance(self, m: np.ndarray, step: float | None) -> np.ndarray:
        if step is not None and not (np.isfinite(step) and step >= 0):
            raise ModelError(f"step must be a distance >= 0 in metres, got {step!r}")
        post = self.model._step(self._state, m, step)
        self.n_steps += 1
        self.posterior = post
        return post

    def last_terms(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The emission (K,) and the transition matrix (K, K) into the latest scan that
        the last update used (forward-filter models: what a fixed-lag smoother moves its
        pending scans on with), or None (no update since the last reset, or a model without
        transitions)."""
        terms = self._state.get("terms")
        return None if terms is None else (terms[0], terms[1])

    def predict(self) -> Any:
        """Class of the latest posterior, by the model's decision rule (the learned DBMM's
        F-bar offsets included; arg-max for the others)."""
        if self.posterior is None:
            raise ModelError("predict needs at least one update since the last reset")
        return self.classes_[int(self.model._decide(self.posterior[None, :])[0])]


def check_mixture_row(mixture_t: object, k: int) -> np.ndarray:
    """One scan's mixture (K,) as contiguous float64.

    Parameters
    ----------
    mixture_t : object
        The mixture given.
    k : int
        K, the number of classes.

    Returns
    -------
    ndarray
        ``(K,)`` float64.

    Raises
    ------
    ModelError
        Naming what was received: wrong shape, NaN/inf, negative entries or an all-zero row
        (which would poison every later posterior of a filter).
    """
    try:
        m = np.ascontiguousarray(mixture_t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"mixture must be {k} numbers, got {mixture_t!r}") from exc
    if m.shape != (k,):
        raise ModelError(f"mixture must have shape ({k},), got {m.shape}")
    if not np.all(np.isfinite(m)) or np.any(m < 0) or m.sum() <= 0:
        raise ModelError(
            f"mixture must be {k} finite probabilities >= 0, not all 0, got {m.tolist()}; "
            f"the filter state is unchanged"
        )
    return m
