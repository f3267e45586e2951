"""Label-free alignment of the log being classified to the training features.

A model trained on simulated scans meets the real log's features shifted and scaled (other
walls, clutter, sensor): the base classifiers then see inputs unlike any they were fitted on.
Alignment maps the target's features onto the training statistics stored in the model
(:class:`FeatureStats`) using only the target's own features; it never reads a label.

- ``"standardise"``: per-domain standardisation. Each feature of the target is z-scored by
  the target's own mean and standard deviation, then given the training mean and standard
  deviation: ``x' = (x - mu_T) / sd_T * sd_S + mu_S``.
- ``"coral"``: correlation alignment (CORAL, Sun, Feng & Saenko 2016) on the standardised
  features: the target's correlations are whitened and the training correlations put back,
  ``z' = z (R_T + I)^(-1/2) (R_S + I)^(1/2)`` (the ``+ I`` is CORAL's regularisation on
  standardised features), then ``x' = z' sd_S + mu_S``.
- Online (:class:`RunningStandardiser`): the standardisation with running statistics of the
  scans seen so far, started from the training statistics as ``prior_scans`` pseudo-scans so
  that the first scans are not scaled by the spread of a handful of readings.

The domain is the input as a whole (every scan given to one call), not a run: a robot's runs
in one building share their sensor and walls.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.errors import ClassifierError

#: Alignment methods of ``predict_proba(align=...)`` / ``classify --align``.
ALIGN_METHODS = ("none", "standardise", "coral")
#: Pseudo-scans of training statistics a running standardisation starts from.
DEFAULT_PRIOR_SCANS = 100
#: A feature whose spread is below this (in its own units) is only shifted, not scaled: a
#: feature that is constant on the target (a saturated reading) has no spread to match.
MIN_STD = 1e-9


@dataclass(frozen=True, eq=False)
class FeatureStats:
    """Statistics of the training features a model stores for alignment.

    Attributes
    ----------
    n : int
        Training scans they were measured on.
    mean : NDArray[np.float64]
        ``(F,)`` mean of each feature.
    std : NDArray[np.float64]
        ``(F,)`` standard deviation of each feature (population, ``ddof=0``).
    corr : NDArray[np.float64]
        ``(F, F)`` correlation matrix (features with no spread: 0 off the diagonal).
    """

    n: int
    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    corr: NDArray[np.float64]

    @classmethod
    def from_features(cls, X: ArrayLike) -> FeatureStats:
        """The statistics of a feature matrix (M, F), M >= 2.

        Parameters
        ----------
        X : ArrayLike
            ``(M, F)`` finite features, M >= 2.

        Returns
        -------
        FeatureStats
            Their statistics.
        """
        x = np.asarray(X, dtype=np.float64)
        if x.ndim != 2 or x.shape[0] < 2 or not np.isfinite(x).all():
            raise ClassifierError(
                f"feature statistics need a finite (M, F) matrix with M >= 2, got {x.shape}"
            )
        mean, std = x.mean(axis=0), x.std(axis=0)
        return cls(int(x.shape[0]), mean, std, _corr(x, mean, std))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FeatureStats):
            return NotImplemented
        return self.n == other.n and all(
            np.array_equal(a, b)
            for a, b in ((self.mean, other.mean), (self.std, other.std), (self.corr, other.corr))
        )

    __hash__ = None  # type: ignore[assignment]  # arrays: equal by value, not hashable

    @property
    def n_features(self) -> int:
        return int(self.mean.shape[0])

    def to_dict(self) -> dict[str, Any]:
        return {
            "n": self.n,
            "mean": self.mean.tolist(),
            "std": self.std.tolist(),
            "corr": self.corr.tolist(),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FeatureStats:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : Mapping[str, Any]
            ``{"n", "mean", "std", "corr"}`` as :meth:`to_dict` writes them.

        Returns
        -------
        FeatureStats
            The statistics.

        Raises
        ------
        ClassifierError
            For a missing key or shapes other than ``(F,)``, ``(F,)`` >= 0 and ``(F, F)``.
        """
        try:
            mean = np.asarray(d["mean"], dtype=np.float64)
            std = np.asarray(d["std"], dtype=np.float64)
            corr = np.asarray(d["corr"], dtype=np.float64)
            n = int(d["n"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ClassifierError(f"feature_stats: expected n, mean, std, corr: {exc}") from exc
        f = mean.shape[0] if mean.ndim == 1 else -1
        if f < 1 or std.shape != (f,) or corr.shape != (f, f) or np.any(std < 0):
            raise ClassifierError(
                f"feature_stats: mean {mean.shape}, std {std.shape}, corr {corr.shape}; expected "
                f"(F,), (F,) >= 0 and (F, F)"
            )
        return cls(n, mean, std, corr)


def _corr(x: NDArray[np.float64], mean: NDArray[np.float64], std: NDArray[np.float64]) -> Any:
    z = (x - mean) / np.where(std > MIN_STD, std, 1.0)
    c = (z.T @ z) / x.shape[0]
    flat = std <= MIN_STD
    c[flat, :] = 0.0
    c[:, flat] = 0.0
    np.fill_diagonal(c, 1.0)
    return c


def _sqrtm_sym(a: NDArray[np.float64], power: float) -> NDArray[np.float64]:
    """``a ** power`` of a symmetric positive definite matrix (eigen-decomposition)."""
    w, v = np.linalg.eigh((a + a.T) / 2.0)
    w = np.maximum(w, 1e-12)
    out: NDArray[np.float64] = (v * w**power) @ v.T
    return out


def check_align(method: object) -> str:
    """An alignment method name of :data:`ALIGN_METHODS`, or a :class:`ClassifierError`.

    Parameters
    ----------
    method : object
        The name given; None means ``"none"``.

    Returns
    -------
    str
        One of :data:`ALIGN_METHODS`.
    """
    if method is None:
        return "none"
    if not isinstance(method, str) or method not in ALIGN_METHODS:
        raise ClassifierError(f"align: expected one of {list(ALIGN_METHODS)}, got {method!r}")
    return method


def align_features(X: ArrayLike, stats: FeatureStats, method: str) -> NDArray[np.float64]:
    """The target features ``X`` (M, F) mapped onto the training ``stats`` by ``method``.
    Uses no labels.

    Parameters
    ----------
    X : ArrayLike
        ``(M, F)`` the target's features, M >= 2 (the whole domain, e.g. the whole log).
    stats : FeatureStats
        The training statistics stored in the model.
    method : str
        One of :data:`ALIGN_METHODS`; ``"none"`` returns ``X`` unchanged.

    Returns
    -------
    NDArray[np.float64]
        ``(M, F)`` aligned features.

    Raises
    ------
    ClassifierError
        For an unknown method, a feature count other than the statistics' or fewer than 2
        scans.
    """
    method = check_align(method)
    x = np.asarray(X, dtype=np.float64)
    if method == "none":
        return x
    if x.ndim != 2 or x.shape[1] != stats.n_features:
        raise ClassifierError(
            f"align: features of shape {x.shape}, the model's statistics have "
            f"{stats.n_features} features"
        )
    if x.shape[0] < 2:
        raise ClassifierError(
            f"align={method!r}: {x.shape[0]} scan(s) have no spread to align; give the whole log"
        )
    mu_t, sd_t = x.mean(axis=0), x.std(axis=0)
    scale_t = np.where(sd_t > MIN_STD, sd_t, 1.0)
    # a feature with no spread on either side is only shifted onto the training mean
    scale_s = np.where(sd_t > MIN_STD, stats.std, 1.0)
    z = (x - mu_t) / scale_t
    if method == "coral":
        eye = np.eye(stats.n_features)
        r_t = _corr(x, mu_t, sd_t)
        r_s = stats.corr.copy()
        flat = sd_t <= MIN_STD  # nothing to colour: keep them out of the training correlations
        r_s[flat, :] = 0.0
        r_s[:, flat] = 0.0
        np.fill_diagonal(r_s, 1.0)
        z = z @ _sqrtm_sym(r_t + eye, -0.5) @ _sqrtm_sym(r_s + eye, 0.5)
    return z * scale_s + stats.mean


class RunningStandardiser:
    """Per-domain standardisation one scan at a time, for an online classifier.

    ``__call__(x)`` adds one scan's features (F,) to the running mean and variance (Welford,
    started from the training statistics as ``prior_scans`` pseudo-scans) and returns them
    standardised with the statistics so far, scan included. :func:`running_standardise` is
    the same over a matrix. The statistics persist over runs (one robot in one building);
    :meth:`reset` forgets them (another robot or building).

    Parameters
    ----------
    stats : FeatureStats
        The training statistics the running ones start from.
    prior_scans : int, default=DEFAULT_PRIOR_SCANS
        How many pseudo-scans the training statistics count as (an integer >= 1; 100).
    """

    def __init__(self, stats: FeatureStats, prior_scans: int = DEFAULT_PRIOR_SCANS) -> None:
        if isinstance(prior_scans, bool) or not isinstance(prior_scans, int) or prior_scans < 1:
            raise ClassifierError(f"prior_scans: expected an integer >= 1, got {prior_scans!r}")
        self.stats = stats
        self.prior_scans = prior_scans
        self.reset()

    def reset(self) -> None:
        """Back to the training statistics alone."""
        self.n = float(self.prior_scans)
        self._mean = self.stats.mean.copy()
        self._m2 = self.stats.std**2 * self.n  # sum of squared deviations

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        row = np.asarray(x, dtype=np.float64)
        if row.shape != (self.stats.n_features,):
            raise ClassifierError(
                f"align: one scan's {self.stats.n_features} features expected, got {row.shape}"
            )
        self.n += 1.0
        out = np.empty_like(row)
        _welford_standardise(
            row, self._mean, self._m2, self.n, self.stats.mean, self.stats.std, MIN_STD, out
        )
        return out


@njit(cache=True)
def _welford_standardise(row, mean, m2, n, mean_s, std_s, min_std, out):  # pragma: no cover
    """One scan of :class:`RunningStandardiser`, in place: Welford's update of ``mean`` and
    ``m2`` (the sum of squared deviations) with ``row`` as scan ``n``, then ``row`` standardised
    with the statistics so far and mapped onto the training ``mean_s``, ``std_s`` into ``out``
    (a feature with no spread yet is only shifted). One compiled pass: the online step runs
    it on every scan."""
    for j in range(row.size):
        delta = row[j] - mean[j]
        mean[j] += delta / n
        m2[j] += delta * (row[j] - mean[j])
        sd = np.sqrt(max(m2[j] / n, 0.0))
        if sd > min_std:
            out[j] = (row[j] - mean[j]) / sd * std_s[j] + mean_s[j]
        else:
            out[j] = (row[j] - mean[j]) + mean_s[j]


def running_standardise(
    X: ArrayLike, stats: FeatureStats, prior_scans: int = DEFAULT_PRIOR_SCANS
) -> NDArray[np.float64]:
    """What :class:`RunningStandardiser` gives for the rows of ``X`` (M, F) in order (the
    batch form of the online alignment, for replaying a log as a robot would see it).

    Parameters
    ----------
    X : ArrayLike
        ``(M, F)`` features, in the order the scans came.
    stats : FeatureStats
        The training statistics the running ones start from.
    prior_scans : int, default=DEFAULT_PRIOR_SCANS
        How many pseudo-scans the training statistics count as (100).

    Returns
    -------
    NDArray[np.float64]
        ``(M, F)`` standardised features.
    """
    x = np.asarray(X, dtype=np.float64)
    run = RunningStandardiser(stats, prior_scans)
    return np.stack([run(row) for row in x]) if x.shape[0] else x.copy()
