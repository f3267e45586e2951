"""The trained RGB-D place classifier: a fitted model + its LBP configuration, image size and
class names, fitted and applied on :class:`~placelab.scan.FrameSet`s (the frame counterpart of
:class:`~placelab.classifier.PlaceClassifier`; same model files, same predictions CSV)::

    clf = FrameClassifier("dbmm-learned-rgbd", lbp=LBPConfig(theta=2)).fit(train_frames)
    proba = clf.predict_proba(test_frames)    # (M, K), columns clf.classes_ (names)
    clf.classify(test_frames).write_csv("predictions.csv")
    clf.save("model.skops"); clf = FrameClassifier.load("model.skops")
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab._version import __version__
from placelab.classifier.errors import ClassifierError, ClassifierWarning
from placelab.classifier.estimators import fit_estimator
from placelab.classifier.fitted import FittedClassifier
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import Validation, utc_now
from placelab.classifier.validation import labelled_segments
from placelab.features import LBPConfig, lbp_feature_names, lbp_features
from placelab.models import MODEL_NAMES, make_model
from placelab.scan import UNLABELED, FrameSet

#: Preset fitted when no model is named (``placelab rgbd train``'s default).
DEFAULT_FRAME_MODEL = "dbmm-learned-rgbd"
#: ``kind`` of a frame model's metadata (laser model files have none).
FRAME_MODEL_KIND = "rgbd-frames"


@dataclass(frozen=True)
class FrameModelInfo:
    """What applying a fitted frame model needs, and what its file says about it.

    Attributes:
        model_name: preset name (``"dbmm-learned-rgbd"``).
        params: the preset's parameters (JSON values).
        random_state: seed given to the preset.
        lbp: the LBP configuration of the features.
        image_size: ``(width, height)`` of the training frames (pixels).
        class_names: sorted classes, the column order of ``predict_proba``.
        class_counts: labelled training frames per class.
        placelab_version, created: who fitted it and when (UTC).
        validation: the out-of-fold score of ``fit(..., validate=True)`` (None: not asked;
            written to the file only when set, so files without it read as before).
    """

    model_name: str
    params: Mapping[str, Any]
    random_state: int | None
    lbp: LBPConfig
    image_size: tuple[int, int]
    class_names: tuple[str, ...]
    class_counts: Mapping[str, int] = field(default_factory=dict)
    placelab_version: str = __version__
    created: str = ""
    validation: Validation | None = None

    def to_dict(self) -> dict[str, Any]:
        d = {
            "kind": FRAME_MODEL_KIND, "model": self.model_name, "params": dict(self.params),
            "random_state": self.random_state, "lbp": self.lbp.to_dict(),
            "image_size": list(self.image_size), "class_names": list(self.class_names),
            "class_counts": dict(self.class_counts), "placelab_version": self.placelab_version,
            "created": self.created,
        }  # fmt: skip
        if self.validation is not None:
            d["validation"] = self.validation.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source: str = "<metadata>") -> FrameModelInfo:
        if d.get("kind") != FRAME_MODEL_KIND:
            raise ClassifierError(
                f"{source}: not an RGB-D frame model (metadata kind {d.get('kind')!r}, expected "
                f"{FRAME_MODEL_KIND!r}); a laser model is applied by 'placelab classify'"
            )
        try:
            w, h = (int(v) for v in d["image_size"])
            return cls(
                model_name=str(d["model"]),
                params=dict(d.get("params", {})),
                random_state=d.get("random_state"),
                lbp=LBPConfig.from_dict(dict(d["lbp"])),
                image_size=(w, h),
                class_names=tuple(str(c) for c in d["class_names"]),
                class_counts={str(k): int(v) for k, v in d.get("class_counts", {}).items()},
                placelab_version=str(d.get("placelab_version", "")),
                created=str(d.get("created", "")),
                validation=(
                    Validation.from_dict(d["validation"]) if d.get("validation") else None
                ),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ClassifierError(f"{source}: bad frame-model metadata: {exc!r}") from exc


def _check_frames(frames: object) -> FrameSet:
    if not isinstance(frames, FrameSet):
        raise ClassifierError(f"frames: expected a FrameSet, got {type(frames).__name__}")
    return frames


class FrameClassifier(FittedClassifier[FrameSet, FrameModelInfo]):
    """A place classifier for RGB-D frames (LBP histograms of grey + depth -> a models preset;
    the shared fitted state, decisions, file and report:
    :class:`~placelab.classifier.fitted.FittedClassifier`, as :class:`PlaceClassifier`).

    Parameters
    ----------
    model : str
        Preset name of :data:`placelab.models.MODEL_NAMES` (default ``dbmm-learned-rgbd``).
    lbp : LBPConfig, optional
        The LBP configuration (theta, P, R, ...); default ``LBPConfig()``.
    params : mapping, optional
        Parameters set on the preset (``{"cv": 2}``).
    random_state : int, optional
        Seed of the preset's internal folds (None: not seeded, as :class:`PlaceClassifier`).

    Attributes (after :meth:`fit` or :meth:`load`)
    ----------------------------------------------
    classes_ : (K,) str
        Class names, sorted; the column order of :meth:`predict_proba`.
    estimator_ :
        The fitted estimator (fitted on class names).
    metadata : FrameModelInfo
        Preset, LBP configuration, image size, classes, version.
    fit_report_ : FitReport
        What the fit did (frames given, unlabelled ones left out, runs, classes, seconds;
        only after :meth:`fit`).
    """

    what = "FrameClassifier"
    writer = "placelab rgbd train"

    def __init__(
        self,
        model: str = DEFAULT_FRAME_MODEL,
        *,
        lbp: LBPConfig | None = None,
        params: Mapping[str, Any] | None = None,
        random_state: int | None = None,
    ) -> None:
        self.model = model
        self.lbp = lbp if lbp is not None else LBPConfig()
        self.params = dict(params or {})
        self.random_state = random_state

    def _check_params(self) -> None:
        """The constructor's parameters, checked where scikit-learn checks them (at fit)."""
        if not isinstance(self.model, str) or self.model not in MODEL_NAMES:
            raise ClassifierError(
                f"model: expected a preset name, one of {sorted(MODEL_NAMES)}, got {self.model!r}"
            )
        if not isinstance(self.lbp, LBPConfig):
            raise ClassifierError(
                f"lbp: expected an LBPConfig, got {type(self.lbp).__name__} ({self.lbp!r})"
            )
        rs = self.random_state
        if rs is not None and (isinstance(rs, bool) or not isinstance(rs, int | np.integer)):
            raise ClassifierError(f"random_state: expected an integer or None, got {rs!r}")

    def _set_fitted(
        self, estimator: Any, column_names: Sequence[str], info: FrameModelInfo
    ) -> None:
        super()._set_fitted(estimator, column_names, info)
        self.model = info.model_name
        self.lbp = info.lbp
        self.params = dict(info.params)
        self.random_state = info.random_state

    # ------------------------------------------------------------------ fit / apply
    def features(self, frames: FrameSet) -> NDArray[np.float64]:
        """The LBP feature matrix (M, F) of ``frames`` under this classifier's configuration."""
        return np.asarray(lbp_features(_check_frames(frames), self.lbp), dtype=np.float64)

    def _make_estimator(self) -> tuple[Any, str]:
        try:
            return make_model(self.model, random_state=self.random_state, **self.params), self.model
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc

    def fit(
        self, frames: FrameSet, *, features: ArrayLike | None = None, validate: bool = False
    ) -> FrameClassifier:
        """Fit on the labelled frames; unlabelled ones are left out and counted in
        :attr:`fit_report_`. ``features`` (M, F): the frames' LBP matrix when the caller has it
        already (from this classifier's ``lbp``). ``validate``: also compute an out-of-fold
        score (the learned DBMM's own out-of-fold decisions, else one refit per fold over the
        runs, as :meth:`PlaceClassifier.fit`) and store it as ``metadata.validation``; why
        there is none is ``fit_report_.validation_note``."""
        self._check_params()
        _check_frames(frames)
        t0 = time.perf_counter()
        labels = np.asarray(frames.labels)
        keep = labels != UNLABELED
        if not keep.any():
            raise ClassifierError(
                f"{len(frames)} input frames, none labelled; training needs labelled frames "
                f"(a frame folder with labels.csv)"
            )
        names = np.asarray(frames.label_names).astype(str)
        present = sorted(set(names[keep].tolist()))
        if len(present) < 2:
            raise ClassifierError(
                f"{len(frames)} frames, {int(keep.sum())} labelled, classes {present}; training "
                f"needs labelled frames of at least two classes"
            )
        est, _ = self._make_estimator()
        X = self._matrix(frames, features)
        segments = labelled_segments(frames.runs, keep)
        fit_estimator(est, X[keep], names[keep], segments[keep], np.asarray(frames.runs)[keep])
        cols = [str(c) for c in np.asarray(est.classes_).tolist()]
        if sorted(cols) != present:
            raise ClassifierError(
                f"{self.model}: fitted classes {cols}, expected the training classes {present}"
            )
        h, w = frames.image_shape
        info = FrameModelInfo(
            model_name=self.model,
            params=self.params,
            random_state=self.random_state,
            lbp=self.lbp,
            image_size=(int(w), int(h)),
            class_names=tuple(present),
            class_counts={c: int((names[keep] == c).sum()) for c in present},
            created=utc_now(),
        )
        note = ""
        if validate:
            v, note = self._out_of_fold(est, X, names, np.asarray(frames.runs), keep)
            info = replace(info, validation=v)
        self._set_fitted(est, cols, info)
        self.fit_report_ = self._fit_report(
            frames, keep, segments, names, time.perf_counter() - t0, note
        )
        return self

    def _matrix(self, frames: FrameSet, features: ArrayLike | None) -> NDArray[np.float64]:
        if features is None:
            return self.features(frames)
        X = np.asarray(features, dtype=np.float64)
        n_feat = len(lbp_feature_names(self.lbp))
        if X.shape != (len(frames), n_feat):
            raise ClassifierError(
                f"features: shape {X.shape}, expected ({len(frames)}, {n_feat}) for "
                f"{len(frames)} frames under this LBP configuration"
            )
        bad = int((~np.isfinite(X)).sum())
        if bad:
            raise ClassifierError(
                f"features: {bad} values are not finite; expected the LBP histograms of the "
                f"frames (finite, >= 0)"
            )
        return X

    def check_input(self, frames: FrameSet) -> list[str]:
        """Notes about ``frames`` the model may classify worse (another image size than the
        training frames'); :meth:`predict_proba` warns with them."""
        info = self._fitted()
        _check_frames(frames)
        h, w = frames.image_shape
        if (w, h) == info.image_size:
            return []
        return [
            f"frames of {w} x {h} pixels; the model was trained on {info.image_size[0]} x "
            f"{info.image_size[1]}: LBP at radius {info.lbp.R} px sees other structures at "
            f"another resolution"
        ]

    def predict_proba(
        self, frames: FrameSet, *, features: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Posteriors (M, K), columns ``classes_``; the temporal terms run within each run."""
        for note in self.check_input(frames):
            warnings.warn(note, ClassifierWarning, stacklevel=2)
        X = self._matrix(frames, features)
        return self.proba_from_features(X, runs=np.asarray(frames.runs))

    def proba_from_features(
        self,
        X: ArrayLike,
        *,
        runs: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        method: str = "predict_proba",
    ) -> NDArray[np.float64]:
        """Posteriors (M, K) of an LBP matrix (M, F), columns ``classes_`` (or ``classes``, a
        superset of them in any order, unknown classes 0, as :class:`PlaceClassifier`);
        ``runs`` (M,): each run filtered on its own (None: one run). ``method``: the
        estimator's method (``"mixture_proba"``: DBMM's mixture without the temporal
        term)."""
        self._fitted()
        x = np.asarray(X, dtype=np.float64)
        r = np.zeros(len(x), dtype=np.int64) if runs is None else np.asarray(runs)
        if method == "predict_proba":
            raw = self.estimator_.predict_proba(x, runs=r)
        else:
            fn = getattr(self.estimator_, method, None)
            if fn is None:
                raise ClassifierError(f"{self.metadata.model_name} has no {method}()")
            raw = fn(x)
        return self._columns(raw, classes)

    def _smoke_proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.proba_from_features(X)

    def classify(self, frames: FrameSet, *, features: ArrayLike | None = None) -> ScanPredictions:
        """Posteriors and decisions with each frame's run, time, pose and own label (the
        predictions CSV schema of ``placelab classify``; ``scan_index`` is the frame index)."""
        return self._predictions(frames, self.predict_proba(frames, features=features))

    # ------------------------------------------------------------------ files
    @classmethod
    def load(cls, path: str | PathLike[str]) -> FrameClassifier:
        """Read a file written by :meth:`save` (refuses laser models, naming the file)."""
        est, meta = cls._read(path)
        info = FrameModelInfo.from_dict(meta, source=str(path))
        cols = [str(c) for c in cls._fitted_classes(path, est).tolist()]
        cls._check_columns(path, cols, info)
        clf = cls(info.model_name, lbp=info.lbp, random_state=info.random_state,
                  params=info.params)  # fmt: skip
        clf._set_fitted(est, cols, info)
        clf._smoke_test(path)
        return clf

    def __repr__(self) -> str:
        info = getattr(self, "metadata", None)
        if info is None:
            return f"FrameClassifier(model={self.model!r}, theta={self.lbp.theta}, unfitted)"
        return (
            f"FrameClassifier({info.model_name}, theta={info.lbp.theta}, classes="
            f"{self.classes_.tolist()}, {info.image_size[0]} x {info.image_size[1]})"
        )
