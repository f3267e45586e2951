"""The trained place classifier: a fitted model together with everything needed to apply it to
new scans (feature configuration, beam layout, range limits, class names, placelab version).

Sits between :mod:`placelab.models` (estimators on feature matrices) and
:mod:`placelab.evaluation`::

    clf = PlaceClassifier("dbmm", random_state=0).fit(train_scans)
    proba = clf.predict_proba(test_scans)      # (M, K), columns clf.classes_ (names)
    clf.save("model.skops"); clf = PlaceClassifier.load("model.skops")
    live = clf.online(); live.reset(); p = live.update(ranges)   # one scan (N,) -> (K,)

:class:`FrameClassifier` is the same for RGB-D frames (LBP features, ``FrameSet``; its
``online()`` takes one frame's grey and depth images).
"""

from placelab.classifier.align import (
    ALIGN_METHODS,
    DEFAULT_PRIOR_SCANS,
    FeatureStats,
    RunningStandardiser,
    align_features,
    running_standardise,
)
from placelab.classifier.core import (
    DEFAULT_MODEL,
    DEFAULT_RANGE_CAP,
    DEFAULT_RELATIVE_CAP,
    DEFAULT_TRAIN_CAPS,
    OnlineClassifier,
    OnlineStep,
    PlaceClassifier,
    default_feature_config,
    known_steps,
)
from placelab.classifier.errors import ClassifierError, ClassifierWarning
from placelab.classifier.estimators import proba_for
from placelab.classifier.fitted import StampedPosterior
from placelab.classifier.frames import (
    DEFAULT_FRAME_MODEL,
    FRAME_MODEL_KIND,
    FrameClassifier,
    FrameModelInfo,
    FrameOnlineClassifier,
)
from placelab.classifier.lookup import MapLookupClassifier, lookup_one_hot
from placelab.classifier.mixed import (
    DEFAULT_REAL_ALIGN,
    DEFAULT_REAL_BALANCE,
    DEFAULT_REAL_SHARE,
    REAL_BALANCES,
    RealMix,
    fit_with_real,
    join_real,
    real_share_weights,
)
from placelab.classifier.predictions import PREDICTION_COLUMNS, ScanPredictions
from placelab.classifier.ready import (
    READY_SPECS,
    ReadyModel,
    ReadySpec,
    choose_ready_model,
    load_ready_model,
    ready_model_for,
    ready_models,
)
from placelab.classifier.records import (
    CLASSIFIER_FORMAT,
    AdaptReport,
    ClassScore,
    FitReport,
    ModelInfo,
    Validation,
)
from placelab.classifier.subset import (
    HALL_CLASS,
    OPEN_SHARE_MIN,
    ClassChoice,
    RestrictedClassifier,
    choose_classes,
    restrict_classes,
)
from placelab.classifier.validation import labelled_segments, out_of_fold, validation_folds

__all__ = [
    "ALIGN_METHODS",
    "CLASSIFIER_FORMAT",
    "DEFAULT_FRAME_MODEL",
    "DEFAULT_MODEL",
    "DEFAULT_PRIOR_SCANS",
    "DEFAULT_RANGE_CAP",
    "DEFAULT_REAL_ALIGN",
    "DEFAULT_REAL_BALANCE",
    "DEFAULT_REAL_SHARE",
    "DEFAULT_RELATIVE_CAP",
    "DEFAULT_TRAIN_CAPS",
    "FRAME_MODEL_KIND",
    "HALL_CLASS",
    "OPEN_SHARE_MIN",
    "PREDICTION_COLUMNS",
    "READY_SPECS",
    "REAL_BALANCES",
    "AdaptReport",
    "ClassChoice",
    "ClassScore",
    "ClassifierError",
    "ClassifierWarning",
    "FeatureStats",
    "FitReport",
    "FrameClassifier",
    "FrameModelInfo",
    "FrameOnlineClassifier",
    "MapLookupClassifier",
    "ModelInfo",
    "OnlineClassifier",
    "OnlineStep",
    "PlaceClassifier",
    "ReadyModel",
    "ReadySpec",
    "RealMix",
    "RestrictedClassifier",
    "RunningStandardiser",
    "ScanPredictions",
    "StampedPosterior",
    "Validation",
    "align_features",
    "choose_classes",
    "choose_ready_model",
    "default_feature_config",
    "fit_with_real",
    "join_real",
    "known_steps",
    "labelled_segments",
    "load_ready_model",
    "lookup_one_hot",
    "out_of_fold",
    "proba_for",
    "ready_model_for",
    "ready_models",
    "real_share_weights",
    "restrict_classes",
    "running_standardise",
    "validation_folds",
]
