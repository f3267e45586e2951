"""Base classifiers, DBMM (``../shared/spec/dbmm.md``), baselines and model persistence.

Every model is a scikit-learn classifier on a feature matrix ``X (M, F)`` with labels
``y (M,)`` and, for the temporal models, the run of each row ``runs (M,)``:
``fit(X, y, runs=None)``, ``predict_proba(X, runs=None)``, ``predict(X, runs=None)``.
"""

from placelab.models.base import (
    CalibratedSVC,
    SubsetClassifier,
    align_proba,
    check_sample_weight,
    make_mlp,
    resolve_subset,
)
from placelab.models.capabilities import (
    Capabilities,
    DeclaresCapabilities,
    OutOfFold,
    capabilities_of,
)
from placelab.models.dbmm import DBMMClassifier, HMMClassifier, MixtureModel, OnlineFilter
from placelab.models.encoder import ScanEncoderClassifier
from placelab.models.errors import ModelError
from placelab.models.fusion import (
    FixedLagBuffer,
    dynamic_posterior,
    entropy_weights,
    fixed_lag,
    hmm_forward,
    mean_entropy,
)
from placelab.models.learned import LearnedDBMMClassifier, forward_backward
from placelab.models.persistence import TRUSTED_TYPES, load_model, save_model
from placelab.models.presets import (
    CUE_PRESETS,
    MODEL_DESCRIPTIONS,
    MODEL_NAMES,
    PROFILE_PRESETS,
    make_model,
)
from placelab.models.runtime import batch_jobs, reduced_set
from placelab.models.scoring import RunScorer
from placelab.models.trees import BoostedTreesClassifier

__all__ = [
    "CUE_PRESETS",
    "MODEL_DESCRIPTIONS",
    "MODEL_NAMES",
    "PROFILE_PRESETS",
    "TRUSTED_TYPES",
    "BoostedTreesClassifier",
    "CalibratedSVC",
    "Capabilities",
    "DBMMClassifier",
    "DeclaresCapabilities",
    "FixedLagBuffer",
    "HMMClassifier",
    "LearnedDBMMClassifier",
    "MixtureModel",
    "ModelError",
    "OnlineFilter",
    "OutOfFold",
    "RunScorer",
    "ScanEncoderClassifier",
    "SubsetClassifier",
    "align_proba",
    "batch_jobs",
    "capabilities_of",
    "check_sample_weight",
    "dynamic_posterior",
    "entropy_weights",
    "fixed_lag",
    "forward_backward",
    "hmm_forward",
    "load_model",
    "make_mlp",
    "make_model",
    "mean_entropy",
    "reduced_set",
    "resolve_subset",
    "save_model",
]
