"""Test-only reference of the 50 features, written straight from ``shared/spec/features.md``.

Deliberately simple and independent of ``placelab.features``: one scan at a time, Python lists
and NumPy statistics, the polygon built vertex by vertex, and the Fourier coefficients by direct
numerical integration of ``(1/L) * integral z(t) exp(-i 2 pi n t / L) dt`` (Gauss-Legendre on
every edge) instead of the closed form the product uses. Slow; for tests only.
"""

from __future__ import annotations

import math

import numpy as np

EPS = 1e-4
# 24-point Gauss-Legendre: exact to rounding for z(t) e^{-i w t} on an edge of phase <= 2 pi
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


def clean_ranges(ranges, range_min, range_max, invalid_policy="range_max", range_cap=None):
    """The spec's invalid-reading policy, then the optional cap."""
    out = []
    for v in ranges:
        v = float(v)
        invalid = math.isnan(v) or math.isinf(v) or v <= range_min or v >= range_max
        if invalid:
            v = range_max if invalid_policy == "range_max" else 0.0
        if range_cap is not None and v > range_cap:
            v = range_cap
        out.append(v)
    return out


def polygon_vertices(r, angles):
    """Beam end points in beam order, consecutive duplicates dropped (also across closure)."""
    verts = []
    for rk, th in zip(r, angles, strict=True):
        v = (rk * math.cos(th), rk * math.sin(th))
        if not verts or v != verts[-1]:
            verts.append(v)
    while len(verts) > 1 and verts[-1] == verts[0]:
        verts.pop()
    return verts


def fourier_coefficient(verts, n):
    """``c(n) = (1/L) * integral_0^L z(t) exp(-i 2 pi n t / L) dt`` by quadrature per edge."""
    z = [complex(x, y) for x, y in verts]
    k = len(z)
    lengths = [abs(z[(j + 1) % k] - z[j]) for j in range(k)]
    total = sum(lengths)
    acc = 0.0 + 0.0j
    t0 = 0.0
    for j in range(k):
        a, b, ln = z[j], z[(j + 1) % k], lengths[j]
        s = 0.5 * (_GL_X + 1.0)  # nodes on [0, 1] of the edge
        zt = a + (b - a) * s
        t = t0 + ln * s
        acc += 0.5 * ln * np.sum(_GL_W * zt * np.exp(-2j * math.pi * n * t / total))
        t0 += ln
    return acc / total


def reference_features(
    ranges,
    angles,
    range_min,
    range_max,
    *,
    cyclic,
    invalid_policy="range_max",
    range_cap=None,
):
    """The 50 features of one scan, as a list of floats in the spec's order."""
    r = clean_ranges(ranges, range_min, range_max, invalid_policy, range_cap)
    n = len(r)
    pairs = [(i, (i + 1) % n) for i in range(n)] if cyclic else [(i, i + 1) for i in range(n - 1)]
    d = [abs(r[i] - r[j]) for i, j in pairs]
    q = [(min(r[i], r[j]) + EPS) / (max(r[i], r[j]) + EPS) for i, j in pairs]

    def mean(v):
        return float(np.mean(v)) if len(v) else 0.0

    def std(v):
        return float(np.std(v)) if len(v) else 0.0  # population std (ddof=0)

    feats = [mean(d), std(d), mean(r), std(r)]
    feats += [sum(1 for di in d if di > 0.5 * k) for k in range(1, 21)]
    feats += [mean(q), std(q)]
    rmax = max(r)
    norm = [(ri + EPS) / (rmax + EPS) for ri in r]
    feats += [mean(norm), std(norm)]
    feats += [sum(1 for qi in q if qi < k / 10) for k in range(1, 11)]
    if max(r) - min(r) <= 1e-12 * max(1.0, max(r)):
        kurt = 0.0
    else:
        mu = mean(r)
        kurt = sum((ri - mu) ** 4 for ri in r) / (n * std(r) ** 4)
    feats.append(kurt)

    verts = polygon_vertices(r, angles)
    if len(verts) < 3:
        return feats + [0.0] * 11
    k = len(verts)
    signed = 0.0
    perim = 0.0
    for j in range(k):
        (x0, y0), (x1, y1) = verts[j], verts[(j + 1) % k]
        signed += 0.5 * (x0 * y1 - x1 * y0)
        perim += math.hypot(x1 - x0, y1 - y0)
    area = abs(signed)
    if abs(signed) < 1e-9:
        cx = sum(v[0] for v in verts) / k
        cy = sum(v[1] for v in verts) / k
    else:
        cx = cy = 0.0
        for j in range(k):
            (x0, y0), (x1, y1) = verts[j], verts[(j + 1) % k]
            cr = x0 * y1 - x1 * y0
            cx += (x0 + x1) * cr
            cy += (y0 + y1) * cr
        cx /= 6.0 * signed
        cy /= 6.0 * signed
    delta = [math.hypot(x - cx, y - cy) for x, y in verts]
    cp = abs(fourier_coefficient(verts, 1))
    cm = abs(fourier_coefficient(verts, -1))
    major = cp + cm
    minor = abs(cp - cm)
    dmax = max(delta)
    nd = [dk / dmax for dk in delta] if dmax > 0 else [0.0] * k
    feats += [
        area,
        perim,
        area / (perim + EPS),
        mean(delta),
        std(delta),
        major,
        minor,
        minor / (major + EPS),
        mean(nd),
        std(nd),
        4 * math.pi * area / (perim**2 + EPS),
    ]
    return feats


def reference_batch(ranges, layout, range_min, range_max, **kw):
    """``reference_features`` of every row, as an ``(M, 50)`` array."""
    angles = [layout.angle_min + i * layout.angle_increment for i in range(layout.n_beams)]
    return np.array(
        [
            reference_features(row, angles, range_min, range_max, cyclic=layout.is_cyclic, **kw)
            for row in np.asarray(ranges, dtype=float)
        ],
        dtype=float,
    )
