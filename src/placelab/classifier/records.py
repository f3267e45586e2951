"""Typed records of the trained-classifier layer: what a model file says about its model
(:class:`ModelInfo`) and what a fit did (:class:`FitReport`). JSON only at the file edge."""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from placelab.classifier.align import FeatureStats
from placelab.classifier.errors import ClassifierError
from placelab.features import FeatureConfig
from placelab.scan import BeamLayout

#: Version of the metadata a model file carries (``metadata["classifier_format"]``).
#: 1: written by ``placelab train`` before the classifier layer existed (no version key; the
#: estimator was fitted on integer codes into ``class_names``). 2: estimator fitted on class
#: names, ``class_names`` are its ``classes_``.
CLASSIFIER_FORMAT = 2
#: Metadata versions this placelab reads.
READABLE_FORMATS = (1, 2)


def utc_now() -> str:
    """The current UTC time as ``YYYY-MM-DDTHH:MM:SSZ``."""
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclass(frozen=True)
class ClassScore:
    """One class's out-of-fold scores (percent) and its number of scans.

    Attributes
    ----------
    precision : float
        Precision (percent).
    recall : float
        Recall (percent).
    f_measure : float
        F-measure (percent).
    support : int
        The class's number of scans.
    """

    precision: float
    recall: float
    f_measure: float
    support: int


@dataclass(frozen=True)
class Validation:
    """An out-of-fold score of a model, computed at training time and stored in its file.

    Every labelled training scan is predicted by a copy of the estimator fitted without the
    fold it belongs to (folds group whole runs, so a scan is never scored by a model that saw
    its neighbours), then scored as in :mod:`placelab.evaluation.metrics`.

    Attributes
    ----------
    protocol : str
        How the folds were formed, e.g. ``"GroupKFold over runs, 2 folds"``.
    n : int
        Scans scored.
    class_names : tuple of str
        The classes (rows/columns of ``confusion``).
    per_class : Mapping[str, ClassScore]
        ``{class: ClassScore}`` (percent).
    f_bar : float
        Mean F-measure over the classes (percent).
    accuracy : float
        Percent.
    confusion : tuple of tuple of int
        ``(K, K)`` counts as nested tuples, rows true class, columns predicted.
    """

    protocol: str
    n: int
    class_names: tuple[str, ...]
    per_class: Mapping[str, ClassScore]
    f_bar: float
    accuracy: float
    confusion: tuple[tuple[int, ...], ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "protocol": self.protocol,
            "n": self.n,
            "class_names": list(self.class_names),
            "per_class": {
                c: {
                    "precision": v.precision,
                    "recall": v.recall,
                    "f_measure": v.f_measure,
                    "support": v.support,
                }
                for c, v in self.per_class.items()
            },
            "f_bar": self.f_bar,
            "accuracy": self.accuracy,
            "confusion": [list(r) for r in self.confusion],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Validation:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : Mapping[str, Any]
            The dict :meth:`to_dict` writes.

        Returns
        -------
        Validation
            The record.
        """
        return cls(
            protocol=str(d["protocol"]),
            n=int(d["n"]),
            class_names=tuple(str(c) for c in d["class_names"]),
            per_class={
                str(c): ClassScore(
                    float(v["precision"]), float(v["recall"]), float(v["f_measure"]),
                    int(v["support"]),
                )
                for c, v in d["per_class"].items()
            },
            f_bar=float(d["f_bar"]),
            accuracy=float(d["accuracy"]),
            confusion=tuple(tuple(int(x) for x in r) for r in d["confusion"]),
        )

    @classmethod
    def from_predictions(
        cls, protocol: str, y_true: Sequence[str], y_pred: Sequence[str], classes: Sequence[str]
    ) -> Validation:
        """Score out-of-fold predictions (class names) over ``classes`` (scikit-learn's
        ``precision_recall_fscore_support``; every class has support, as each is a training
        class, so F-bar is the macro average -- the convention of placelab.evaluation).

        Parameters
        ----------
        protocol : str
            How the folds were formed (stored as :attr:`protocol`).
        y_true : sequence of str
            ``(M,)`` true class names.
        y_pred : sequence of str
            ``(M,)`` out-of-fold predicted class names.
        classes : sequence of str
            The classes scored, in the order of the confusion matrix.

        Returns
        -------
        Validation
            The scores.
        """
        from sklearn.metrics import confusion_matrix, precision_recall_fscore_support

        labels = list(classes)
        p, r, f, s = precision_recall_fscore_support(
            y_true, y_pred, labels=labels, zero_division=0
        )
        cm = confusion_matrix(y_true, y_pred, labels=labels)
        present = s > 0
        return cls(
            protocol=protocol,
            n=len(y_true),
            class_names=tuple(labels),
            per_class={
                c: ClassScore(100 * float(p[k]), 100 * float(r[k]), 100 * float(f[k]), int(s[k]))
                for k, c in enumerate(labels)
            },
            f_bar=100 * float(f[present].mean()) if present.any() else float("nan"),
            accuracy=100 * float(np.trace(cm)) / max(int(cm.sum()), 1),
            confusion=tuple(tuple(int(x) for x in row) for row in cm),
        )


@dataclass(frozen=True)
class ModelInfo:
    """Everything needed to apply a fitted estimator to new scans correctly, and what a reader
    of a model file wants to know about it.

    Attributes
    ----------
    model_name : str
        Preset name (``"dbmm"``) or the estimator's class name.
    params : Mapping[str, Any]
        The preset's parameters (``{"time_slice": 2}``); JSON values.
    random_state : int or None
        Seed given to the preset (None: not seeded).
    feature_config : FeatureConfig
        How ranges were cleaned before the features.
    layout : BeamLayout
        Beam layout of the training scans; the features depend on it.
    range_min, range_max : float
        Sensor range limits of the training scans (m).
    class_names : tuple of str
        The classes (sorted), in the order of ``predict_proba``'s columns.
    placelab_version : str
        Version that fitted the model.
    created : str, default=""
        UTC time of the fit, ``YYYY-MM-DDTHH:MM:SSZ``.
    class_counts : Mapping[str, Mapping[str, int]], default={}
        ``{run: {class: count}}`` of the training input (with ``"unlabeled"``).
    inputs : tuple of str, default=()
        The files the training scans came from (as given), if known.
    format_version : int, default=CLASSIFIER_FORMAT
        Metadata version (:data:`CLASSIFIER_FORMAT` when written now).
    validation : Validation or None, default=None
        The out-of-fold score computed by ``fit(..., validate=True)``; None when not computed
        (and in files written before it existed).
    speed : float or None, default=None
        Mean speed of the training runs (m/s: metres between poses over seconds between
        timestamps); turns the time between two scans into metres driven where an input has
        timestamps but no poses (a bag without odometry, the ROS node). None: not known (no
        poses or times in training, or a file written before it existed).
    feature_stats : FeatureStats or None, default=None
        Mean, spread and correlations of the fitted scans' features, what label-free
        alignment maps a target log onto (:mod:`placelab.classifier.align`); None in files
        written before it existed.
    """

    model_name: str
    params: Mapping[str, Any]
    random_state: int | None
    feature_config: FeatureConfig
    layout: BeamLayout
    range_min: float
    range_max: float
    class_names: tuple[str, ...]
    placelab_version: str
    created: str = ""
    class_counts: Mapping[str, Mapping[str, int]] = field(default_factory=dict)
    inputs: tuple[str, ...] = ()
    format_version: int = CLASSIFIER_FORMAT
    validation: Validation | None = None
    speed: float | None = None
    feature_stats: FeatureStats | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON-like dict stored in a model file (keys as ``placelab train`` always wrote
        them, plus ``classifier_format``)."""
        return {
            "classifier_format": self.format_version,
            "placelab_version": self.placelab_version,
            "created": self.created,
            "model": self.model_name,
            "params": dict(self.params),
            "seed": self.random_state,
            "feature_config": self.feature_config.to_dict(),
            "layout": self.layout.to_dict(),
            "range_min": self.range_min,
            "range_max": self.range_max,
            "class_names": list(self.class_names),
            "class_counts": {r: dict(c) for r, c in self.class_counts.items()},
            "inputs": list(self.inputs),
            "validation": None if self.validation is None else self.validation.to_dict(),
            "speed": self.speed,
            "feature_stats": None if self.feature_stats is None else self.feature_stats.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source: str = "model metadata") -> ModelInfo:
        """Inverse of :meth:`to_dict`; also reads format-1 metadata (no ``classifier_format``).

        Parameters
        ----------
        d : Mapping[str, Any]
            The metadata dict of a model file.
        source : str, default="model metadata"
            What the dict came from (a file name), for the error messages.

        Returns
        -------
        ModelInfo
            The record.

        Raises
        ------
        ClassifierError
            Naming ``source`` for a newer/unknown format version or a missing field.
        """
        version = d.get("classifier_format", 1)
        if version not in READABLE_FORMATS:
            raise ClassifierError(
                f"{source}: classifier format version {version!r}; this placelab reads versions "
                f"{', '.join(map(str, READABLE_FORMATS))} (a newer placelab wrote it?)"
            )
        missing = [k for k in ("layout", "class_names", "feature_config") if k not in d]
        if missing:
            raise ClassifierError(
                f"{source}: model metadata lacks {', '.join(map(repr, missing))}; was it "
                f"written by placelab train?"
            )
        try:
            return cls(
                model_name=str(d.get("model", "")),
                params=dict(d.get("params") or {}),
                random_state=d.get("seed"),
                feature_config=FeatureConfig.from_dict(d["feature_config"]),
                layout=BeamLayout.from_dict(d["layout"]),
                range_min=float(d.get("range_min", 0.0)),
                range_max=float(d["range_max"]) if d.get("range_max") is not None else float("nan"),
                class_names=tuple(str(c) for c in d["class_names"]),
                placelab_version=str(d.get("placelab_version", "")),
                created=str(d.get("created", "")),
                class_counts=dict(d.get("class_counts") or {}),
                inputs=tuple(str(p) for p in d.get("inputs") or ()),
                format_version=int(version),
                validation=(
                    Validation.from_dict(d["validation"]) if d.get("validation") else None
                ),
                speed=None if d.get("speed") is None else float(d["speed"]),
                feature_stats=(
                    FeatureStats.from_dict(d["feature_stats"]) if d.get("feature_stats") else None
                ),
            )
        except ClassifierError:
            raise
        # the scan/features layers' errors are ValueErrors; KeyError: a stored record lacks a key
        except (ValueError, TypeError, KeyError) as exc:
            raise ClassifierError(f"{source}: bad model metadata: {exc}") from exc


@dataclass(frozen=True)
class FitReport:
    """What ``fit`` did with its input (:meth:`PlaceClassifier.fit`, and
    :meth:`FrameClassifier.fit`, where "scans" below means frames; the field names are shared).

    Attributes
    ----------
    n_scans : int
        Scans (or frames) given.
    n_unlabelled : int
        Scans without a label, left out of the fit (never silently).
    n_fitted : int
        Scans the estimator was fitted on (``n_scans - n_unlabelled``).
    n_runs : int
        Runs of the input.
    n_segments : int
        Labelled stretches the estimator saw as runs (a run is split where unlabelled scans
        were left out, so no transition joins scans that were not neighbours).
    class_counts : Mapping[str, int]
        ``{class: labelled scans}`` of the fitted scans.
    seconds : float
        Wall time of feature extraction and fit, with the validation when asked (s).
    validation_note : str, default=""
        Why ``fit(..., validate=True)`` stored no out-of-fold score (e.g. a fold without two
        classes to fit on); empty when it did or was not asked.
    """

    n_scans: int
    n_unlabelled: int
    n_fitted: int
    n_runs: int
    n_segments: int
    class_counts: Mapping[str, int]
    seconds: float
    validation_note: str = ""

    @property
    def unlabelled_note(self) -> str:
        """The note that counts the input scans left out for want of a label ("" when every
        scan was labelled): a scan that does not take part must never vanish silently."""
        if not self.n_unlabelled:
            return ""
        return (
            f"{self.n_unlabelled} of {self.n_scans} input scans are unlabelled and left out "
            f"of training ({self.n_segments} labelled stretch(es) in {self.n_runs} run(s))"
        )


@dataclass(frozen=True)
class AdaptReport:
    """What ``adapt`` did with the unlabelled target records: the scans of
    :meth:`PlaceClassifier.adapt` or the frames of :meth:`FrameClassifier.adapt` (one
    implementation, :meth:`~placelab.classifier.fitted.FittedClassifier.adapt`; "scans" below
    means frames on the RGB-D side, the field names are shared).

    Attributes
    ----------
    n_scans : int
        Target scans (or frames) given.
    n_pseudo : int
        Scans whose pseudo-label the adapted model was fitted on.
    n_low_confidence : int
        Scans left out because their smoothed posterior's largest value was below
        ``confidence`` (never silently: counted here).
    n_rare_class : int
        Scans left out because their pseudo-label's class had fewer than ``min_scans``
        confident scans (the adapted model does not know that class).
    class_counts : Mapping[str, int]
        ``{class: pseudo-labelled scans}`` the adapted model was fitted on.
    dropped_classes : tuple of str
        Classes of the source model the adapted model does not have.
    source_classes : tuple of str
        The classes of the source model.
    seconds : float
        Wall time of the pseudo-labelling and the fit (s).
    """

    n_scans: int
    n_pseudo: int
    n_low_confidence: int
    n_rare_class: int
    class_counts: Mapping[str, int]
    dropped_classes: tuple[str, ...]
    source_classes: tuple[str, ...]
    seconds: float
