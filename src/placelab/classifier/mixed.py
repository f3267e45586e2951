"""Training on simulated scans plus a few labelled scans of the user's real log, the real ones
weighted (``placelab train sim/ --real LOG --real-labels FEW.csv``; docs/few-labels.md).

The weighting rule: the labelled real scans together weigh ``real_share`` times the labelled
simulated scans (every simulated scan weighs 1, every labelled real scan
``real_share * n_sim / n_real``), so that 25 or 200 real labels pull the model by the same
total amount however large the simulated suite is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from placelab.classifier.core import PlaceClassifier
from placelab.classifier.errors import ClassifierError
from placelab.features import training_features
from placelab.scan import UNLABELED, ScanSet

#: Default ``real_share``: the labelled real scans together weigh this fraction of the
#: simulated ones. Chosen on the Freiburg 101 log, the one labelled real log of a building
#: other than Intel's (benchmarks/bench_fewlabels.py, 0.1 / 0.3 / 1 at 50 and 100 labels:
#: 0.3 best at 100, tied at 50); the Intel labels were not used (docs/few-labels.md).
DEFAULT_REAL_SHARE = 0.3


@dataclass(frozen=True)
class RealMix:
    """How the real scans took part in :func:`fit_with_real`.

    Attributes:
        n_real: scans of the real input.
        n_real_labelled: its labelled scans, fitted.
        n_real_unlabelled: its unlabelled scans, left out of the fit (counted, never dropped
            silently).
        n_sim_labelled: labelled scans of the simulated (other) input.
        real_share: the real scans' total weight over the simulated scans'.
        weight_per_real_scan: the weight of each labelled real scan (a simulated one weighs 1).
    """

    n_real: int
    n_real_labelled: int
    n_real_unlabelled: int
    n_sim_labelled: int
    real_share: float
    weight_per_real_scan: float


def real_share_weights(
    is_real: NDArray[np.bool_], labelled: NDArray[np.bool_], real_share: float
) -> tuple[NDArray[np.float64], float]:
    """Per-scan weights (M,) for :meth:`PlaceClassifier.fit` and the weight of a real scan:
    1 for every other scan, ``real_share * n_other / n_real`` for every real one (counts of
    labelled scans), so that the labelled real scans together weigh ``real_share`` times the
    others."""
    if isinstance(real_share, bool) or not (
        isinstance(real_share, int | float) and math.isfinite(real_share) and real_share > 0
    ):
        raise ClassifierError(f"real share: expected a number > 0, got {real_share!r}")
    real = np.asarray(is_real, dtype=bool)
    lab = np.asarray(labelled, dtype=bool)
    n_real, n_other = int((real & lab).sum()), int((~real & lab).sum())
    if n_real == 0:
        raise ClassifierError(
            "the real input has no labelled scan; expected a label file naming at least one "
            "of its scans (scan_index,timestamp,x,y,theta,label)"
        )
    if n_other == 0:
        raise ClassifierError("no labelled simulated scans beside the real ones")
    w_real = float(real_share) * n_other / n_real
    return np.where(real, w_real, 1.0).astype(np.float64), w_real


def _with_limits(scans: ScanSet, like: ScanSet) -> ScanSet:
    """``scans`` carrying ``like``'s range limits, only so the two concatenate (the features
    are computed from each set's own limits before)."""
    return ScanSet(
        scans.ranges, scans.layout, range_min=like.range_min, range_max=like.range_max,
        timestamps=scans.timestamps, poses=scans.poses, labels=scans.labels,
        class_names=scans.class_names, runs=scans.runs, meta=scans.meta,
        record_index=scans.record_index, n_records=scans.n_records,
    )  # fmt: skip


def join_real(sim: ScanSet, real: ScanSet) -> tuple[ScanSet, NDArray[np.bool_]]:
    """The simulated and the real scans as one set (real scans last; a real run id that the
    simulated set has too is renamed ``real/<run>``) and the mask (M,) of the real ones. The
    set keeps the simulated set's range limits: compute features per input
    (:func:`fit_with_real` does)."""
    if (why := real.layout.mismatch(sim.layout)) is not None:
        raise ClassifierError(
            f"the real input has {real.layout.describe()}, the simulated one "
            f"{sim.layout.describe()}: {why}; simulate the real sensor's layout (placelab info "
            f"LOG names the --sensor preset)"
        )
    runs = np.asarray(real.runs).astype(str)
    clash = set(runs.tolist()) & set(np.asarray(sim.runs).astype(str).tolist())
    if clash:
        real = real.with_runs(np.array([f"real/{r}" if r in clash else r for r in runs]))
    joined = ScanSet.concat([sim, _with_limits(real, sim)])
    mask = np.zeros(len(joined), dtype=bool)
    mask[len(sim) :] = True
    return joined, mask


def fit_with_real(
    clf: PlaceClassifier,
    sim: ScanSet,
    real: ScanSet,
    *,
    real_share: float = DEFAULT_REAL_SHARE,
    inputs: Sequence[str | PathLike[str]] = (),
    validate: bool = False,
    sim_features: NDArray[np.float64] | None = None,
    real_features: NDArray[np.float64] | None = None,
) -> tuple[PlaceClassifier, RealMix]:
    """Fit ``clf`` on the labelled scans of ``sim`` and ``real`` together, the real ones
    weighted by :func:`real_share_weights`; unlabelled real scans are left out and counted.

    ``sim_features`` / ``real_features``: the sets' feature matrices when the caller has them
    (from ``clf.feature_config``); each set's features use its own range limits, as
    ``classify`` computes them on that input. Returns the fitted ``clf`` and a
    :class:`RealMix`.
    """
    joined, is_real = join_real(sim, real)
    labelled = np.asarray(joined.labels) != UNLABELED
    weights, w_real = real_share_weights(is_real, labelled, real_share)
    # training rows: at the configuration's train_caps when it has them (as fit computes them)
    cfg, seed = clf.feature_config, clf.random_state
    xs = sim_features if sim_features is not None else training_features(sim, cfg, seed=seed)
    xr = real_features if real_features is not None else training_features(real, cfg, seed=seed)
    if xs.shape[0] != len(sim) or xr.shape[0] != len(real):
        raise ClassifierError(
            f"features: expected {len(sim)} and {len(real)} rows, got {xs.shape[0]} and "
            f"{xr.shape[0]}"
        )
    clf.fit(
        joined, features=np.vstack([xs, xr]), inputs=inputs, validate=validate,
        sample_weight=weights,
    )  # fmt: skip
    n_real_lab = int((labelled & is_real).sum())
    mix = RealMix(
        n_real=len(real),
        n_real_labelled=n_real_lab,
        n_real_unlabelled=len(real) - n_real_lab,
        n_sim_labelled=int((labelled & ~is_real).sum()),
        real_share=float(real_share),
        weight_per_real_scan=w_real,
    )
    return clf, mix
