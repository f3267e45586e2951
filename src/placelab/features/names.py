"""Names, order and subsets of the 50 B & P features of docs/features.md.

The order is the spec's ``x1..x50``; the names are stable (they are CSV/Parquet column names and
are stored with models), so never reorder or rename them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from placelab.features.clearance import N_CUES
from placelab.features.errors import FeatureError
from placelab.features.profile import N_PROFILE

#: Absolute gap thresholds of B.7 (m): 0.5, 1.0, ..., 10.0, computed as ``k / 2`` (exact).
GAP_THRESHOLDS: tuple[float, ...] = tuple(k / 2 for k in range(1, 21))
#: Relative gap thresholds of B.15: the decimals ``k / 10`` (not ``0.1 * k``).
REL_GAP_THRESHOLDS: tuple[float, ...] = tuple(k / 10 for k in range(1, 11))

#: The 50 feature names, in the spec's order x1..x50.
FEATURE_NAMES: tuple[str, ...] = (
    "B1_mean_diff",
    "B2_std_diff",
    "B5_mean_range",
    "B6_std_range",
    *(f"B7_gaps_{t:.1f}m" for t in GAP_THRESHOLDS),
    "B11_mean_rel_diff",
    "B12_std_rel_diff",
    "B13_mean_norm_range",
    "B14_std_norm_range",
    *(f"B15_rel_gaps_{t:.1f}" for t in REL_GAP_THRESHOLDS),
    "B16_kurtosis_range",
    "P1_area",
    "P2_perimeter",
    "P3_area_per_perimeter",
    "P4_mean_centroid_dist",
    "P5_std_centroid_dist",
    "P7_major_axis",
    "P8_minor_axis",
    "P9_axis_ratio",
    "P16_mean_norm_centroid_dist",
    "P17_std_norm_centroid_dist",
    "P15_circularity",
)

#: Number of features (50).
N_FEATURES = len(FEATURE_NAMES)
#: Number of B features (x1..x39); the P features are x40..x50.
N_B = 39

#: Named feature subsets: ``"B"`` (39 beam features), ``"P"`` (11 polygon features), ``"BP"``;
#: with the clearance cues appended (``FeatureConfig(cues=True)``) also ``"C"`` (the cues) and
#: ``"BPC"`` (the 50 and the cues); with the range profile after the cues
#: (``FeatureConfig(cues=True, profile=True)``) also ``"R"`` (the profile).
SUBSETS: dict[str, tuple[int, ...]] = {
    "B": tuple(range(N_B)),
    "P": tuple(range(N_B, N_FEATURES)),
    "BP": tuple(range(N_FEATURES)),
    "C": tuple(range(N_FEATURES, N_FEATURES + N_CUES)),
    "BPC": tuple(range(N_FEATURES + N_CUES)),
    "R": tuple(range(N_FEATURES + N_CUES, N_FEATURES + N_CUES + N_PROFILE)),
}

#: Subsets of the horizon block (``FeatureConfig(horizon=True)``), the matrix's last 50
#: columns wherever the profile puts them: ``"H"`` (the 50 at the fixed 5 m cap) and ``"HC"``
#: (those and the cues, in the order of ``"BPC"``, so at a 5 m cap ``"HC"`` reads the same
#: values as ``"BPC"``); with the trail block before it (``FeatureConfig(trail=True)``)
#: also ``"T"`` (the trail's 50) and ``"HCT"`` (``"HC"`` and the trail).
HORIZON_SUBSETS: tuple[str, ...] = ("H", "HC", "T", "HCT")


def _trail_widths() -> tuple[int, ...]:
    """The column counts of the matrices with a trail block: the 50, the cues, the profile
    or not, the trail and the horizon block (every other configuration has another count)."""
    from placelab.features.profile import N_PROFILE

    base = 3 * N_FEATURES + N_CUES
    return (base, base + N_PROFILE)


def subset_indices(name: str, n_columns: int | None = None) -> NDArray[np.intp]:
    """Column indices (0-based, into the ``(M, 50)`` matrix) of subset ``"B"``, ``"P"`` or ``"BP"``
    (``"C"``, ``"BPC"``: into the ``(M, 50 + N_CUES)`` matrix with the cues; ``"R"``: into
    the ``(M, 50 + N_CUES + N_PROFILE)`` matrix with the cues and the range profile; ``"H"``,
    ``"HC"``: into a matrix of ``n_columns`` whose last 50 are the horizon block; ``"T"``,
    ``"HCT"``: into a matrix with the trail block too, the 50 before the horizon block).

    Returns a fresh array each call, so callers may modify it.

    Parameters
    ----------
    name : str
        ``"B"``, ``"P"``, ``"BP"``, ``"C"``, ``"BPC"``, ``"R"``, ``"H"``, ``"HC"``, ``"T"``
        or ``"HCT"``.
    n_columns : int or None, default=None
        Columns of the matrix; needed by ``"H"``, ``"HC"`` (>= 50 + N_CUES + 50), ``"T"``
        and ``"HCT"`` (the count of ``FeatureConfig(trail=True)``'s matrix, with or without
        the profile).
    """
    if name in HORIZON_SUBSETS:
        need = 2 * N_FEATURES + N_CUES
        if n_columns is None or n_columns < need:
            raise FeatureError(
                f"feature subset {name!r} reads the horizon block, the last {N_FEATURES} of "
                f"a matrix with the cues (>= {need} columns, FeatureConfig(cues=True, "
                f"horizon=True)); got {n_columns} columns"
            )
        tail = range(n_columns - N_FEATURES, n_columns)
        cues = range(N_FEATURES, N_FEATURES + N_CUES)
        trail = range(n_columns - 2 * N_FEATURES, n_columns - N_FEATURES)
        if name in ("T", "HCT") and n_columns not in _trail_widths():
            raise FeatureError(
                f"feature subset {name!r} reads the trail block (FeatureConfig(trail=True): "
                f"{' or '.join(str(w) for w in _trail_widths())} columns); got {n_columns} "
                f"columns"
            )
        blocks = {"H": (tail,), "HC": (tail, cues), "T": (trail,), "HCT": (tail, cues, trail)}
        return np.array([i for block in blocks[name] for i in block], dtype=np.intp)
    try:
        return np.array(SUBSETS[name], dtype=np.intp)
    except (KeyError, TypeError):
        raise FeatureError(
            f"unknown feature subset {name!r}; expected one of "
            f"{[*SUBSETS, *HORIZON_SUBSETS]}"
        ) from None
