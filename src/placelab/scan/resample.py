"""Re-expressing scans of one beam layout in another (another laser's angles).

A model is trained on one beam layout; :func:`resample_ranges` turns scans of any other layout
into that one, so that one model serves several lasers. Each target beam looks up the source
scan at its own angle:

* between two source beams whose readings are both valid and close (they differ by at most
  ``max(jump_abs, jump_rel * nearer range)``), the range is interpolated linearly in angle;
* across a range discontinuity (an edge, a door frame) or next to an invalid reading, it takes
  the nearer source beam as it is, so no phantom wall appears in the gap between two surfaces
  and an invalid reading stays invalid;
* a target beam further than half a source step outside the source's field of view reads NaN:
  a no-return reading, which the features treat by their invalid-reading policy (the default
  ``range_max`` policy reads it as the sensor's maximum range, then the model's range cap).

A cyclic source (a full 360 deg scan) wraps around: its last beam neighbours its first.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan.errors import ScanError
from placelab.scan.layout import BeamLayout

_TWO_PI = 2.0 * math.pi
#: Largest range difference (m) of two neighbouring source beams still interpolated between
#: (plus :data:`JUMP_REL` of the nearer range): smaller than a door frame's depth, larger than
#: the step of a wall seen at a grazing angle between two beams of 1 deg at a few metres.
JUMP_ABS = 0.2
#: Relative part of the discontinuity threshold (fraction of the nearer range).
JUMP_REL = 0.05


def resample_ranges(
    ranges: ArrayLike,
    source: BeamLayout,
    target: BeamLayout,
    *,
    range_min: float = 0.0,
    range_max: float = math.inf,
    jump_abs: float = JUMP_ABS,
    jump_rel: float = JUMP_REL,
) -> NDArray[np.float64]:
    """Scans of the ``source`` layout re-expressed in the ``target`` layout.

    Parameters
    ----------
    ranges : (M, N) array_like
        Ranges in metres, ``N = source.n_beams``; NaN/inf and readings outside
        ``(range_min, range_max)`` are invalid readings.
    source, target : BeamLayout
        The layout of ``ranges`` and the layout wanted.
    range_min, range_max : float
        The sensor's valid range limits (m): readings outside them are never interpolated.
    jump_abs, jump_rel : float
        Discontinuity threshold: two neighbours that differ by more than ``max(jump_abs,
        jump_rel * min(r0, r1))`` metres are not interpolated between (the nearer is taken).

    Returns
    -------
    (M, target.n_beams) ndarray of float64
        Ranges in metres; NaN for target beams outside the source's field of view (see the
        module doc). A target equal to the source returns a copy of ``ranges``.
    """
    r = np.asarray(ranges, dtype=np.float64)
    if not isinstance(source, BeamLayout) or not isinstance(target, BeamLayout):
        raise ScanError(
            f"resample: source and target must be BeamLayouts, got {type(source).__name__} "
            f"and {type(target).__name__}"
        )
    if r.ndim != 2 or r.shape[1] != source.n_beams:
        raise ScanError(
            f"resample: ranges of shape {r.shape}, expected (M, {source.n_beams}) for the "
            f"source layout {source.describe()}"
        )
    if not (jump_abs >= 0.0 and jump_rel >= 0.0):
        raise ScanError(
            f"resample: jump_abs and jump_rel must be >= 0, got {jump_abs!r} and {jump_rel!r}"
        )
    if target.matches(source):
        return r.copy()
    n = source.n_beams
    # target angles in source-index units, wrapped into [0, 2 pi / step)
    u = np.mod(target.angles - source.angle_min, _TWO_PI) / source.angle_increment
    period = _TWO_PI / source.angle_increment
    out = np.full((r.shape[0], target.n_beams), np.nan)
    if source.is_cyclic:
        inside = np.ones(target.n_beams, dtype=bool)
        u = np.minimum(u, n - 1e-9)  # the wrap's last sliver (float rounding) lies before beam 0
    else:
        u = np.where(u > n - 0.5, u - period, u)  # a little before beam 0 (u < 0)
        inside = (u >= -0.5) & (u <= n - 0.5)
        u = np.clip(u, 0.0, n - 1.0)  # the half step beyond an end beam reads that beam
    cols = np.flatnonzero(inside)
    if cols.size == 0:
        return out
    uu = u[cols]
    i0 = np.floor(uu).astype(np.int64)
    w = uu - i0
    i0 = np.minimum(i0, n - 1)
    i1 = (i0 + 1) % n if source.is_cyclic else np.minimum(i0 + 1, n - 1)
    r0, r1 = r[:, i0], r[:, i1]
    valid0 = np.isfinite(r0) & (r0 > range_min) & (r0 < range_max)
    valid1 = np.isfinite(r1) & (r1 > range_min) & (r1 < range_max)
    with np.errstate(invalid="ignore"):
        near = np.abs(r0 - r1) <= np.maximum(jump_abs, jump_rel * np.minimum(r0, r1))
        smooth = valid0 & valid1 & near
        linear = (1.0 - w) * r0 + w * r1
    nearest = np.where(w < 0.5, r0, r1)
    out[:, cols] = np.where(smooth, linear, nearest)
    return out


def layout_overlap(source: BeamLayout, target: BeamLayout) -> float:
    """Fraction (0..1) of the ``target`` beams that fall inside the ``source``'s field of view
    (the others read no-return after :func:`resample_ranges`).

    Parameters
    ----------
    source, target : BeamLayout
        The layout the ranges have and the one they would be resampled to.
    """
    probe = np.ones((1, source.n_beams))
    return float(np.isfinite(resample_ranges(probe, source, target)).mean())
