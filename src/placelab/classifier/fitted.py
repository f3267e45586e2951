"""What every fitted place classifier has, whatever its records: the fitted estimator and its
metadata, ``classes_`` (sorted names, the column order of the posteriors), the decision rule,
the predictions record, the fit report, the model file and the check of a loaded file, the
label-free self-training (:meth:`FittedClassifier.adapt`) and the estimator stepping of the
online filters (:class:`OnlineBase`).

:class:`~placelab.classifier.PlaceClassifier` (laser scans) and
:class:`~placelab.classifier.FrameClassifier` (RGB-D frames) are the two subclasses; each adds
its features, its input checks and its metadata record (:class:`~placelab.classifier.ModelInfo`,
:class:`~placelab.classifier.FrameModelInfo`), so the conversions (estimator columns to class
order, posteriors to decisions, files to classifiers) and the algorithms over them (adapt, the
online filter) exist once for both.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any, ClassVar, Generic, Protocol, Self, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.errors import ClassifierError
from placelab.classifier.estimators import decide_by_estimator, proba_for
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import AdaptReport, FitReport, Validation
from placelab.classifier.validation import out_of_fold, own_out_of_fold
from placelab.models import capabilities_of, load_model, save_model
from placelab.scan import UNLABELED


class Records(Protocol):
    """What the base reads of a classifier's input (a ``ScanSet`` or a ``FrameSet``)."""

    def __len__(self) -> int: ...

    @property
    def label_names(self) -> NDArray[Any]: ...

    @property
    def runs(self) -> NDArray[Any]: ...

    @property
    def run_names(self) -> Sequence[str]: ...

    @property
    def timestamps(self) -> NDArray[Any]: ...

    @property
    def poses(self) -> NDArray[Any] | None: ...

    def with_labels(self, labels: ArrayLike, class_names: Sequence[str] | None = None) -> Self:
        """A copy with other labels (codes into ``class_names``, -1 unlabelled)."""
        ...


class Metadata(Protocol):
    """What the base reads of a fitted classifier's metadata record."""

    @property
    def class_names(self) -> tuple[str, ...]: ...

    def to_dict(self) -> dict[str, Any]: ...


R = TypeVar("R", bound=Records)
I = TypeVar("I", bound=Metadata)  # noqa: E741


class FittedClassifier(ABC, Generic[R, I]):
    """The fitted state and the methods that depend on nothing else.

    A subclass implements the hooks: its features (:meth:`_features`), its input check
    (:meth:`_check_records`), :meth:`predict_proba`, a fresh unfitted copy (:meth:`_clone`)
    and the fit of that copy on feature rows (:meth:`_refit`); the rest is shared.

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        Class names, sorted; the column order of ``predict_proba`` (after ``fit`` or
        ``load``).
    estimator_ : object
        The fitted estimator (fitted on class names).
    metadata : Metadata
        The subclass's metadata record (what applying the model needs, what its file says).
    fit_report_ : FitReport
        What the fit did (only after ``fit``).
    adapt_report_ : AdaptReport
        How the pseudo-labels were chosen (only on a classifier returned by :meth:`adapt`).
    """

    #: the class's name in messages (``"PlaceClassifier"``)
    what: ClassVar[str]
    #: the command whose model files it reads, in messages (``"placelab train"``)
    writer: ClassVar[str]
    #: what its records are called in messages (``"scans"``, ``"frames"``)
    noun: ClassVar[str]

    classes_: NDArray[np.str_]
    estimator_: Any
    metadata: I
    fit_report_: FitReport
    adapt_report_: AdaptReport
    _perm: NDArray[np.intp]

    # ---------------------------------------------------------------- fitted state
    def _fitted(self) -> I:
        info: I | None = getattr(self, "metadata", None)
        if info is None:
            raise ClassifierError(f"this {self.what} is not fitted; call fit() or load()")
        return info

    def _set_fitted(self, estimator: Any, column_names: Sequence[str], info: I) -> None:
        """Adopt a fitted estimator whose columns are ``column_names`` (its own class order):
        ``classes_`` are the names sorted, and ``_perm`` sorts the estimator's columns."""
        cols = np.asarray(list(column_names), dtype=str)
        self._perm = np.argsort(cols, kind="stable")
        self.classes_ = cols[self._perm]
        self.estimator_ = estimator
        self.metadata = info

    # ---------------------------------------------------------------- hooks
    @abstractmethod
    def _check_records(self, records: object) -> None:
        """Raise a :class:`ClassifierError` when ``records`` are not this class's input."""

    @abstractmethod
    def _features(self, records: R, features: ArrayLike | None) -> NDArray[np.float64]:
        """The feature matrix (M, F) the estimator takes for ``records``: computed from them,
        or ``features`` as given (checked against them)."""

    @abstractmethod
    def _clone(self) -> Self:
        """A fresh unfitted classifier of the same model, parameters, seed and feature
        configuration (what scikit-learn's ``clone`` gives)."""

    @abstractmethod
    def _refit(self, adapted: Self, records: R, X: NDArray[np.float64]) -> None:
        """Fit ``adapted`` (a :meth:`_clone` of this classifier) on ``records`` with the
        feature rows ``X`` (M, F) as given, carrying over what the subclass records of its
        source (the laser side: the input files)."""

    # ---------------------------------------------------------------- apply
    def _columns(self, raw: NDArray[Any], classes: Sequence[str] | None) -> NDArray[np.float64]:
        """The estimator's posteriors (M, K) in ``classes_`` order, or in the order of
        ``classes`` (a superset of ``classes_``; unknown classes 0)."""
        p = np.asarray(raw, dtype=np.float64)[:, self._perm]
        return p if classes is None else proba_for(p, self.classes_, classes)

    @abstractmethod
    def predict_proba(
        self, records: R, *, features: ArrayLike | None = None, smooth: bool = False
    ) -> NDArray[np.float64]:
        """Posterior of every record.

        Parameters
        ----------
        records : ScanSet or FrameSet
            The records to classify (the subclass's input).
        features : array-like of shape (M, F), optional
            Their feature matrix when the caller has it already.
        smooth : bool, default=False
            Each record conditioned on its whole run (estimators with a smoother).

        Returns
        -------
        ndarray of shape (M, K)
            Posteriors, columns in ``classes_`` order.
        """

    @abstractmethod
    def _smoke_proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Posteriors (M, K) of feature rows (M, F) as the estimator takes them (one run)."""

    def predict(self, records: R, *, features: ArrayLike | None = None) -> NDArray[np.str_]:
        """The class of every record by the model's decision rule.

        Parameters
        ----------
        records : ScanSet or FrameSet
            The records to classify (the subclass's input).
        features : array-like of shape (M, F), optional
            Their feature matrix when the caller has it already.

        Returns
        -------
        ndarray of str, shape (M,)
            Class names, by :meth:`decide` on :meth:`predict_proba`.
        """
        return self.decide(self.predict_proba(records, features=features))

    def decide(self, proba: ArrayLike, *, classes: Sequence[str] | None = None) -> NDArray[np.str_]:
        """Class names for posteriors by the model's decision rule.

        The estimator's own decision rule where it has one (``decide``: the learned DBMM's
        per-class F-bar offsets), else the most probable class. A class of ``classes`` the
        model does not know is never chosen.

        Parameters
        ----------
        proba : array-like of shape (M, K)
            Posteriors of :meth:`predict_proba`, columns in ``classes_`` order (or in
            ``classes`` order when given).
        classes : sequence of str, optional
            The column names of ``proba``: a superset of ``classes_`` in any order.

        Returns
        -------
        ndarray of str, shape (M,)
            One class name per row.
        """
        self._fitted()
        p = np.asarray(proba, dtype=np.float64)
        if classes is not None:  # back to the model's own columns (the others are 0)
            pos = {str(c): k for k, c in enumerate(classes)}
            missing = [c for c in self.classes_.tolist() if c not in pos]
            if missing or p.ndim != 2 or p.shape[1] != len(pos):
                raise ClassifierError(
                    f"posteriors over {list(classes)} (shape {p.shape}): expected every class "
                    f"of the model {self.classes_.tolist()} among them"
                )
            p = p[:, [pos[c] for c in self.classes_.tolist()]]
        return decide_by_estimator(self.estimator_, p, self.classes_, self._perm)

    def _predictions(
        self, records: R, proba: NDArray[np.float64], classes: Sequence[str] | None = None
    ) -> ScanPredictions:
        """The predictions record of ``proba`` (columns ``classes_``, or ``classes``) with
        each record's run, time, pose and own label (the predictions CSV schema)."""
        names = tuple(self.classes_.tolist() if classes is None else classes)
        lut = {c: k for k, c in enumerate(names)}
        decided = self.decide(proba, classes=classes)
        return ScanPredictions(
            class_names=names,
            proba=proba,
            decisions=np.array([lut[str(c)] for c in decided], dtype=np.int64),
            true_labels=np.asarray(records.label_names, dtype=str),
            runs=np.asarray(records.runs, dtype=str),
            timestamps=np.asarray(records.timestamps, dtype=np.float64),
            poses=None if records.poses is None else np.asarray(records.poses, dtype=np.float64),
        )

    # ---------------------------------------------------------------- adapt
    def adapt(
        self,
        records: R,
        *,
        features: ArrayLike | None = None,
        confidence: float = 0.5,
        min_scans: int = 10,
    ) -> Self:
        """A classifier adapted to the unlabelled ``records`` of one sensor and building.

        Self-training on this model's temporally smoothed confident predictions; never reads
        the records' own labels.

        1. Posteriors of every record, smoothed over its whole run (``smooth=True`` where the
           estimator has a smoother, else the causal filter).
        2. Pseudo-labels: the most probable class of every record whose largest smoothed
           posterior is at least ``confidence``; a class with fewer than ``min_scans`` such
           records is left out (the adapted model cannot learn it).
        3. A new classifier of the same preset, parameters, seed and feature configuration,
           fitted on the target records and their pseudo-labels only: its base classifiers
           see the features of this sensor in this building, its transitions are counted at
           this log's spacing.

        Parameters
        ----------
        records : ScanSet or FrameSet
            The target records (the subclass's input); their labels are not read.
        features : array-like of shape (M, F), optional
            Their feature matrix when the caller has it already (from this classifier's
            feature configuration).
        confidence : float, default=0.5
            Smallest largest-posterior of a pseudo-labelled record, in [0, 1).
        min_scans : int, default=10
            Fewest confident records a class needs to be kept (>= 1).

        Returns
        -------
        FittedClassifier
            A new fitted classifier of this class, with :attr:`adapt_report_`
            (:class:`~placelab.classifier.AdaptReport`); ``self`` is unchanged.

        Raises
        ------
        ClassifierError
            For a bad setting, or when fewer than two classes keep ``min_scans`` confident
            records.
        """
        self._fitted()
        self._check_records(records)
        if isinstance(confidence, bool) or not 0.0 <= float(confidence) < 1.0:
            raise ClassifierError(f"confidence: expected a number in [0, 1), got {confidence!r}")
        if isinstance(min_scans, bool) or not isinstance(min_scans, int) or min_scans < 1:
            raise ClassifierError(f"min_scans: expected an integer >= 1, got {min_scans!r}")
        t0 = time.perf_counter()
        X = self._features(records, features)
        can_smooth = capabilities_of(self.estimator_).smooth
        proba = self.predict_proba(records, features=X, smooth=can_smooth)
        # the most probable class, not decide(): decision offsets are tuned for F-bar on the
        # causal posteriors of labelled runs, not for the sharper smoothed ones
        decided = self.classes_[np.argmax(proba, axis=1)].astype(str)
        sure = proba.max(axis=1) >= confidence
        counts = {c: int(((decided == c) & sure).sum()) for c in self.classes_.tolist()}
        kept = sorted(c for c, n in counts.items() if n >= min_scans)
        if len(kept) < 2:
            raise ClassifierError(
                f"adapt: {int(sure.sum())} of {len(records)} {self.noun} have a smoothed "
                f"posterior >= {confidence:g}, by class {counts}; at least two classes need "
                f"{min_scans} such {self.noun} (lower confidence or min_scans)"
            )
        use = sure & np.isin(decided, kept)
        codes = np.where(use, np.searchsorted(np.asarray(kept), decided), UNLABELED)
        target = records.with_labels(codes.astype(np.int64), kept)
        adapted = self._clone()
        self._refit(adapted, target, X)
        adapted.adapt_report_ = AdaptReport(
            n_scans=len(records),
            n_pseudo=int(use.sum()),
            n_low_confidence=int((~sure).sum()),
            n_rare_class=int((sure & ~use).sum()),
            class_counts={c: counts[c] for c in kept},
            dropped_classes=tuple(c for c in self.classes_.tolist() if c not in kept),
            source_classes=tuple(self.classes_.tolist()),
            seconds=time.perf_counter() - t0,
        )
        return adapted

    # ---------------------------------------------------------------- fit helpers
    @abstractmethod
    def _make_estimator(self) -> tuple[Any, str]:
        """A fresh unfitted estimator of this classifier's model and its name."""

    def _out_of_fold(
        self,
        est: Any,
        X: NDArray[np.float64],
        names: NDArray[Any],
        runs: NDArray[Any],
        keep: NDArray[np.bool_],
        weights: NDArray[np.float64] | None = None,
    ) -> tuple[Validation | None, str]:
        """The out-of-fold score of ``fit(validate=True)``: the fitted estimator's own
        out-of-fold decisions where it has them, else one refit per fold
        (:func:`~placelab.classifier.validation.out_of_fold`); with the note why there is none
        (e.g. a fold without two classes; the model itself is fine)."""
        try:
            v = own_out_of_fold(est, names[keep])
            if v is None:  # refit per fold (the estimator has no out-of-fold decisions)
                v = out_of_fold(self._make_estimator, X, names, runs, keep, weights)
        except ClassifierError as exc:
            return None, f"out-of-fold score not computed: {exc}"
        return v, ""

    def _fit_report(
        self,
        records: R,
        keep: NDArray[np.bool_],
        segments: NDArray[Any],
        names: NDArray[Any],
        seconds: float,
        note: str = "",
    ) -> FitReport:
        """What a fit on ``records[keep]`` (labels ``names``, runs cut into ``segments``)
        did."""
        return FitReport(
            n_scans=len(records),
            n_unlabelled=int((~keep).sum()),
            n_fitted=int(keep.sum()),
            n_runs=len(records.run_names),
            n_segments=int(segments.max()) + 1 if segments.size else 0,
            class_counts={c: int((names[keep] == c).sum()) for c in self.classes_.tolist()},
            seconds=seconds,
            validation_note=note,
        )

    # ---------------------------------------------------------------- files
    def save(self, path: str | PathLike[str]) -> Path:
        """Write the fitted classifier to a skops file.

        Parameters
        ----------
        path : str or PathLike
            The model file to write.

        Returns
        -------
        Path
            The path written.
        """
        info = self._fitted()
        try:
            return save_model(self.estimator_, path, info.to_dict())
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc

    @staticmethod
    def _read(path: str | PathLike[str]) -> tuple[Any, Mapping[str, Any]]:
        """The estimator and the metadata of a model file (a :class:`ClassifierError` naming
        the file when it cannot be read)."""
        try:
            return load_model(path)
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc

    @staticmethod
    def _fitted_classes(path: str | PathLike[str], estimator: Any) -> NDArray[Any]:
        """``estimator.classes_`` of a loaded model (an error when it has fewer than two)."""
        raw = np.asarray(getattr(estimator, "classes_", None))
        if raw.ndim != 1 or raw.size < 2:
            raise ClassifierError(
                f"{path}: the estimator has no fitted classes (classes_ = {raw.tolist()!r}); "
                f"expected a fitted model with at least two"
            )
        return raw

    @staticmethod
    def _check_columns(path: str | PathLike[str], cols: Sequence[str], info: Metadata) -> None:
        if sorted(cols) != list(info.class_names):
            raise ClassifierError(
                f"{path}: the model's classes {list(cols)} differ from its metadata's "
                f"class_names {list(info.class_names)}"
            )

    def _smoke_test(self, path: str | PathLike[str]) -> None:
        """Classify one blank feature row: a file whose trusted types were filled with a
        broken state (tampered, or from another version) fails here with a clear error rather
        than with a traceback in the middle of a user's run."""
        n = getattr(self.estimator_, "n_features_in_", None)
        if not isinstance(n, int | np.integer) or n < 1:
            raise ClassifierError(
                f"{path}: the estimator does not say how many features it takes "
                f"(n_features_in_ = {n!r}); expected a fitted model"
            )
        try:
            p = self._smoke_proba(np.zeros((1, int(n))))
        except Exception as exc:  # any failure here means the file is unusable
            raise ClassifierError(
                f"{path}: the model cannot classify ({type(exc).__name__}: {exc}); the file is "
                f"damaged or was not written by {self.writer}"
            ) from exc
        if p.shape != (1, len(self.classes_)) or not np.isfinite(p).all():
            raise ClassifierError(
                f"{path}: the model's posteriors have shape {p.shape} or are not finite; "
                f"expected (1, {len(self.classes_)}) finite values"
            )


@dataclass(frozen=True)
class StampedPosterior:
    """One record's posterior from an online filter, tied to its record.

    Attributes
    ----------
    index : int
        The record's number, counted from 0 over every record pushed into this filter (runs
        and resets do not restart it; pushing the records of a set in stored order makes it
        the row index).
    stamp : object
        What the caller passed with the record (a ROS header stamp, a time), unchanged.
    proba : ndarray of shape (K,)
        Posterior in ``classes_`` order.
    ahead_m : float
        Metres driven past the record that the posterior has seen: 0 for the immediate one,
        >= the lag for a lagged one, less when a run's end flushed it.
    _classifier : FittedClassifier
        The classifier whose decision rule :attr:`label` applies (set by the filter).
    label : str
        (Property) the class by the model's decision rule
        (:meth:`FittedClassifier.decide`), computed when asked for.
    """

    index: int
    stamp: Any
    proba: NDArray[np.float64]
    ahead_m: float
    _classifier: FittedClassifier[Any, Any] = field(repr=False, compare=False)

    @property
    def label(self) -> str:
        """The class by the model's decision rule (the learned DBMM's F-bar offsets)."""
        return str(self._classifier.decide(self.proba[None, :])[0])


class OnlineBase:
    """The part of an online filter that does not depend on the input: the estimator's
    stepping, the reset and the stamped posteriors.

    Temporal estimators (DBMM, HMM) filter with their own online filter (``online()``), others
    classify each record on its own; either way the numbers are the batch
    ``predict_proba``'s on the same run. A subclass turns one input (a scan's ranges, an RGB-D
    frame) into the estimator's feature row and calls :meth:`_advance`.

    Parameters
    ----------
    classifier : FittedClassifier
        The fitted classifier whose estimator is stepped.

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        The classifier's classes, the column order of the posteriors.
    n_steps : int
        Records seen since the last :meth:`reset` (the current run's length).
    """

    def __init__(self, classifier: FittedClassifier[Any, Any]) -> None:
        classifier._fitted()
        self.classes_ = classifier.classes_
        self._clf = classifier
        est = classifier.estimator_
        self._can = capabilities_of(est)
        self._filter = est.online() if self._can.online else None
        self.n_steps = 0
        self._count = 0

    def reset(self) -> tuple[StampedPosterior, ...]:
        """Forget the past: the next record starts a new run.

        Returns
        -------
        tuple of StampedPosterior
            The posteriors still pending at the run's end (none without a lag).
        """
        if self._filter is not None:
            self._filter.reset()
        self.n_steps = 0
        return ()

    def _advance(self, x: NDArray[np.float64], step: float | None) -> NDArray[np.float64]:
        """The estimator's posterior (K,) after one more feature row ``x`` (F,), in the
        estimator's column order; ``step``: metres since the previous record (None: the
        model's mean training step)."""
        if self._filter is not None:
            raw = np.asarray(self._filter.update(x, step))
        else:
            raw = np.asarray(self._clf.estimator_.predict_proba(np.asarray(x)[None, :]))[0]
        self.n_steps += 1
        return raw

    def _in_classes(self, raw: NDArray[np.float64]) -> NDArray[np.float64]:
        """One posterior (K,) in the estimator's columns -> ``classes_`` order."""
        return self._clf._columns(np.asarray(raw)[None, :], None)[0]

    def _next_index(self) -> int:
        """The number of the next record (counted over every record pushed)."""
        index = self._count
        self._count += 1
        return index

    def _stamped(
        self, items: Sequence[tuple[Any, NDArray[np.float64], float]]
    ) -> tuple[StampedPosterior, ...]:
        """Posteriors in the estimator's columns with their (index, stamp) keys -> records."""
        if not items:
            return ()
        perm = self._clf._perm  # estimator columns -> classes_ order, as _columns does
        return tuple(
            StampedPosterior(int(key[0]), key[1], np.asarray(p)[perm], float(ahead), self._clf)
            for key, p, ahead in items
        )
