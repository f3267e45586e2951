"""The 50 B & P laser place features of docs/features.md.

``B`` features (x1..x39) are computed on the raw beams, ``P`` features (x40..x50) on the polygon
of the beam end points. Typical use::

    X = extract_features(scans)                      # (M, 50), columns FEATURE_NAMES
    XB = X[:, subset_indices("B")]                   # the 39 B features
    fx = FeatureExtractor(layout, 0.02, 30.0)        # online: one scan at a time
    x = fx(ranges)                                   # (50,)
    FeatureConfig(cues=True)                         # + the clearance cues (CUE_NAMES)
    FeatureConfig(cues=True, profile=True)           # + the range profile (PROFILE_NAMES)
    FeatureConfig(cues=True, horizon=True)           # + the 50 again at HORIZON_CAP (5 m)
    FeatureConfig(cues=True, horizon=True, trail=True)  # + the 50 of the last metres' circle
    open_view(R, angles, rmin, rmax)                 # (M,) m clear ahead (OPEN_VIEW_M: open)

:func:`write_feature_table` is ``placelab features``: the features of every scan of some files
written as a table (a :class:`FeatureTableRequest` in, a :class:`FeatureTableResult` out).
"""

from placelab.features.clearance import (
    CUE_HORIZON,
    CUE_NAMES,
    N_CUES,
    OPEN_VIEW_M,
    compute_cues,
    open_view,
)
from placelab.features.config import HORIZON_CAP, INVALID_POLICIES, FeatureConfig
from placelab.features.errors import FeatureError
from placelab.features.extract import (
    FeatureExtractor,
    compute_features,
    compute_features_one,
    extract_features,
    horizon_features,
    relative_capped,
    trail_features,
    trail_poses,
    training_features,
    training_trail,
)
from placelab.features.lbp import (
    LBPConfig,
    depth_to_8bit,
    lbp_codes,
    lbp_feature_names,
    lbp_features,
)
from placelab.features.names import (
    FEATURE_NAMES,
    GAP_THRESHOLDS,
    HORIZON_SUBSETS,
    N_FEATURES,
    REL_GAP_THRESHOLDS,
    SUBSETS,
    subset_indices,
)
from placelab.features.profile import (
    N_PROFILE,
    PROFILE_BINS,
    PROFILE_HORIZON,
    PROFILE_NAMES,
    compute_profile,
)
from placelab.features.tables import (
    STREAM_CHUNK,
    FeatureTableRequest,
    FeatureTableResult,
    feature_table,
    write_feature_table,
)
from placelab.features.trail import (
    TRAIL_BINS,
    TRAIL_GAP,
    TRAIL_LAYOUT,
    TRAIL_M,
    TRAIL_SCANS,
    TRAIL_TRAIN_GAPS,
    TrailBuffer,
    trail_scans,
)

__all__ = [
    "CUE_HORIZON",
    "CUE_NAMES",
    "FEATURE_NAMES",
    "GAP_THRESHOLDS",
    "HORIZON_CAP",
    "HORIZON_SUBSETS",
    "INVALID_POLICIES",
    "N_CUES",
    "N_FEATURES",
    "N_PROFILE",
    "OPEN_VIEW_M",
    "PROFILE_BINS",
    "PROFILE_HORIZON",
    "PROFILE_NAMES",
    "REL_GAP_THRESHOLDS",
    "STREAM_CHUNK",
    "SUBSETS",
    "TRAIL_BINS",
    "TRAIL_GAP",
    "TRAIL_LAYOUT",
    "TRAIL_M",
    "TRAIL_SCANS",
    "TRAIL_TRAIN_GAPS",
    "FeatureConfig",
    "FeatureError",
    "FeatureExtractor",
    "FeatureTableRequest",
    "FeatureTableResult",
    "LBPConfig",
    "TrailBuffer",
    "compute_cues",
    "compute_features",
    "compute_features_one",
    "compute_profile",
    "depth_to_8bit",
    "extract_features",
    "feature_table",
    "horizon_features",
    "lbp_codes",
    "lbp_feature_names",
    "lbp_features",
    "open_view",
    "relative_capped",
    "subset_indices",
    "trail_features",
    "trail_poses",
    "trail_scans",
    "training_features",
    "training_trail",
    "write_feature_table",
]
