"""How far simulated scans are from real ones, without labels: the sim-to-real domain gap.

Two numbers describe the gap between a set of simulated scans and a real log of the same beam
layout:

* a **domain score**: the cross-validated ROC AUC of a classifier (gradient-boosted trees,
  stratified k-fold) trained to tell simulated from real feature vectors. 0.5 = the two are
  indistinguishable from their features; 1.0 = every scan gives away where it came from;
* **per-feature standardised mean differences** ``d = (mean_real - mean_sim) / s``, with
  ``s = sqrt((var_real + var_sim) / 2)`` (Cohen's d), sorted by ``|d|``: which features differ
  most and in which direction (negative: the real log has smaller values).

Neither needs a label of either set, so the score can be computed for any real log a user has.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.evaluation.errors import EvaluationError
from placelab.features import FEATURE_NAMES, FeatureConfig, extract_features
from placelab.scan import ScanSet

#: Default cap on the scans per domain the classifier sees (random subsample, fixed seed):
#: keeps a gap computation to seconds while the AUC's fold-to-fold spread stays ~0.01.
MAX_PER_DOMAIN = 4000


@dataclass(frozen=True)
class FeatureDifference:
    """One feature's standardised mean difference between the real and the simulated scans.

    Attributes
    ----------
    name : str
        Feature name (e.g. ``"B.15 rel_gaps tau=1.0"``, see ``FEATURE_NAMES``).
    d : float
        ``(mean_real - mean_sim) / sqrt((var_real + var_sim) / 2)``; 0 when both sets are
        constant and equal.
    mean_sim, mean_real, std_sim, std_real : float
        The per-domain statistics (feature units).
    """

    name: str
    d: float
    mean_sim: float
    mean_real: float
    std_sim: float
    std_real: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "d": self.d,
            "mean_sim": self.mean_sim,
            "mean_real": self.mean_real,
            "std_sim": self.std_sim,
            "std_real": self.std_real,
        }


@dataclass(frozen=True)
class DomainGap:
    """The sim-to-real gap of one simulated set against one real set.

    Attributes
    ----------
    auc : float
        Mean cross-validated ROC AUC of the sim-vs-real classifier (0.5 = no gap).
    auc_folds : tuple of float
        The AUC of each fold.
    n_sim, n_real : int
        Scans of each domain the classifier saw (after subsampling).
    differences : tuple of FeatureDifference
        Every feature's :class:`FeatureDifference`, largest ``|d|`` first (computed on all
        scans, not the subsample).
    meta : dict of str to Any
        How it was computed (``cv``, ``random_state``; :func:`scan_domain_gaps` adds the
        real input's name, feature configuration, layout and both maximum ranges).
    """

    auc: float
    auc_folds: tuple[float, ...]
    n_sim: int
    n_real: int
    differences: tuple[FeatureDifference, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    def top(self, k: int = 10) -> tuple[FeatureDifference, ...]:
        """The ``k`` features with the largest ``|d|``."""
        return self.differences[: max(int(k), 0)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (the ``placelab gap`` output per real input)."""
        return {
            "auc": self.auc,
            "auc_folds": list(self.auc_folds),
            "n_sim": self.n_sim,
            "n_real": self.n_real,
            "differences": [f.to_dict() for f in self.differences],
            "meta": dict(self.meta),
        }


def _as_features(x: ArrayLike, what: str, n_names: int | None) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2:
        raise EvaluationError(f"{what}: expected a 2-D (scans, features) array, got {a.shape}")
    if n_names is not None and a.shape[1] != n_names:
        raise EvaluationError(
            f"{what}: {a.shape[1]} feature columns, but {n_names} feature names were given"
        )
    if len(a) < 2:
        raise EvaluationError(f"{what}: expected at least 2 scans, got {len(a)}")
    return a


def standardised_differences(
    sim_features: ArrayLike, real_features: ArrayLike, feature_names: Sequence[str]
) -> tuple[FeatureDifference, ...]:
    """Every feature's :class:`FeatureDifference`, sorted by ``|d|`` (largest first).

    Parameters
    ----------
    sim_features : array_like
        ``(M_sim, F)`` simulated feature vectors.
    real_features : array_like
        ``(M_real, F)`` real feature vectors.
    feature_names : sequence of str
        ``F`` names.
    """
    names = list(feature_names)
    s = _as_features(sim_features, "sim_features", len(names))
    r = _as_features(real_features, "real_features", len(names))
    ms, mr = np.nanmean(s, axis=0), np.nanmean(r, axis=0)
    ss, sr = np.nanstd(s, axis=0), np.nanstd(r, axis=0)
    pooled = np.sqrt((ss**2 + sr**2) / 2.0)
    diff = mr - ms
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(pooled > 0, diff / pooled, np.where(diff == 0, 0.0, np.sign(diff) * np.inf))
    out = [
        FeatureDifference(n, float(d[j]), float(ms[j]), float(mr[j]), float(ss[j]), float(sr[j]))
        for j, n in enumerate(names)
    ]
    out.sort(key=lambda f: -abs(f.d) if math.isfinite(f.d) else -math.inf)
    return tuple(out)


def domain_gap(
    sim_features: ArrayLike,
    real_features: ArrayLike,
    *,
    feature_names: Sequence[str] = FEATURE_NAMES,
    cv: int = 5,
    random_state: int = 0,
    max_per_domain: int | None = MAX_PER_DOMAIN,
) -> DomainGap:
    """Domain score and feature differences of simulated vs real feature vectors.

    Parameters
    ----------
    sim_features : array_like
        ``(M_sim, F)`` features of the simulated scans.
    real_features : array_like
        ``(M_real, F)`` features of the real scans.
    feature_names : sequence of str
        The ``F`` column names (default: the 50 B & P features).
    cv : int, default=5
        Folds of the stratified cross-validation (>= 2).
    random_state : int, default=0
        Seed of the subsample, the folds and the classifier.
    max_per_domain : int or None, default=MAX_PER_DOMAIN
        At most this many scans per domain enter the classifier (a random subsample;
        None = all). The differences always use every scan.

    Returns
    -------
    DomainGap
        ``auc`` is the mean over folds of the ROC AUC of a
        ``HistGradientBoostingClassifier`` predicting "real" (0.5 = indistinguishable).
    """
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.metrics import roc_auc_score
    from sklearn.model_selection import StratifiedKFold
    from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

    names = list(feature_names)
    s = _as_features(sim_features, "sim_features", len(names))
    r = _as_features(real_features, "real_features", len(names))
    if int(cv) != cv or cv < 2:
        raise EvaluationError(f"cv: expected an integer >= 2, got {cv!r}")
    if min(len(s), len(r)) < cv:
        raise EvaluationError(
            f"cv={cv}: each domain needs at least {cv} scans, got {len(s)} simulated and "
            f"{len(r)} real"
        )
    if max_per_domain is not None and max_per_domain < cv:
        raise EvaluationError(f"max_per_domain: expected None or >= cv, got {max_per_domain!r}")
    rng = np.random.default_rng(random_state)

    def sub(a: NDArray[np.float64]) -> NDArray[np.float64]:
        if max_per_domain is None or len(a) <= max_per_domain:
            return a
        return a[np.sort(rng.choice(len(a), size=int(max_per_domain), replace=False))]

    ss, rs = sub(s), sub(r)
    x = np.vstack([ss, rs])
    y = np.concatenate([np.zeros(len(ss), dtype=np.int64), np.ones(len(rs), dtype=np.int64)])
    folds = StratifiedKFold(n_splits=int(cv), shuffle=True, random_state=random_state)
    aucs = []
    # one OpenMP thread: on a machine shared with other jobs the boosting's thread pool
    # oversubscribes the cores and runs ~25 times slower (measured 56 s vs 2 s for 2k scans)
    with threadpool_limits(1):
        for train, test in folds.split(x, y):
            clf = HistGradientBoostingClassifier(random_state=random_state)
            clf.fit(x[train], y[train])
            aucs.append(float(roc_auc_score(y[test], clf.predict_proba(x[test])[:, 1])))
    return DomainGap(
        auc=float(np.mean(aucs)),
        auc_folds=tuple(aucs),
        n_sim=len(ss),
        n_real=len(rs),
        differences=standardised_differences(s, r, names),
        meta={"cv": int(cv), "random_state": int(random_state)},
    )


def scan_domain_gaps(
    sim: ScanSet,
    reals: Mapping[str, ScanSet],
    *,
    config: FeatureConfig | None = None,
    cv: int = 5,
    random_state: int = 0,
    max_per_domain: int | None = MAX_PER_DOMAIN,
) -> dict[str, DomainGap]:
    """:func:`domain_gap` of one simulated scan set against each real one (name -> gap).

    The features of both sides are computed with the same ``config`` (range cap, invalid
    policy). Every real set must have the simulated set's beam layout (the features depend on
    it); an error names both layouts otherwise.
    """
    if not reals:
        raise EvaluationError("reals: expected at least one real scan set")
    cfg = config or FeatureConfig()
    xs = extract_features(sim, cfg)
    out: dict[str, DomainGap] = {}
    for name, real in reals.items():
        why = real.layout.mismatch(sim.layout)
        if why is not None:
            raise EvaluationError(
                f"{name}: the real scans have {real.layout.describe()}, the simulated ones "
                f"{sim.layout.describe()} ({why}); simulate in the real log's layout (--sensor)"
            )
        gap = domain_gap(
            xs,
            extract_features(real, cfg),
            cv=cv,
            random_state=random_state,
            max_per_domain=max_per_domain,
        )
        gap.meta.update(
            {
                "real": name,
                "feature_config": cfg.to_dict(),
                "layout": real.layout.describe(),
                "range_max_sim": sim.range_max,
                "range_max_real": real.range_max,
            }
        )
        out[name] = gap
    return out


def plot_gap(gap: DomainGap, path: str | Path, *, top_k: int = 15, title: str = "") -> Path:
    """Bar chart of the ``top_k`` features with the largest ``|d|`` (PNG at ``path``)."""
    from placelab.viz import use_agg

    use_agg()
    import matplotlib.pyplot as plt

    top = gap.top(top_k)
    d = np.array([f.d for f in top], dtype=np.float64)
    d = np.clip(d, -50.0, 50.0)  # a constant feature that differs has |d| = inf
    fig, ax = plt.subplots(figsize=(7.0, 0.32 * len(top) + 1.4))
    ypos = np.arange(len(top))[::-1]
    ax.barh(ypos, d, color=np.where(d < 0, "#4477aa", "#cc6677"))
    ax.set_yticks(ypos, [f.name for f in top], fontsize=8)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlabel("standardised mean difference d (real - sim)")
    ax.set_title(title or f"sim vs real: domain AUC {gap.auc:.3f}", fontsize=10)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
