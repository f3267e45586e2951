"""What every fitted place classifier has, whatever its records: the fitted estimator and its
metadata, ``classes_`` (sorted names, the column order of the posteriors), the decision rule,
the predictions record, the fit report, the model file and the check of a loaded file.

:class:`~placelab.classifier.PlaceClassifier` (laser scans) and
:class:`~placelab.classifier.FrameClassifier` (RGB-D frames) are the two subclasses; each adds
its features, its input checks and its metadata record (:class:`~placelab.classifier.ModelInfo`,
:class:`~placelab.classifier.FrameModelInfo`), so the conversions (estimator columns to class
order, posteriors to decisions, files to classifiers) exist once for both.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any, ClassVar, Generic, Protocol, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.errors import ClassifierError
from placelab.classifier.estimators import decide_by_estimator, proba_for
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import FitReport, Validation
from placelab.classifier.validation import out_of_fold, own_out_of_fold
from placelab.models import load_model, save_model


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


class Metadata(Protocol):
    """What the base reads of a fitted classifier's metadata record."""

    @property
    def class_names(self) -> tuple[str, ...]: ...

    def to_dict(self) -> dict[str, Any]: ...


R = TypeVar("R", bound=Records)
I = TypeVar("I", bound=Metadata)  # noqa: E741


class FittedClassifier(ABC, Generic[R, I]):
    """The fitted state and the methods that depend on nothing else.

    Attributes (after ``fit`` or ``load``)
    --------------------------------------
    classes_ : (K,) str
        Class names, sorted; the column order of ``predict_proba``.
    estimator_ :
        The fitted estimator (fitted on class names).
    metadata :
        The subclass's metadata record (what applying the model needs, what its file says).
    fit_report_ : FitReport
        What the fit did (only after ``fit``).
    """

    #: the class's name in messages (``"PlaceClassifier"``)
    what: ClassVar[str]
    #: the command whose model files it reads, in messages (``"placelab train"``)
    writer: ClassVar[str]

    classes_: NDArray[np.str_]
    estimator_: Any
    metadata: I
    fit_report_: FitReport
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

    # ---------------------------------------------------------------- apply
    def _columns(self, raw: NDArray[Any], classes: Sequence[str] | None) -> NDArray[np.float64]:
        """The estimator's posteriors (M, K) in ``classes_`` order, or in the order of
        ``classes`` (a superset of ``classes_``; unknown classes 0)."""
        p = np.asarray(raw, dtype=np.float64)[:, self._perm]
        return p if classes is None else proba_for(p, self.classes_, classes)

    @abstractmethod
    def predict_proba(
        self, records: R, *, features: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Posterior (M, K) of every record, columns in ``classes_`` order."""

    @abstractmethod
    def _smoke_proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Posteriors (M, K) of feature rows (M, F) as the estimator takes them (one run)."""

    def predict(self, records: R, *, features: ArrayLike | None = None) -> NDArray[np.str_]:
        """The class name (M,) of every record by the model's decision rule (:meth:`decide`)."""
        return self.decide(self.predict_proba(records, features=features))

    def decide(self, proba: ArrayLike, *, classes: Sequence[str] | None = None) -> NDArray[np.str_]:
        """Class names (M,) for posteriors (M, K) of :meth:`predict_proba` (columns in
        ``classes_`` order, or in ``classes`` order when given): the estimator's own decision
        rule where it has one (``decide``: the learned DBMM's per-class F-bar offsets), else
        the most probable class. A class of ``classes`` the model does not know is never
        chosen."""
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
        """Write the fitted classifier to a skops file; returns the path."""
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
