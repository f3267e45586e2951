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
from collections.abc import Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab._version import __version__
from placelab.classifier.errors import ClassifierError, ClassifierWarning
from placelab.classifier.estimators import decide_by_estimator
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import utc_now
from placelab.classifier.validation import labelled_segments
from placelab.features import LBPConfig, lbp_feature_names, lbp_features
from placelab.models import load_model, make_model, save_model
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

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": FRAME_MODEL_KIND, "model": self.model_name, "params": dict(self.params),
            "random_state": self.random_state, "lbp": self.lbp.to_dict(),
            "image_size": list(self.image_size), "class_names": list(self.class_names),
            "class_counts": dict(self.class_counts), "placelab_version": self.placelab_version,
            "created": self.created,
        }  # fmt: skip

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
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ClassifierError(f"{source}: bad frame-model metadata: {exc!r}") from exc


def _check_frames(frames: object) -> FrameSet:
    if not isinstance(frames, FrameSet):
        raise ClassifierError(f"expected a FrameSet, got {type(frames).__name__}")
    return frames


class FrameClassifier:
    """A place classifier for RGB-D frames (LBP histograms of grey + depth -> a models preset).

    Parameters
    ----------
    model : preset name of :data:`placelab.models.MODEL_NAMES` (default ``dbmm-learned-rgbd``).
    lbp : the LBP configuration (theta, P, R, ...).
    random_state : seed of the preset.
    params : parameters set on the preset (``{"cv": 2}``).

    Attributes after :meth:`fit`: ``estimator_`` (fitted on class names), ``classes_`` (sorted
    names, the columns of :meth:`predict_proba`), ``metadata`` (:class:`FrameModelInfo`).
    """

    def __init__(
        self,
        model: str = DEFAULT_FRAME_MODEL,
        *,
        lbp: LBPConfig | None = None,
        random_state: int | None = 0,
        params: Mapping[str, Any] | None = None,
    ) -> None:
        self.model = model
        self.lbp = lbp if lbp is not None else LBPConfig()
        self.random_state = random_state
        self.params = dict(params or {})

    # ------------------------------------------------------------------ fit / apply
    def features(self, frames: FrameSet) -> NDArray[np.float64]:
        """The LBP feature matrix (M, F) of ``frames`` under this classifier's configuration."""
        return np.asarray(lbp_features(_check_frames(frames), self.lbp), dtype=np.float64)

    def fit(self, frames: FrameSet, *, features: ArrayLike | None = None) -> FrameClassifier:
        """Fit on the labelled frames (unlabelled ones are left out; ``fit_seconds_`` and
        ``n_unlabelled_`` say what happened). ``features``: the frames' (M, F) LBP matrix when
        the caller has it already."""
        _check_frames(frames)
        labels = np.asarray(frames.labels)
        keep = labels != UNLABELED
        names = np.asarray(frames.label_names).astype(str)
        present = sorted(set(names[keep].tolist()))
        if len(present) < 2:
            raise ClassifierError(
                f"{len(frames)} frames, {int(keep.sum())} labelled, classes {present}; training "
                f"needs labelled frames of at least two classes"
            )
        t0 = time.perf_counter()
        try:
            est = make_model(self.model, random_state=self.random_state, **self.params)
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc
        X = self._matrix(frames, features)
        segments = labelled_segments(frames.runs, keep)
        est.fit(X[keep], names[keep], runs=segments[keep])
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
        self._set_fitted(est, info)
        self.n_unlabelled_ = int((~keep).sum())
        self.fit_seconds_ = time.perf_counter() - t0
        return self

    def _set_fitted(self, est: Any, info: FrameModelInfo) -> None:
        cols = [str(c) for c in np.asarray(est.classes_).tolist()]
        if sorted(cols) != list(info.class_names):
            raise ClassifierError(
                f"the model's classes {cols} differ from the class names {list(info.class_names)}"
            )
        self.estimator_ = est
        self.metadata = info
        self.classes_ = np.asarray(info.class_names, dtype=str)
        # estimator column of each sorted class
        self._perm = np.array([cols.index(c) for c in info.class_names], dtype=np.int64)

    def _fitted(self) -> FrameModelInfo:
        info = getattr(self, "metadata", None)
        if info is None:
            raise ClassifierError("this FrameClassifier is not fitted yet; call fit() or load()")
        return info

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
        return X

    def predict_proba(
        self, frames: FrameSet, *, features: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Posteriors (M, K), columns ``classes_``; the temporal terms run within each run."""
        info = self._fitted()
        _check_frames(frames)
        h, w = frames.image_shape
        if (w, h) != info.image_size:
            warnings.warn(
                f"frames of {w} x {h} pixels; the model was trained on {info.image_size[0]} x "
                f"{info.image_size[1]}: LBP at radius {info.lbp.R} px sees other structures at "
                f"another resolution",
                ClassifierWarning,
                stacklevel=2,
            )
        X = self._matrix(frames, features)
        raw = self.estimator_.predict_proba(X, runs=np.asarray(frames.runs))
        return np.asarray(raw, dtype=np.float64)[:, self._perm]

    def decide(self, proba: ArrayLike) -> NDArray[np.str_]:
        """Class names (M,) for posteriors (M, K) in ``classes_`` order: the model's own
        decision rule where it has one (the learned DBMM's F-bar offsets), else the arg-max."""
        self._fitted()
        p = np.asarray(proba, dtype=np.float64)
        return decide_by_estimator(self.estimator_, p, self.classes_, self._perm)

    def predict(self, frames: FrameSet, *, features: ArrayLike | None = None) -> NDArray[np.str_]:
        """The class name (M,) of every frame by the model's decision rule."""
        return self.decide(self.predict_proba(frames, features=features))

    def classify(self, frames: FrameSet, *, features: ArrayLike | None = None) -> ScanPredictions:
        """Posteriors and decisions with each frame's run, time, pose and own label (the
        predictions CSV schema of ``placelab classify``; ``scan_index`` is the frame index)."""
        proba = self.predict_proba(frames, features=features)
        lut = {c: k for k, c in enumerate(self.classes_.tolist())}
        return ScanPredictions(
            class_names=tuple(self.classes_.tolist()),
            proba=proba,
            decisions=np.array([lut[str(c)] for c in self.decide(proba)], dtype=np.int64),
            true_labels=np.asarray(frames.label_names, dtype=str),
            runs=np.asarray(frames.runs, dtype=str),
            timestamps=np.asarray(frames.timestamps, dtype=np.float64),
            poses=None if frames.poses is None else np.asarray(frames.poses, dtype=np.float64),
        )

    # ------------------------------------------------------------------ files
    def save(self, path: str | PathLike[str]) -> Path:
        """Write the fitted classifier to a skops file (as :class:`PlaceClassifier`)."""
        info = self._fitted()
        try:
            return save_model(self.estimator_, path, info.to_dict())
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc

    @classmethod
    def load(cls, path: str | PathLike[str]) -> FrameClassifier:
        """Read a file written by :meth:`save` (refuses laser models, naming the file)."""
        try:
            est, meta = load_model(path)
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc
        info = FrameModelInfo.from_dict(meta, source=str(path))
        clf = cls(info.model_name, lbp=info.lbp, random_state=info.random_state,
                  params=info.params)  # fmt: skip
        clf._set_fitted(est, info)
        return clf

    def __repr__(self) -> str:
        info = getattr(self, "metadata", None)
        if info is None:
            return f"FrameClassifier(model={self.model!r}, theta={self.lbp.theta}, unfitted)"
        return (
            f"FrameClassifier({info.model_name}, theta={info.lbp.theta}, classes="
            f"{self.classes_.tolist()}, {info.image_size[0]} x {info.image_size[1]})"
        )
