"""The 50 features with plain vectorised NumPy (no numba): the benchmark's baseline.

Same contract and results (to rounding) as :func:`placelab.features.compute_features`, computed
on whole ``(M, N)`` arrays. Dropped duplicate vertices are handled without compaction: they
are the zero-length edges of the uncompacted polygon, which add nothing to the area, perimeter
and centroid sums, and nothing to the Fourier sum once it is written per edge,
``c(n) = L / (2 pi n)^2 * sum_k u_k (exp(-i w t_{k+1}) - exp(-i w t_k))`` (summation by parts of
the spec's per-vertex closed form). Slower than the compiled kernel:
``benchmarks/bench_features.py`` times both (table ``features-batch`` of docs/results.md).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.features.config import FeatureConfig
from placelab.features.extract import FeatureExtractor
from placelab.features.names import GAP_THRESHOLDS, N_FEATURES, REL_GAP_THRESHOLDS
from placelab.scan import BeamLayout

EPS = 1e-4
_CHUNK = 2048  # rows at a time: bounds the (rows, pairs, thresholds) temporaries


def compute_features_numpy(
    ranges: ArrayLike,
    layout: BeamLayout,
    range_min: float,
    range_max: float,
    config: FeatureConfig | None = None,
) -> NDArray[np.float64]:
    """``(M, 50)`` features of ``ranges (M, N)``, as :func:`compute_features`, in NumPy."""
    fx = FeatureExtractor(layout, range_min, range_max, config)  # validation, shared with numba
    r = fx._as_ranges(ranges, 2)
    if fx.config.relative_cap is not None and r.shape[0]:
        r = fx._relative(r)
    out = np.empty((r.shape[0], N_FEATURES))
    for lo in range(0, r.shape[0], _CHUNK):
        out[lo : lo + _CHUNK] = _chunk(r[lo : lo + _CHUNK], fx)
    return out


def _row_counts(bins: np.ndarray, n_bins: int) -> np.ndarray:
    """``(M, n_bins)`` histogram of the integer ``bins (M, P)`` of every row (one bincount)."""
    m = bins.shape[0]
    flat = bins + n_bins * np.arange(m)[:, None]
    return np.bincount(flat.ravel(), minlength=m * n_bins).reshape(m, n_bins)


def _count_above(v: np.ndarray, th: np.ndarray) -> np.ndarray:
    """``#{i : v[:, i] > th[k]}`` for every row and threshold (ascending ``th``)."""
    bins = np.searchsorted(th, v, side="left")  # = #{k : th[k] < v}
    hist = _row_counts(bins, th.size + 1)
    return np.cumsum(hist[:, ::-1], axis=1)[:, ::-1][:, 1:]


def _count_below(v: np.ndarray, th: np.ndarray) -> np.ndarray:
    """``#{i : v[:, i] < th[k]}`` for every row and threshold (ascending ``th``)."""
    bins = np.searchsorted(th, v, side="right")  # = #{k : th[k] <= v}
    hist = _row_counts(bins, th.size + 1)
    return np.cumsum(hist, axis=1)[:, :-1]


def _chunk(raw: np.ndarray, fx: FeatureExtractor) -> np.ndarray:
    rmin, rmax, repl, cap = fx._par[:4]
    m, n = raw.shape
    out = np.zeros((m, N_FEATURES))
    with np.errstate(invalid="ignore"):
        valid = (raw > rmin) & (raw < rmax)
    r = np.minimum(np.where(valid, raw, repl), cap)

    # ---- B features
    if fx._cyclic:
        a, b = r, np.roll(r, -1, axis=1)
    else:
        a, b = r[:, :-1], r[:, 1:]
    mean_r = r.mean(axis=1)
    std_r = r.std(axis=1)
    r_max = r.max(axis=1)
    if a.shape[1]:
        d = np.abs(a - b)
        q = (np.minimum(a, b) + EPS) / (np.maximum(a, b) + EPS)
        out[:, 0] = d.mean(axis=1)
        out[:, 1] = d.std(axis=1)
        out[:, 4:24] = _count_above(d, np.array(GAP_THRESHOLDS))
        out[:, 24] = q.mean(axis=1)
        out[:, 25] = q.std(axis=1)
        out[:, 28:38] = _count_below(q, np.array(REL_GAP_THRESHOLDS))
    out[:, 2] = mean_r
    out[:, 3] = std_r
    out[:, 26] = (mean_r + EPS) / (r_max + EPS)
    out[:, 27] = std_r / (r_max + EPS)
    e = r - mean_r[:, None]
    m2 = (e * e).sum(axis=1)
    m4 = (e**4).sum(axis=1)
    spread = r_max - r.min(axis=1) > 1e-12 * np.maximum(1.0, r_max)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[:, 38] = np.where(spread & (m2 > 0), m4 * n / (m2 * m2), 0.0)

    # ---- P features on the uncompacted polygon (dropped vertices = zero-length edges)
    x = r * fx._cosb
    y = r * fx._sinb
    keep = np.ones((m, n), dtype=bool)
    keep[:, 1:] = (x[:, 1:] != x[:, :-1]) | (y[:, 1:] != y[:, :-1])
    same0 = (x == x[:, :1]) & (y == y[:, :1])
    trailing = np.logical_and.accumulate(same0[:, ::-1], axis=1)[:, ::-1]
    keep[:, 1:] &= ~trailing[:, 1:]
    nv = keep.sum(axis=1)
    x1 = np.roll(x, -1, axis=1)
    y1 = np.roll(y, -1, axis=1)
    ex, ey = x1 - x, y1 - y
    ln = np.sqrt(ex * ex + ey * ey)
    cr = x * y1 - x1 * y
    area_s = 0.5 * cr.sum(axis=1)
    per = ln.sum(axis=1)
    ok = (nv >= 3) & (per > 0)
    area = np.abs(area_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        cx = np.where(
            area < 1e-9,
            (x * keep).sum(axis=1) / nv,
            ((x + x1) * cr).sum(axis=1) / (6 * area_s),
        )
        cy = np.where(
            area < 1e-9,
            (y * keep).sum(axis=1) / nv,
            ((y + y1) * cr).sum(axis=1) / (6 * area_s),
        )
        delta = np.hypot(x - cx[:, None], y - cy[:, None])
        mean_dl = np.where(keep, delta, 0.0).sum(axis=1) / nv
        std_dl = np.sqrt(np.where(keep, (delta - mean_dl[:, None]) ** 2, 0.0).sum(axis=1) / nv)
        dl_max = np.where(keep, delta, 0.0).max(axis=1)
        ux = np.where(ln > 0, ex / ln, 0.0)
        uy = np.where(ln > 0, ey / ln, 0.0)
        t0 = np.cumsum(ln, axis=1) - ln  # arc length at the start of each edge
        ph0 = 2 * math.pi * t0 / per[:, None]
    u = ux + 1j * uy
    e0 = np.exp(-1j * ph0)
    e1 = np.roll(e0, -1, axis=1)  # phase at the end of each edge; the last edge ends at 2 pi
    e1[:, -1] = 1.0
    scale = per / (4 * math.pi**2)
    c_p = scale * (u * (e1 - e0)).sum(axis=1)
    c_m = scale * (u * (e1.conj() - e0.conj())).sum(axis=1)
    major = np.abs(c_p) + np.abs(c_m)
    minor = np.abs(np.abs(c_p) - np.abs(c_m))
    pos = dl_max > 0
    p = np.column_stack(
        [
            area,
            per,
            area / (per + EPS),
            mean_dl,
            std_dl,
            major,
            minor,
            minor / (major + EPS),
            np.where(pos, mean_dl / np.where(pos, dl_max, 1.0), 0.0),
            np.where(pos, std_dl / np.where(pos, dl_max, 1.0), 0.0),
            4 * math.pi * area / (per * per + EPS),
        ]
    )
    out[:, 39:] = np.where(ok[:, None], p, 0.0)
    return out
