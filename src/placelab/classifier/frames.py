"""The trained RGB-D place classifier: a fitted model + its LBP configuration, image size and
class names, fitted and applied on :class:`~placelab.scan.FrameSet`s (the frame counterpart of
:class:`~placelab.classifier.PlaceClassifier`; same model files, same predictions CSV)::

    clf = FrameClassifier("dbmm-learned-rgbd", lbp=LBPConfig(theta=2)).fit(train_frames)
    proba = clf.predict_proba(test_frames)    # (M, K), columns clf.classes_ (names)
    clf.classify(test_frames).write_csv("predictions.csv")
    clf.save("model.skops"); clf = FrameClassifier.load("model.skops")
    mine = clf.adapt(unlabelled_frames)       # self-training on the target frames
    live = clf.online(); p = live.update(grey, depth)   # one frame (H, W) x 2 -> (K,)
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
from placelab.classifier.fitted import FittedClassifier, OnlineBase, StampedPosterior
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import Validation, utc_now
from placelab.classifier.validation import labelled_segments
from placelab.features import FeatureError, LBPConfig, lbp_feature_names, lbp_features
from placelab.models import MODEL_NAMES, capabilities_of, make_model
from placelab.scan import UNLABELED, FrameSet

#: Preset fitted when no model is named (``placelab rgbd train``'s default).
DEFAULT_FRAME_MODEL = "dbmm-learned-rgbd"
#: ``kind`` of a frame model's metadata (laser model files have none).
FRAME_MODEL_KIND = "rgbd-frames"


@dataclass(frozen=True)
class FrameModelInfo:
    """What applying a fitted frame model needs, and what its file says about it.

    Attributes
    ----------
    model_name : str
        Preset name (``"dbmm-learned-rgbd"``).
    params : mapping
        The preset's parameters (JSON values).
    random_state : int or None
        Seed given to the preset.
    lbp : LBPConfig
        The LBP configuration of the features.
    image_size : tuple of int
        ``(width, height)`` of the training frames in pixels.
    class_names : tuple of str
        Sorted classes, the column order of ``predict_proba``.
    class_counts : mapping of str to int
        Labelled training frames per class.
    placelab_version, created : str
        Who fitted it and when (UTC, ``YYYY-MM-DDTHH:MM:SSZ``).
    validation : Validation or None
        The out-of-fold score of ``fit(..., validate=True)`` (None: not asked; written to the
        file only when set, so files without it read as before).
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
        """The metadata as JSON values (what the model file stores).

        Returns
        -------
        dict
            The fields by their file keys, with ``kind`` = :data:`FRAME_MODEL_KIND`.
        """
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
        """The metadata of a model file's JSON values.

        Parameters
        ----------
        d : mapping
            What :meth:`to_dict` wrote.
        source : str, default="<metadata>"
            The file, named in errors.

        Returns
        -------
        FrameModelInfo
            The record.

        Raises
        ------
        ClassifierError
            For a laser model's metadata or a missing or malformed field.
        """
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
                validation=(Validation.from_dict(d["validation"]) if d.get("validation") else None),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ClassifierError(f"{source}: bad frame-model metadata: {exc!r}") from exc


def _check_frames(frames: object) -> FrameSet:
    if not isinstance(frames, FrameSet):
        raise ClassifierError(f"frames: expected a FrameSet, got {type(frames).__name__}")
    return frames


class FrameClassifier(FittedClassifier[FrameSet, FrameModelInfo]):
    """A place classifier for RGB-D frames: LBP histograms of grey + depth -> a models preset.

    The shared fitted state, decisions, file, report, :meth:`adapt` and online stepping are
    :class:`~placelab.classifier.fitted.FittedClassifier`'s, as for
    :class:`~placelab.classifier.PlaceClassifier`; the same defaults (``random_state=None``)
    and the same column order (``classes_``: sorted class names).

    Parameters
    ----------
    model : str, default="dbmm-learned-rgbd"
        Preset name of :data:`placelab.models.MODEL_NAMES`.
    lbp : LBPConfig, optional
        The LBP configuration (theta, P, R, ...); default ``LBPConfig()``.
    params : mapping, optional
        Parameters set on the preset (``{"cv": 2}``).
    random_state : int, optional
        Seed of the preset's internal folds (None: not seeded, as :class:`PlaceClassifier`).

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        Class names, sorted; the column order of :meth:`predict_proba` (after :meth:`fit`
        or :meth:`load`).
    estimator_ : object
        The fitted estimator (fitted on class names).
    metadata : FrameModelInfo
        Preset, LBP configuration, image size, classes, version.
    fit_report_ : FitReport
        What the fit did (frames given, unlabelled ones left out, runs, classes, seconds;
        only after :meth:`fit`).
    adapt_report_ : AdaptReport
        How the pseudo-labels were chosen (only on a classifier returned by :meth:`adapt`;
        its ``n_scans`` counts frames).
    """

    what = "FrameClassifier"
    writer = "placelab rgbd train"
    noun = "frames"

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

    # ------------------------------------------------------------------ hooks of the base
    def _check_records(self, records: object) -> None:
        _check_frames(records)

    def _clone(self) -> FrameClassifier:
        return FrameClassifier(
            self.model, lbp=self.lbp, params=self.params, random_state=self.random_state
        )

    def _refit(self, adapted: FrameClassifier, records: FrameSet, X: NDArray[np.float64]) -> None:
        adapted.fit(records, features=X)

    # ------------------------------------------------------------------ fit / apply
    def features(self, frames: FrameSet) -> NDArray[np.float64]:
        """The LBP feature matrix of frames under this classifier's configuration.

        Parameters
        ----------
        frames : FrameSet
            The frames.

        Returns
        -------
        ndarray of shape (M, F)
            One row of LBP histograms per frame (columns: :func:`placelab.features.
            lbp_feature_names` of :attr:`lbp`).
        """
        return np.asarray(lbp_features(_check_frames(frames), self.lbp), dtype=np.float64)

    def _make_estimator(self) -> tuple[Any, str]:
        try:
            return make_model(self.model, random_state=self.random_state, **self.params), self.model
        except ValueError as exc:
            raise ClassifierError(str(exc)) from exc

    def fit(
        self, frames: FrameSet, *, features: ArrayLike | None = None, validate: bool = False
    ) -> FrameClassifier:
        """Fit on the labelled frames; unlabelled ones are left out and counted.

        Parameters
        ----------
        frames : FrameSet
            The training frames (at least two labelled classes).
        features : array-like of shape (M, F), optional
            The frames' LBP matrix when the caller has it already (from this classifier's
            ``lbp``).
        validate : bool, default=False
            Also compute an out-of-fold score (the learned DBMM's own out-of-fold decisions,
            else one refit per fold over the runs, as :meth:`PlaceClassifier.fit`) and store
            it as ``metadata.validation``; why there is none is
            ``fit_report_.validation_note``.

        Returns
        -------
        FrameClassifier
            ``self``, fitted, with :attr:`fit_report_`.
        """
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
        X = self._features(frames, features)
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

    def _features(self, frames: FrameSet, features: ArrayLike | None) -> NDArray[np.float64]:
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
        """Notes about frames the model may classify worse.

        Parameters
        ----------
        frames : FrameSet
            The frames to be classified.

        Returns
        -------
        list of str
            One note per concern (another image size than the training frames'); empty when
            there is none. :meth:`predict_proba` warns with them.
        """
        self._fitted()
        _check_frames(frames)
        h, w = frames.image_shape
        return self._size_notes(int(w), int(h))

    def _size_notes(self, w: int, h: int) -> list[str]:
        info = self._fitted()
        if (w, h) == info.image_size:
            return []
        return [
            f"frames of {w} x {h} pixels; the model was trained on {info.image_size[0]} x "
            f"{info.image_size[1]}: LBP at radius {info.lbp.R} px sees other structures at "
            f"another resolution"
        ]

    def predict_proba(
        self,
        frames: FrameSet,
        *,
        features: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        smooth: bool = False,
    ) -> NDArray[np.float64]:
        """Posterior of every frame; the temporal terms run within each run, in stored order.

        Warns (:class:`ClassifierWarning`) with the notes of :meth:`check_input`.

        Parameters
        ----------
        frames : FrameSet
            The frames to classify.
        features : array-like of shape (M, F), optional
            Their LBP matrix when the caller has it already.
        classes : sequence of str, optional
            Column order of the result: a superset of ``classes_`` in any order (unknown
            classes 0), as :meth:`PlaceClassifier.predict_proba`.
        smooth : bool, default=False
            Each frame conditioned on its whole run (forward-backward; offline labelling of
            recorded runs), for estimators with a smoother (the learned DBMM; the HMM's
            longest-lag fallback of the laser side needs odometry, which frames lack).

        Returns
        -------
        ndarray of shape (M, K)
            Posteriors, columns ``classes_`` (or ``classes``).
        """
        for note in self.check_input(frames):
            warnings.warn(note, ClassifierWarning, stacklevel=2)
        X = self._features(frames, features)
        return self.proba_from_features(
            X, runs=np.asarray(frames.runs), classes=classes, smooth=smooth
        )

    def proba_from_features(
        self,
        X: ArrayLike,
        *,
        runs: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        method: str = "predict_proba",
        smooth: bool = False,
    ) -> NDArray[np.float64]:
        """Posteriors of an LBP matrix the caller checked itself.

        Parameters
        ----------
        X : array-like of shape (M, F)
            LBP rows (this classifier's ``lbp``).
        runs : array-like of shape (M,), optional
            Run of each row: each run filtered on its own (None: one run).
        classes : sequence of str, optional
            Column order of the result, a superset of ``classes_`` in any order (unknown
            classes 0).
        method : str, default="predict_proba"
            The estimator's method (``"mixture_proba"``: DBMM's mixture without the temporal
            term).
        smooth : bool, default=False
            See :meth:`predict_proba` (``method="predict_proba"`` only).

        Returns
        -------
        ndarray of shape (M, K)
            Posteriors, columns ``classes_`` (or ``classes``).
        """
        self._fitted()
        x = np.asarray(X, dtype=np.float64)
        r = np.zeros(len(x), dtype=np.int64) if runs is None else np.asarray(runs)
        if method != "predict_proba":
            fn = getattr(self.estimator_, method, None)
            if fn is None:
                raise ClassifierError(f"{self.metadata.model_name} has no {method}()")
            if smooth:
                raise ClassifierError(f"smooth=True goes with predict_proba, not {method}")
            return self._columns(fn(x), classes)
        can = capabilities_of(self.estimator_)
        kwargs: dict[str, Any] = {"runs": r} if can.runs else {}
        if smooth:
            if not can.smooth:
                # the laser side falls back to the longest fixed lag, which is counted in
                # metres: frames are fitted and filtered without odometry
                raise ClassifierError(
                    f"{self.metadata.model_name} has no smoother (smooth=True); it needs a "
                    f"model with a forward-backward pass, such as dbmm-learned-rgbd"
                )
            kwargs["smooth"] = True
        return self._columns(self.estimator_.predict_proba(x, **kwargs), classes)

    def _smoke_proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.proba_from_features(X)

    def classify(
        self,
        frames: FrameSet,
        *,
        features: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        smooth: bool = False,
    ) -> ScanPredictions:
        """Posteriors and decisions with each frame's run, time, pose and own label.

        The predictions CSV schema of ``placelab classify`` (``scan_index`` is the frame
        index).

        Parameters
        ----------
        frames : FrameSet
            The frames to classify.
        features : array-like of shape (M, F), optional
            Their LBP matrix when the caller has it already.
        classes : sequence of str, optional
            Column order of the posteriors (a superset of ``classes_``).
        smooth : bool, default=False
            Posteriors smoothed over each whole run (:meth:`predict_proba`).

        Returns
        -------
        ScanPredictions
            The predictions record.
        """
        proba = self.predict_proba(frames, features=features, classes=classes, smooth=smooth)
        return self._predictions(frames, proba, classes)

    def online(self) -> FrameOnlineClassifier:
        """A filter that takes one frame at a time, with the numbers of batch
        :meth:`predict_proba` on the run.

        Returns
        -------
        FrameOnlineClassifier
            The filter, at the start of a run.
        """
        return FrameOnlineClassifier(self)

    # ------------------------------------------------------------------ files
    @classmethod
    def load(cls, path: str | PathLike[str]) -> FrameClassifier:
        """Read a file written by :meth:`save`.

        Parameters
        ----------
        path : str or PathLike
            The model file.

        Returns
        -------
        FrameClassifier
            The fitted classifier.

        Raises
        ------
        ClassifierError
            Naming the file, for a laser model, metadata that does not match the estimator,
            or an estimator that cannot classify.
        """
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


class FrameOnlineClassifier(OnlineBase):
    """One RGB-D frame at a time, with the posteriors of batch
    :meth:`FrameClassifier.predict_proba` on the same run.

    ``update(grey, depth)`` with one frame's images (as a :class:`~placelab.scan.FrameSet`
    row holds them) returns its posterior (K,) in ``classes_`` order; ``reset()`` at the start
    of every run. The LBP histograms of the frame are the per-input part; the estimator's
    stepping, the reset and the stamped posteriors are the shared
    :class:`~placelab.classifier.fitted.OnlineBase` (as the laser
    :class:`~placelab.classifier.OnlineClassifier`). The batch path steps the filter by the
    frames' order alone (no odometry), and so does this one.

    Parameters
    ----------
    classifier : FrameClassifier
        The fitted classifier (built by :meth:`FrameClassifier.online`).
    """

    def __init__(self, classifier: FrameClassifier) -> None:
        self._info = classifier._fitted()
        super().__init__(classifier)
        self._sizes_noted: set[tuple[int, int]] = set()

    def _row(self, grey: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
        """The LBP row (F,) of one frame, with the batch path's size note (once per size)."""
        g, d = np.asarray(grey), np.asarray(depth)
        if g.ndim != 2 or d.shape != g.shape:
            raise ClassifierError(
                f"one frame: expected grey and depth images of one shape (H, W), got "
                f"{g.shape} and {d.shape}"
            )
        h, w = g.shape
        if (w, h) not in self._sizes_noted:
            self._sizes_noted.add((w, h))
            clf = self._clf
            assert isinstance(clf, FrameClassifier)
            for note in clf._size_notes(w, h):
                warnings.warn(note, ClassifierWarning, stacklevel=3)
        try:
            x = lbp_features((g, d), self._info.lbp)[0]
        except FeatureError as exc:
            raise ClassifierError(f"one frame: {exc}") from exc
        return np.asarray(x, dtype=np.float64)

    def update(self, grey: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
        """The posterior after one more frame of the run.

        Parameters
        ----------
        grey : array-like of shape (H, W)
            The frame's grey image (uint8).
        depth : array-like of shape (H, W)
            Its depth image in millimetres (0 = missing).

        Returns
        -------
        ndarray of shape (K,)
            The frame's causal posterior in ``classes_`` order.
        """
        return self._in_classes(self._advance(self._row(grey, depth), None))

    def push(self, grey: ArrayLike, depth: ArrayLike, *, stamp: Any = None) -> StampedPosterior:
        """:meth:`update` with the frame's number and stamp (what a stream publishes).

        Parameters
        ----------
        grey : array-like of shape (H, W)
            The frame's grey image (uint8).
        depth : array-like of shape (H, W)
            Its depth image in millimetres (0 = missing).
        stamp : object, optional
            Anything that identifies the frame (returned with its posterior).

        Returns
        -------
        StampedPosterior
            The posterior with the frame's index (counted over every frame pushed) and stamp.
        """
        raw = self._advance(self._row(grey, depth), None)
        return self._stamped([((self._next_index(), stamp), raw, 0.0)])[0]
