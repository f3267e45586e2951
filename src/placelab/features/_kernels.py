"""Compiled (numba) kernels of the 50 B & P features; see ``shared/spec/features.md``.

One scan is processed by :func:`_scan_features` in a few flat passes over its beams, so that
LLVM can vectorise the loops; :func:`batch_features` runs it over a batch with the scratch
buffers allocated once, :func:`batch_features_parallel` splits the batch over threads.

Floating-point choices (the tests compare against a plain reference to ~1e-9):
- ``fastmath`` is restricted to re-association / contraction / signed zeros: it lets the sums
  vectorise, but keeps NaN/inf semantics (the input cleaning tests them) and exact divisions
  (the relative-gap thresholds ``q < k/10`` must see the correctly rounded ``q``).
- Standard deviations are two-pass (mean first), which keeps the circle's std at ~1e-16 and the
  kurtosis of nearly constant scans meaningful.
- ``cos``/``sin`` of the Fourier phases use a branch-free polynomial (:func:`_sincos_turn`)
  instead of libm calls, which would stop the vectorisation of that loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

_FASTMATH = {"reassoc", "contract", "nsz"}
EPS = 1e-4
_TWO_PI = 2.0 * math.pi
_FOUR_PI2 = 4.0 * math.pi * math.pi


@njit(cache=True, fastmath=_FASTMATH, inline="always")
def _sincos_turn(a: float) -> tuple[float, float]:
    """``(cos, sin)`` of ``2 pi a`` for ``a`` in [0, 1] (a fraction of a turn), to ~1 ulp.

    Reduced to a quarter-turn ``n`` and a remainder in [-1/8, 1/8] turn (exact subtraction),
    then Taylor polynomials up to x^17 / x^18 on [-pi/4, pi/4] (truncation < 1e-17).
    """
    n = math.floor(4.0 * a + 0.5)
    x = _TWO_PI * (a - 0.25 * n)
    x2 = x * x
    s = x * (
        1.0
        + x2
        * (
            -1.0 / 6.0
            + x2
            * (
                1.0 / 120.0
                + x2
                * (
                    -1.0 / 5040.0
                    + x2
                    * (
                        1.0 / 362880.0
                        + x2
                        * (
                            -1.0 / 39916800.0
                            + x2
                            * (
                                1.0 / 6227020800.0
                                + x2 * (-1.0 / 1307674368000.0 + x2 * (1.0 / 355687428096000.0))
                            )
                        )
                    )
                )
            )
        )
    )
    c = 1.0 + x2 * (
        -0.5
        + x2
        * (
            1.0 / 24.0
            + x2
            * (
                -1.0 / 720.0
                + x2
                * (
                    1.0 / 40320.0
                    + x2
                    * (
                        -1.0 / 3628800.0
                        + x2
                        * (
                            1.0 / 479001600.0
                            + x2
                            * (
                                -1.0 / 87178291200.0
                                + x2 * (1.0 / 20922789888000.0 + x2 * (-1.0 / 6402373705728000.0))
                            )
                        )
                    )
                )
            )
        )
    )
    q = int(n) & 3
    # rotate (c, s) by q quarter turns without branches the vectoriser cannot handle
    cq = c if q == 0 else (-s if q == 1 else (-c if q == 2 else s))
    sq = s if q == 0 else (c if q == 1 else (-s if q == 2 else -c))
    return cq, sq


@njit(cache=True, fastmath=_FASTMATH)
def _scan_features(
    raw: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    rmin: float,
    rmax: float,
    repl: float,
    cap: float,
    r: np.ndarray,
    d: np.ndarray,
    q: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    ux: np.ndarray,
    uy: np.ndarray,
    t: np.ndarray,
    out: np.ndarray,
) -> None:
    """The 50 features of one scan ``raw (N,)`` into ``out (50,)``; the rest are scratch (N,)."""
    n = raw.shape[0]
    # ---- invalid-reading policy, then the cap
    s_r = 0.0
    r_max = -np.inf
    r_min = np.inf
    for i in range(n):
        v = raw[i]
        if not (v > rmin and v < rmax):  # NaN fails both comparisons
            v = repl
        if v > cap:
            v = cap
        r[i] = v
        s_r += v
        r_max = max(r_max, v)
        r_min = min(r_min, v)
    mean_r = s_r / n
    m2 = 0.0
    m4 = 0.0
    for i in range(n):
        e = r[i] - mean_r
        e2 = e * e
        m2 += e2
        m4 += e2 * e2
    std_r = math.sqrt(m2 / n)
    kurt = 0.0
    if r_max - r_min > 1e-12 * max(1.0, r_max) and m2 > 0.0:
        kurt = m4 * n / (m2 * m2)

    # ---- consecutive pairs (i, i+1), plus (N-1, 0) for a full circle
    n_pairs = n if cyclic else n - 1
    for i in range(n - 1):
        a = r[i]
        b = r[i + 1]
        d[i] = abs(a - b)
        q[i] = (min(a, b) + EPS) / (max(a, b) + EPS)
    if cyclic:
        a = r[n - 1]
        b = r[0]
        d[n - 1] = abs(a - b)
        q[n - 1] = (min(a, b) + EPS) / (max(a, b) + EPS)
    for k in range(30):
        out[4 + k] = 0.0
    mean_d = 0.0
    std_d = 0.0
    mean_q = 0.0
    std_q = 0.0
    if n_pairs > 0:
        s_d = 0.0
        s_q = 0.0
        for i in range(n_pairs):
            s_d += d[i]
            s_q += q[i]
        mean_d = s_d / n_pairs
        mean_q = s_q / n_pairs
        v_d = 0.0
        v_q = 0.0
        for i in range(n_pairs):
            e = d[i] - mean_d
            v_d += e * e
            e = q[i] - mean_q
            v_q += e * e
        std_d = math.sqrt(v_d / n_pairs)
        std_q = math.sqrt(v_q / n_pairs)
        # gap counts through cumulative histograms: one bin per pair instead of 30 compares.
        # bin of d = #{k in 1..20 : k/2 < d} = clip(ceil(2d) - 1, 0, 20), exact since 2d is.
        hd = np.zeros(21, dtype=np.int64)
        hq = np.zeros(11, dtype=np.int64)
        for i in range(n_pairs):
            jd = math.ceil(2.0 * d[i]) - 1.0
            jd = min(max(jd, 0.0), 20.0)
            hd[int(jd)] += 1
            # bin of q = #{k in 1..10 : k/10 <= q}; floor(10 q) is off by at most one
            qi = q[i]
            jq = int(min(max(math.floor(10.0 * qi), 0.0), 10.0))
            if jq < 10 and (jq + 1) / 10 <= qi:
                jq += 1
            if jq > 0 and jq / 10 > qi:
                jq -= 1
            hq[jq] += 1
        acc = 0
        for k in range(20, 0, -1):  # count of d > k/2 = pairs in bins >= k
            acc += hd[k]
            out[4 + k - 1] = acc
        acc = 0
        for k in range(1, 11):  # count of q < k/10 = pairs in bins < k
            acc += hq[k - 1]
            out[28 + k - 1] = acc
    out[0] = mean_d
    out[1] = std_d
    out[2] = mean_r
    out[3] = std_r
    out[24] = mean_q
    out[25] = std_q
    # (r_i + eps) / (max r + eps) is affine in r: its mean and std follow from r's
    out[26] = (mean_r + EPS) / (r_max + EPS)
    out[27] = std_r / (r_max + EPS)
    out[38] = kurt

    # ---- polygon of the end points, consecutive duplicates dropped (also across the closure)
    x[0] = r[0] * cosb[0]
    y[0] = r[0] * sinb[0]
    k = 1
    for i in range(1, n):
        xi = r[i] * cosb[i]
        yi = r[i] * sinb[i]
        x[k] = xi
        y[k] = yi
        if xi != x[k - 1] or yi != y[k - 1]:
            k += 1
    while k > 1 and x[k - 1] == x[0] and y[k - 1] == y[0]:
        k -= 1
    for j in range(39, 50):
        out[j] = 0.0
    if k < 3:
        return
    nv = k
    a2 = 0.0  # twice the signed area
    per = 0.0
    cx = 0.0
    cy = 0.0
    sx = 0.0
    sy = 0.0
    for j in range(nv):
        j1 = j + 1 if j + 1 < nv else 0
        x0 = x[j]
        y0 = y[j]
        x1 = x[j1]
        y1 = y[j1]
        ex = x1 - x0
        ey = y1 - y0
        ln = math.sqrt(ex * ex + ey * ey)
        cr = x0 * y1 - x1 * y0
        a2 += cr
        per += ln
        cx += (x0 + x1) * cr
        cy += (y0 + y1) * cr
        sx += x0
        sy += y0
        # ln > 0 as duplicates are gone, unless ex^2 + ey^2 underflowed (sub-1e-154 m edges)
        inv = 1.0 / ln if ln > 0.0 else 0.0
        ux[j] = ex * inv
        uy[j] = ey * inv
        t[j] = ln
    area_s = 0.5 * a2
    area = abs(area_s)
    if area < 1e-9:
        cx = sx / nv
        cy = sy / nv
    else:
        cx = cx / (6.0 * area_s)
        cy = cy / (6.0 * area_s)
    # arc length at each vertex (prefix sum; sequential)
    acc_t = 0.0
    for j in range(nv):
        ln = t[j]
        t[j] = acc_t
        acc_t += ln
    # distances to the centroid
    s_dl = 0.0
    dl_max = 0.0
    for j in range(nv):
        ex = x[j] - cx
        ey = y[j] - cy
        dl = math.sqrt(ex * ex + ey * ey)
        d[j] = dl
        s_dl += dl
        dl_max = max(dl_max, dl)
    mean_dl = s_dl / nv
    v_dl = 0.0
    for j in range(nv):
        e = d[j] - mean_dl
        v_dl += e * e
    std_dl = math.sqrt(v_dl / nv)
    # first Fourier harmonics c(+1), c(-1) of the arc-length parameterised curve
    inv_per = 1.0 / per
    pc = 0.0  # sum wx cos
    qs = 0.0  # sum wy sin
    rc = 0.0  # sum wy cos
    ss = 0.0  # sum wx sin
    for j in range(nv):
        jm = j - 1 if j > 0 else nv - 1
        wx = ux[jm] - ux[j]
        wy = uy[jm] - uy[j]
        c, s = _sincos_turn(t[j] * inv_per)
        pc += wx * c
        qs += wy * s
        rc += wy * c
        ss += wx * s
    scale = per / _FOUR_PI2
    # c(+1) = sum w e^{-i phi}, c(-1) = sum w e^{+i phi}, w = wx + i wy
    abs_p = scale * math.sqrt((pc + qs) ** 2 + (rc - ss) ** 2)
    abs_m = scale * math.sqrt((pc - qs) ** 2 + (rc + ss) ** 2)
    major = abs_p + abs_m
    minor = abs(abs_p - abs_m)
    out[39] = area
    out[40] = per
    out[41] = area / (per + EPS)
    out[42] = mean_dl
    out[43] = std_dl
    out[44] = major
    out[45] = minor
    out[46] = minor / (major + EPS)
    if dl_max > 0.0:
        out[47] = mean_dl / dl_max
        out[48] = std_dl / dl_max
    out[49] = 4.0 * math.pi * area / (per * per + EPS)


@njit(cache=True)
def batch_features(
    ranges: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    rmin: float,
    rmax: float,
    repl: float,
    cap: float,
    out: np.ndarray,
) -> None:
    """Features of every row of ``ranges (M, N)`` into ``out (M, 50)``, on one thread."""
    n = ranges.shape[1]
    r = np.empty(n)
    d = np.empty(n)
    q = np.empty(n)
    x = np.empty(n)
    y = np.empty(n)
    ux = np.empty(n)
    uy = np.empty(n)
    t = np.empty(n)
    for m in range(ranges.shape[0]):
        _scan_features(
            ranges[m], cosb, sinb, cyclic, rmin, rmax, repl, cap, r, d, q, x, y, ux, uy, t, out[m]
        )


@njit(cache=True, parallel=True)
def batch_features_parallel(
    ranges: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    rmin: float,
    rmax: float,
    repl: float,
    cap: float,
    out: np.ndarray,
    n_chunks: int,
) -> None:
    """As :func:`batch_features`, the batch split into ``n_chunks`` contiguous chunks (threads)."""
    m_total = ranges.shape[0]
    n = ranges.shape[1]
    for c in prange(n_chunks):
        lo = c * m_total // n_chunks
        hi = (c + 1) * m_total // n_chunks
        r = np.empty(n)
        d = np.empty(n)
        q = np.empty(n)
        x = np.empty(n)
        y = np.empty(n)
        ux = np.empty(n)
        uy = np.empty(n)
        t = np.empty(n)
        for m in range(lo, hi):
            _scan_features(
                ranges[m],
                cosb,
                sinb,
                cyclic,
                rmin,
                rmax,
                repl,
                cap,
                r,
                d,
                q,
                x,
                y,
                ux,
                uy,
                t,
                out[m],
            )
