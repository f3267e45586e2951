"""Compiled (numba) kernels of the 50 B & P features; see docs/features.md.

One scan is processed by :func:`_scan_features` in a few flat passes over its beams, so that
LLVM can vectorise the loops; :func:`batch_features` runs it over a batch with the scratch
buffers allocated once, :func:`batch_features_parallel` splits the batch over threads.

Floating-point choices (the tests compare against a plain reference to ~1e-9):
- The input cleaning (:func:`_clean`) is compiled with IEEE NaN/inf semantics: it is what
  tests them. Everything after it sees finite values only (range_max <= 1e15 m), so it may
  assume no NaN/inf and re-associate sums (``fastmath`` without ``arcp``/``afn``): the sums and
  min/max reductions vectorise, and divisions stay exact, as the relative-gap thresholds
  ``q < k/10`` need the correctly rounded ``q``.
- Standard deviations are two-pass (mean first), which keeps the circle's std at ~1e-16 and the
  kurtosis of nearly constant scans meaningful.
- ``cos``/``sin`` of the Fourier phases are branch-free polynomials (:func:`_sincos_turn`),
  not libm calls, which would stop the vectorisation of that loop.
- Serial results are reproducible bit for bit; the threaded batch may differ by 1 ulp (the
  kernel is inlined into another loop and its sums may associate differently).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# after cleaning every value is finite: no-NaN/no-inf flags are safe (see the module docstring)
_FASTMATH_FINITE = {"reassoc", "contract", "nsz", "nnan", "ninf"}
EPS = 1e-4
_TWO_PI = 2.0 * math.pi
_FOUR_PI2 = 4.0 * math.pi * math.pi
# 0 then the relative-gap thresholds k/10 (the correctly rounded decimals)
_REL_THRESHOLDS = np.array([k / 10 for k in range(11)])


# Cephes' minimax coefficients of sin and cos on [-pi/4, pi/4] (sin.c; relative error ~1e-16)
_S1 = -1.66666666666666307295e-1
_S2 = 8.33333333332211858878e-3
_S3 = -1.98412698295895385996e-4
_S4 = 2.75573136213857245213e-6
_S5 = -2.50507477628578072866e-8
_S6 = 1.58962301576546568060e-10
_C1 = 4.16666666666665929218e-2
_C2 = -1.38888888888730564116e-3
_C3 = 2.48015872888517045348e-5
_C4 = -2.75573141792967388112e-7
_C5 = 2.08757008419747316778e-9
_C6 = -1.13585365213876817300e-11


@njit(cache=True, fastmath=_FASTMATH_FINITE, error_model="numpy", inline="always")
def _sincos_turn(a: float) -> tuple[float, float]:
    """``(cos, sin)`` of ``2 pi a`` for ``a`` in [0, 1] (a fraction of a turn), to ~1e-16.

    Reduced to ``n`` quarter turns and a remainder in [-1/8, 1/8] turn (an exact subtraction),
    then minimax polynomials on [-pi/4, pi/4]; no branches and no libm calls, so the loop that
    calls it vectorises.
    """
    n = np.floor(4.0 * a + 0.5)  # a float (llvm.floor) vectorises; a float->int64 cast does not
    x = _TWO_PI * (a - 0.25 * n)
    z = x * x
    s = x + x * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    # rotate (c, s) by n quarter turns (n in 0..4) with selects, which vectorise
    odd = (n == 1.0) | (n == 3.0)
    cc = s if odd else c
    ss = c if odd else s
    cq = -cc if (n == 1.0) | (n == 2.0) else cc
    sq = -ss if (n == 2.0) | (n == 3.0) else ss
    return cq, sq


@njit(cache=True, fastmath=_FASTMATH_FINITE, error_model="numpy")
def _fourier_sums(
    ux: np.ndarray, uy: np.ndarray, t: np.ndarray, nv: int, inv_per: float
) -> tuple[float, float, float, float]:
    """``sum wx cos, sum wy sin, sum wy cos, sum wx sin`` over the vertices, ``w = u_{k-1} - u_k``.

    ``u[k]`` holds the direction of edge ``k - 1`` (``u[0]`` the last edge's), ``t[k]`` the arc
    length at vertex ``k``; the phase is ``2 pi t[k] / L`` with ``inv_per = 1 / L``. A function
    of its own so that this loop is vectorised whatever the surrounding kernel looks like.
    """
    pc = 0.0  # sum wx cos
    qs = 0.0  # sum wy sin
    rc = 0.0  # sum wy cos
    ss = 0.0  # sum wx sin
    for j in range(nv):
        wx = ux[j] - ux[j + 1]  # u_{j-1} - u_j
        wy = uy[j] - uy[j + 1]
        c, s = _sincos_turn(t[j] * inv_per)
        pc += wx * c
        qs += wy * s
        rc += wy * c
        ss += wx * s
    return pc, qs, rc, ss


@njit(cache=True)
def work_shape(n_beams: int) -> tuple[int, int]:
    """Shape of the scratch of one scan: 8 rows of N + 1 values."""
    return (8, n_beams + 1)


@njit(cache=True, fastmath={"nsz"}, error_model="numpy")
def _clean(
    raw: np.ndarray, rmin: float, rmax: float, repl: float, cap: float, r: np.ndarray
) -> None:
    """The invalid-reading policy, then the cap: ``raw (N,)`` -> ``r (N,)``, all finite.

    Compiled without the no-NaN/no-inf assumptions of the other kernels: it is what tests them.
    """
    for i in range(raw.shape[0]):
        v = raw[i]
        v = v if (v > rmin) & (v < rmax) else repl  # NaN fails both comparisons
        r[i] = v if v < cap else cap


@njit(cache=True, fastmath=_FASTMATH_FINITE, error_model="numpy")
def _scan_features(
    raw: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    par: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
) -> None:
    """The 50 features of one scan ``raw (N,)`` into ``out (50,)``.

    ``cosb``, ``sinb`` (N,): the beam directions; ``par``: ``(range_min, range_max, value of an
    invalid reading, range cap, 1 if the beams are >= 1e-6 rad apart else 0)``; ``work``:
    scratch of :func:`work_shape`.
    """
    qth = _REL_THRESHOLDS
    n = raw.shape[0]
    r = work[0]
    d = work[1]
    q = work[2]
    x = work[3]
    y = work[4]
    ux = work[5]
    uy = work[6]
    t = work[7]
    _clean(raw, par[0], par[1], par[2], par[3], r)
    # separate loops: a min/max select in the same loop as a sum or a sqrt stops vectorisation
    s_r = 0.0
    for i in range(n):
        s_r += r[i]
    r_max = r[0]
    r_min = r[0]
    for i in range(n):
        r_max = max(r_max, r[i])
        r_min = min(r_min, r[i])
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
    for k in range(4, 38):
        out[k] = 0.0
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
        # gap counts: branch-free compare-and-add passes, which vectorise (a histogram of the
        # pairs does not: measured no faster, and its branches mispredict on irregular scans)
        for k in range(20):
            th = (k + 1) / 2
            c = 0
            for i in range(n_pairs):
                c += d[i] > th
            out[4 + k] = c
        for k in range(10):
            th = qth[k + 1]
            c = 0
            for i in range(n_pairs):
                c += q[i] < th
            out[28 + k] = c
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
    for i in range(n):
        x[i] = r[i] * cosb[i]
        y[i] = r[i] * sinb[i]
    # Consecutive end points can only coincide at the sensor (r = 0): beams at least 1e-6 rad
    # apart (par[4] = 1) at r > 0 differ in direction far beyond rounding. So the check is
    # skipped when no range is 0, as under the default policy.
    n_dup = 0
    if r_min <= 0.0 or par[4] == 0.0:
        for i in range(1, n):
            n_dup += (x[i] == x[i - 1]) & (y[i] == y[i - 1])
    k = n
    if n_dup:
        k = 1
        for i in range(1, n):
            if x[i] != x[k - 1] or y[i] != y[k - 1]:
                x[k] = x[i]
                y[k] = y[i]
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
    x[nv] = x[0]  # closing vertex, so the edge loop has no wrap-around branch
    y[nv] = y[0]
    for j in range(nv):
        x0 = x[j]
        y0 = y[j]
        x1 = x[j + 1]
        y1 = y[j + 1]
        ex = x1 - x0
        ey = y1 - y0
        ln = math.sqrt(ex * ex + ey * ey)
        cr = x0 * y1 - x1 * y0
        a2 += cr
        per += ln
        cx += (x0 + x1) * cr
        cy += (y0 + y1) * cr
        # ln > 0 as duplicates are gone, unless ex^2 + ey^2 underflowed (sub-1e-154 m edges)
        inv = 1.0 / ln if ln > 0.0 else 0.0
        ux[j + 1] = ex * inv
        uy[j + 1] = ey * inv
        t[j] = ln
    ux[0] = ux[nv]  # u[j] holds the direction of edge j - 1 (cyclic)
    uy[0] = uy[nv]
    if per <= 0.0:  # all edges underflowed (vertices within ~1e-154 m): degenerate as well
        return
    area_s = 0.5 * a2
    area = abs(area_s)
    if area < 1e-9:
        cx = 0.0  # (rare) the mean of the vertices
        cy = 0.0
        for j in range(nv):
            cx += x[j]
            cy += y[j]
        cx /= nv
        cy /= nv
    else:
        cx = cx / (6.0 * area_s)
        cy = cy / (6.0 * area_s)
    # arc length at each vertex: an exclusive prefix sum of the edge lengths, as four
    # interleaved chains (a single chain waits on every addition), then the chunk offsets
    nq = nv // 4
    p0 = 0.0
    p1 = 0.0
    p2 = 0.0
    p3 = 0.0
    for j in range(nq):
        l0 = t[j]
        l1 = t[nq + j]
        l2 = t[2 * nq + j]
        l3 = t[3 * nq + j]
        t[j] = p0
        t[nq + j] = p1
        t[2 * nq + j] = p2
        t[3 * nq + j] = p3
        p0 += l0
        p1 += l1
        p2 += l2
        p3 += l3
    acc_t = p0 + p1 + p2 + p3
    for j in range(4 * nq, nv):  # the remainder, after the four chunks
        ln = t[j]
        t[j] = acc_t
        acc_t += ln
    for j in range(nq, 2 * nq):
        t[j] += p0
    o2 = p0 + p1
    for j in range(2 * nq, 3 * nq):
        t[j] += o2
    o3 = o2 + p2
    for j in range(3 * nq, 4 * nq):
        t[j] += o3
    # distances to the centroid
    s_dl = 0.0
    dl_max = 0.0
    for j in range(nv):
        ex = x[j] - cx
        ey = y[j] - cy
        dl = math.sqrt(ex * ex + ey * ey)
        d[j] = dl
        s_dl += dl
    for j in range(nv):
        dl_max = max(dl_max, d[j])
    mean_dl = s_dl / nv
    v_dl = 0.0
    for j in range(nv):
        e = d[j] - mean_dl
        v_dl += e * e
    std_dl = math.sqrt(v_dl / nv)
    # first Fourier harmonics c(+1), c(-1) of the arc-length parameterised curve
    inv_per = 1.0 / per
    pc, qs, rc, ss = _fourier_sums(ux, uy, t, nv, inv_per)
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


@njit(cache=True, error_model="numpy")
def batch_features(
    ranges: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    par: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
) -> None:
    """Features of every row of ``ranges (M, N)`` into ``out (M, 50)``, on one thread.

    Arguments as in :func:`_scan_features`; the caller owns ``work`` so that a single scan
    costs no allocation.
    """
    for m in range(ranges.shape[0]):
        _scan_features(ranges[m], cosb, sinb, cyclic, par, work, out[m])


@njit(cache=True, parallel=True, error_model="numpy")
def batch_features_parallel(
    ranges: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    cyclic: bool,
    par: np.ndarray,
    out: np.ndarray,
    n_chunks: int,
) -> None:
    """As :func:`batch_features`, the batch split into ``n_chunks`` contiguous chunks (threads)."""
    m_total = ranges.shape[0]
    n = ranges.shape[1]
    for c in prange(n_chunks):
        lo = c * m_total // n_chunks
        hi = (c + 1) * m_total // n_chunks
        work = np.empty(work_shape(n))
        for m in range(lo, hi):
            _scan_features(ranges[m], cosb, sinb, cyclic, par, work, out[m])
