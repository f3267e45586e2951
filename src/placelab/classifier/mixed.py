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
from dataclasses import dataclass, replace
from os import PathLike

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.align import FeatureStats, align_features, check_align
from placelab.classifier.core import PlaceClassifier
from placelab.classifier.errors import ClassifierError
from placelab.features import training_features
from placelab.scan import UNLABELED, ScanSet

#: Default ``real_share``: the labelled real scans together weigh this fraction of the
#: simulated ones. Chosen on the Freiburg 101 log, the one labelled real log of a building
#: other than Intel's (benchmarks/bench_fewlabels.py, 0.1 / 0.3 / 1 at 50 and 100 labels:
#: 0.3 best at 100, tied at 50); the Intel labels were not used (docs/few-labels.md).
DEFAULT_REAL_SHARE = 0.3
#: How the real scans' weight is shared among them (:func:`real_share_weights`).
REAL_BALANCES = ("scan", "class")
#: Defaults of ``train --real-balance`` / ``--real-align`` (docs/few-labels.md): the per-class
#: share gained over the per-scan one on intel-lab and csail (+6.5, +4.9 F-bar at 100 labels)
#: and lost 1.3 on mit-cscail (within the picks' spread); the alignment lost on all three.
DEFAULT_REAL_BALANCE = "class"
DEFAULT_REAL_ALIGN = "none"


@dataclass(frozen=True)
class RealMix:
    """How the real scans took part in :func:`fit_with_real`.

    Attributes
    ----------
    n_real : int
        Scans of the real input.
    n_real_labelled : int
        Its labelled scans, fitted.
    n_real_unlabelled : int
        Its unlabelled scans, left out of the fit (counted, never dropped silently).
    n_sim_labelled : int
        Labelled scans of the simulated (other) input.
    real_share : float
        The real scans' total weight over the simulated scans'.
    weight_per_real_scan : float
        The weight of each labelled real scan (a simulated one weighs 1); with
        ``balance="class"`` the largest of the per-class weights.
    balance : str, default="scan"
        How the weight was shared (:data:`REAL_BALANCES`).
    class_weights : tuple of (str, float), default=()
        ``(class, weight of each of its real scans)`` per labelled real class.
    align : str, default="none"
        The label-free alignment the real log's features were given before the fit
        (``"none"`` or ``"standardise"``: classify the log with ``align="standardise"``).
    """

    n_real: int
    n_real_labelled: int
    n_real_unlabelled: int
    n_sim_labelled: int
    real_share: float
    weight_per_real_scan: float
    balance: str = "scan"
    class_weights: tuple[tuple[str, float], ...] = ()
    align: str = "none"


def real_share_weights(
    is_real: NDArray[np.bool_],
    labelled: NDArray[np.bool_],
    real_share: float,
    *,
    names: ArrayLike | None = None,
    balance: str = "scan",
) -> tuple[NDArray[np.float64], float]:
    """Per-scan weights (M,) for :meth:`PlaceClassifier.fit` and the largest weight of a real
    scan (every other scan weighs 1).

    Parameters
    ----------
    is_real : NDArray[np.bool_]
        ``(M,)`` which scans are real.
    labelled : NDArray[np.bool_]
        ``(M,)`` which scans are labelled (only labelled scans are counted).
    real_share : float
        The real scans' total weight over the others' (a number > 0).
    names : ArrayLike or None, default=None
        ``(M,)`` the class name of every scan; needed by ``balance="class"``.
    balance : {"scan", "class"}, default="scan"
        ``"scan"``: every labelled real scan weighs ``real_share * n_other / n_real``
        (counts of labelled scans), so that the labelled real scans together weigh
        ``real_share`` times the others. ``"class"`` (needs ``names`` (M,), the class name of
        every scan): the real scans of each class c together weigh ``real_share`` times the
        other scans of c, each ``real_share * n_other_c / n_real_c``; so the class mix of the
        stretches a user happened to label (mostly corridor, one or two doorway scans) moves
        neither the class prior nor the decision towards the classes they hold, and two
        doorway scans pull the doorway class as hard as seventy corridor scans pull the
        corridor. A real class the other scans do not have gets the ``"scan"`` weight.

    Returns
    -------
    weights : NDArray[np.float64]
        ``(M,)`` per-scan weights.
    largest : float
        The largest weight of a labelled real scan.

    Raises
    ------
    ClassifierError
        For a share that is not a number > 0, an unknown balance, no labelled real or no
        labelled other scan, or ``balance="class"`` without ``names``.
    """
    if isinstance(real_share, bool) or not (
        isinstance(real_share, int | float) and math.isfinite(real_share) and real_share > 0
    ):
        raise ClassifierError(f"real share: expected a number > 0, got {real_share!r}")
    if balance not in REAL_BALANCES:
        raise ClassifierError(f"balance: expected one of {list(REAL_BALANCES)}, got {balance!r}")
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
    w_scan = float(real_share) * n_other / n_real
    weights = np.where(real, w_scan, 1.0).astype(np.float64)
    if balance == "scan":
        return weights, w_scan
    if names is None:
        raise ClassifierError('balance="class" needs the class name of every scan (names)')
    cls = np.asarray(names).astype(str)
    if cls.shape != real.shape:
        raise ClassifierError(f"names: expected shape {real.shape}, got {cls.shape}")
    for c in np.unique(cls[real & lab]):
        n_o = int((~real & lab & (cls == c)).sum())
        rows = real & lab & (cls == c)
        if n_o:
            weights[rows] = float(real_share) * n_o / int(rows.sum())
    return weights, float(weights[real & lab].max())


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
    """The simulated and the real scans as one set and the mask of the real ones.

    Parameters
    ----------
    sim : ScanSet
        The simulated scans.
    real : ScanSet
        The real scans (the same beam layout as ``sim``).

    Returns
    -------
    joined : ScanSet
        Both sets, real scans last; a real run id that the simulated set has too is renamed
        ``real/<run>``. The set keeps the simulated set's range limits: compute features per
        input (:func:`fit_with_real` does).
    is_real : NDArray[np.bool_]
        ``(M,)`` the mask of the real scans.

    Raises
    ------
    ClassifierError
        When the two beam layouts differ.
    """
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
    balance: str = DEFAULT_REAL_BALANCE,
    align: str = DEFAULT_REAL_ALIGN,
    inputs: Sequence[str | PathLike[str]] = (),
    validate: bool = False,
    sim_features: NDArray[np.float64] | None = None,
    real_features: NDArray[np.float64] | None = None,
) -> tuple[PlaceClassifier, RealMix]:
    """Fit ``clf`` on the labelled scans of ``sim`` and ``real`` together, the real ones
    weighted by :func:`real_share_weights` (``balance``); unlabelled real scans are left out
    of the fit and counted.

    Parameters
    ----------
    clf : PlaceClassifier
        The classifier to fit (fitted in place and returned).
    sim : ScanSet
        The simulated (other) scans.
    real : ScanSet
        The real log's scans, some of them labelled.
    real_share : float, default=DEFAULT_REAL_SHARE
        The labelled real scans' total weight over the simulated ones' (0.3).
    balance : {"scan", "class"}, default=DEFAULT_REAL_BALANCE
        How the weight is shared among the real scans (:func:`real_share_weights`;
        ``"class"``).
    align : {"none", "standardise"}, default=DEFAULT_REAL_ALIGN
        ``"standardise"``: the real log's features (all its scans, labelled or not: the
        domain ``classify --align standardise`` aligns) are first standardised onto the
        simulated features' statistics (:func:`~placelab.classifier.align.align_features`),
        so that the labelled real scans are fitted where the classifier will see the aligned
        log; classify the log with ``align="standardise"`` then. ``"none"`` (the default): as
        they are.
    inputs : sequence of str or PathLike, default=()
        Passed to :meth:`PlaceClassifier.fit`: the files the scans came from, recorded in
        the model's metadata.
    validate : bool, default=False
        Passed to :meth:`PlaceClassifier.fit`: also compute an out-of-fold score, stored as
        ``metadata.validation``.
    sim_features, real_features : NDArray[np.float64] or None, default=None
        The sets' feature matrices when the caller has them (from ``clf.feature_config``);
        each set's features use its own range limits, as ``classify`` computes them on that
        input.

    Returns
    -------
    clf : PlaceClassifier
        The fitted ``clf``.
    mix : RealMix
        How the real scans took part.
    """
    method = check_align(align)
    if method not in ("none", "standardise"):
        raise ClassifierError(f'align: expected "none" or "standardise", got {align!r}')
    joined, is_real = join_real(sim, real)
    labelled = np.asarray(joined.labels) != UNLABELED
    weights, w_real = real_share_weights(
        is_real, labelled, real_share, names=np.asarray(joined.label_names), balance=balance
    )
    # training rows: at the configuration's train_caps and trail gaps (as fit computes them)
    cfg, seed = clf.feature_config, clf.random_state
    xs = sim_features if sim_features is not None else training_features(sim, cfg, seed=seed)
    xr = real_features if real_features is not None else training_features(real, cfg, seed=seed)
    if xs.shape[0] != len(sim) or xr.shape[0] != len(real):
        raise ClassifierError(
            f"features: expected {len(sim)} and {len(real)} rows, got {xs.shape[0]} and "
            f"{xr.shape[0]}"
        )
    target: FeatureStats | None = None
    if method == "standardise":
        sim_lab = np.asarray(sim.labels) != UNLABELED
        if len(real) < 2 or sim_lab.sum() < 2:
            raise ClassifierError(
                f'align="standardise": {len(real)} real and {int(sim_lab.sum())} labelled '
                f"simulated scans; expected 2 or more of each"
            )
        # the estimator's columns (the 50 completed with the clearance cues where the model
        # has them), so that every column it fits is aligned
        xs = clf.feature_matrix(sim, xs)
        target = FeatureStats.from_features(xs[sim_lab])
        xr = align_features(clf.feature_matrix(real, xr), target, method)
    clf.fit(
        joined, features=np.vstack([xs, xr]), inputs=inputs, validate=validate,
        sample_weight=weights,
    )  # fmt: skip
    if target is not None:
        # the statistics the real log was aligned onto, so that classify --align standardise
        # maps the log exactly where the fit saw its labelled scans
        clf.metadata = replace(clf.metadata, feature_stats=target)
    n_real_lab = int((labelled & is_real).sum())
    names = np.asarray(joined.label_names).astype(str)
    mix = RealMix(
        n_real=len(real),
        n_real_labelled=n_real_lab,
        n_real_unlabelled=len(real) - n_real_lab,
        n_sim_labelled=int((labelled & ~is_real).sum()),
        real_share=float(real_share),
        weight_per_real_scan=w_real,
        balance=balance,
        class_weights=tuple(
            (str(c), float(weights[is_real & labelled & (names == c)][0]))
            for c in np.unique(names[is_real & labelled])
        ),
        align=method,
    )
    return clf, mix
