"""A polar range profile of a scan: the input of the learned scan encoder.

The 50 features of docs/features.md summarise a scan by statistics; the scan
encoder (:class:`placelab.models.ScanEncoderClassifier`) reads the scan's shape itself. Beam
layouts differ (a front 180 deg laser at 1 or 0.5 deg, 270 deg, 360 deg), so the ranges are
not fed beam by beam but pooled into :data:`PROFILE_BINS` fixed sectors of the robot frame
covering the full circle (sector ``k`` centred on ``k * 360 / PROFILE_BINS`` deg, 0 = straight
ahead, counter-clockwise): the same columns for every layout, each a region of the plane.

Per sector two columns (first all the distances, then all the return fractions):

* ``R{k}_near``: the nearest end point in the sector, ``log1p(r) / log1p(PROFILE_HORIZON)``
  with ``r`` the nearest valid range clipped at :data:`PROFILE_HORIZON` (so in ``(0, 1]``);
  a sector whose beams all have no return reads 1 (nothing within the horizon);
* ``R{k}_returns``: the fraction of the sector's beams with a valid return (``range_min <
  r < range_max``, finite): the validity mask, pooled.

A sector that no beam of the layout looks into (behind a front laser) reads 1 and 0: constant
columns for that layout, which the encoder's standardisation turns into zeros. Like the
clearance cues, the profile ignores the invalid-reading policy and the range cap: for any cap
of at least :data:`PROFILE_HORIZON` metres (none, 5, 10 m) the columns are identical. The log
scale gives near structure (door jambs, corridor walls) more resolution than far walls.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from placelab.features.errors import FeatureError

#: Sectors of the profile over the full circle (10 deg each).
PROFILE_BINS = 36
#: Ranges beyond this (m) read as this: the same horizon as the clearance cues, the distance
#: within which the simulator's and real logs' ranges agree best (docs/simulator.md).
PROFILE_HORIZON = 5.0
#: Names of the profile columns, in order: the sector distances, then the return fractions.
PROFILE_NAMES: tuple[str, ...] = (
    *(f"R{k}_near" for k in range(PROFILE_BINS)),
    *(f"R{k}_returns" for k in range(PROFILE_BINS)),
)
#: Number of profile columns.
N_PROFILE = len(PROFILE_NAMES)


@lru_cache(maxsize=32)
def sector_of_beams(angle_min: float, angle_increment: float, n_beams: int) -> np.ndarray:
    """The sector index (N,) of every beam of a layout (read-only int64)."""
    angles = angle_min + np.arange(n_beams, dtype=np.float64) * angle_increment
    width = 2.0 * math.pi / PROFILE_BINS
    q = angles / width
    # nearest sector centre, a beam on a boundary away from straight ahead (the 1e-9 absorbs
    # rounding of the angles): the same rule for a beam and its mirror image
    sector = (np.sign(q) * np.floor(np.abs(q) + 0.5 + 1e-9)).astype(np.int64) % PROFILE_BINS
    sector.flags.writeable = False
    return sector


@njit(cache=True)
def _profile_into(  # type: ignore[no-untyped-def]
    ranges, sector, rmin, rmax, horizon, n_bins, out
):  # pragma: no cover
    """Profile (M, 2 * n_bins) of ranges (M, N) into ``out``; see the module docstring."""
    m, n = ranges.shape
    count = np.zeros(n_bins)
    for i in range(n):
        count[sector[i]] += 1.0
    denom = math.log1p(horizon)
    near = np.empty(n_bins)
    hits = np.empty(n_bins)
    for s in range(m):
        for k in range(n_bins):
            near[k] = horizon
            hits[k] = 0.0
        for i in range(n):
            r = ranges[s, i]
            if r > rmin and r < rmax:  # False for NaN; inf fails r < rmax
                k = sector[i]
                hits[k] += 1.0
                if r < near[k]:
                    near[k] = r
        for k in range(n_bins):
            out[s, k] = math.log1p(near[k]) / denom  # exactly 1 at the horizon
            out[s, n_bins + k] = hits[k] / count[k] if count[k] > 0.0 else 0.0


def profile_kernel(
    ranges: np.ndarray, sector: np.ndarray, range_min: float, range_max: float, out: np.ndarray
) -> None:
    """:func:`compute_profile` on checked arrays (C-contiguous float64 ranges (M, N), the
    layout's :func:`sector_of_beams`) into ``out`` (M, N_PROFILE): the extractor's path."""
    _profile_into(
        ranges, sector, float(range_min), float(range_max), PROFILE_HORIZON, PROFILE_BINS, out
    )


def compute_profile(
    ranges: ArrayLike, angles: ArrayLike, range_min: float, range_max: float
) -> NDArray[np.float64]:
    """The polar range profile of a batch of scans.

    Parameters
    ----------
    ranges : array_like, shape (M, N)
        Ranges in metres; NaN, inf, values ``<= range_min`` or ``>= range_max`` are beams
        without a return.
    angles : array_like, shape (N,)
        Beam angles in radians in the robot frame (0 = straight ahead, positive to the left),
        evenly spaced (a :class:`~placelab.scan.BeamLayout`'s).
    range_min, range_max : float
        The sensor's valid range limits (m).

    Returns
    -------
    ndarray, shape (M, N_PROFILE)
        float64 in ``[0, 1]``, columns :data:`PROFILE_NAMES`.
    """
    r = np.ascontiguousarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 2 or a.ndim != 1 or r.shape[1] != a.shape[0] or a.size == 0:
        raise FeatureError(
            f"profile: ranges {r.shape} and angles {a.shape} must be (M, N) and (N,), N >= 1"
        )
    rmin, rmax = float(range_min), float(range_max)
    if not (math.isfinite(rmin) and rmin >= 0.0 and rmax > rmin):
        raise FeatureError(
            f"profile: range limits must satisfy 0 <= range_min < range_max, got {rmin!r}, "
            f"{rmax!r}"
        )
    inc = float(a[1] - a[0]) if a.size > 1 else 0.0
    out = np.empty((r.shape[0], N_PROFILE))
    profile_kernel(r, sector_of_beams(float(a[0]), inc, a.size), rmin, rmax, out)
    return out


__all__ = [
    "N_PROFILE",
    "PROFILE_BINS",
    "PROFILE_HORIZON",
    "PROFILE_NAMES",
    "compute_profile",
    "profile_kernel",
    "sector_of_beams",
]
