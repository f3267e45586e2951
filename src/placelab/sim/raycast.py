"""Fast 2D ray casting (numba): exact casting into segment/circle worlds through a uniform
grid, and cell-exact casting into occupancy grids.

Both casters take poses ``(M, 3)`` (x, y, theta in m, m, rad) and beam angles ``(N,)`` (rad,
robot frame) and return ``(M, N)`` distances in metres to the first obstacle, or ``inf`` when
nothing lies within ``max_range``. Scans are cast in parallel (numba ``prange``); the number of
threads follows ``numba.set_num_threads``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.sim.errors import SimError

_EPS = 1e-12


# --------------------------------------------------------------------------- segment worlds
@dataclass(frozen=True)
class SegmentIndex:
    """Segments and circles binned into a uniform grid of square cells, for :func:`cast_world`.

    Parameters
    ----------
    segments : NDArray[np.float64]
        ``(K, 4)`` segments ``x0, y0, x1, y1`` (m).
    circles : NDArray[np.float64]
        ``(C, 3)`` circles ``cx, cy, radius`` (m).
    origin : tuple[float, float]
        ``(x, y)`` of the lower-left grid corner (m).
    cell : float
        Cell side (m).
    shape : tuple[int, int]
        ``(nx, ny)`` cells.
    start : NDArray[np.int64]
        ``(nx * ny + 1,)`` CSR offsets into ``items`` (cell ``ix + iy * nx``).
    items : NDArray[np.int64]
        Primitive ids per cell; ``< K`` a segment, ``>= K`` circle ``id - K``.
    """

    segments: NDArray[np.float64]
    circles: NDArray[np.float64]
    origin: tuple[float, float]
    cell: float
    shape: tuple[int, int]
    start: NDArray[np.int64]
    items: NDArray[np.int64]


def build_index(
    segments: ArrayLike,
    circles: ArrayLike | None = None,
    *,
    cell: float = 0.5,
    allow_empty: bool = False,
) -> SegmentIndex:
    """Bin ``segments (K, 4)`` and ``circles (C, 3)`` (m) into a grid of ``cell``-metre cells.

    A segment is listed in every cell its line crosses (tested exactly against the cell box,
    slightly enlarged so that hits on cell borders are never missed). ``allow_empty`` accepts
    a world without primitives (for casting only the per-scan circles of :func:`cast_world`).
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    cir = (
        np.zeros((0, 3))
        if circles is None
        else np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    )
    if len(seg) == 0 and len(cir) == 0:
        if not allow_empty:
            raise SimError("ray casting: the world has no walls (0 segments, 0 circles)")
        # an empty world (only per-scan circles will be cast): one empty cell
        return SegmentIndex(
            seg, cir, (0.0, 0.0), float(cell), (1, 1), np.zeros(2, np.int64), np.zeros(0, np.int64)
        )
    if not (cell > 0 and math.isfinite(cell)):
        raise SimError(f"ray casting: cell size must be > 0 m, got {cell!r}")
    if not (np.isfinite(seg).all() and np.isfinite(cir).all()):
        raise SimError("ray casting: non-finite coordinates in the world's segments or circles")
    xs = np.concatenate([seg[:, 0], seg[:, 2], cir[:, 0] - cir[:, 2], cir[:, 0] + cir[:, 2]])
    ys = np.concatenate([seg[:, 1], seg[:, 3], cir[:, 1] - cir[:, 2], cir[:, 1] + cir[:, 2]])
    x0, y0 = float(xs.min()) - cell, float(ys.min()) - cell
    nx = math.ceil((float(xs.max()) + cell - x0) / cell) + 1
    ny = math.ceil((float(ys.max()) + cell - y0) / cell) + 1
    start, items = _bin_primitives(seg, cir, x0, y0, cell, nx, ny)
    return SegmentIndex(seg, cir, (x0, y0), float(cell), (nx, ny), start, items)


@nb.njit(cache=True)
def _seg_hits_box(ax, ay, bx, by, x0, y0, x1, y1):  # pragma: no cover - numba
    # Liang-Barsky clip of segment a->b against the box
    dx = bx - ax
    dy = by - ay
    t0 = 0.0
    t1 = 1.0
    p = (-dx, dx, -dy, dy)
    q = (ax - x0, x1 - ax, ay - y0, y1 - ay)
    for k in range(4):
        if abs(p[k]) < _EPS:
            if q[k] < 0.0:
                return False
        else:
            r = q[k] / p[k]
            if p[k] < 0.0:
                if r > t1:
                    return False
                if r > t0:
                    t0 = r
            else:
                if r < t0:
                    return False
                if r < t1:
                    t1 = r
    return True


@nb.njit(cache=True)
def _bin_primitives(seg, cir, gx0, gy0, cs, nx, ny):  # pragma: no cover - numba
    k = seg.shape[0]
    total = k + cir.shape[0]
    counts = np.zeros(nx * ny, dtype=np.int64)
    pad = 1e-6
    for pass_ in range(2):
        if pass_ == 1:
            start = np.zeros(nx * ny + 1, dtype=np.int64)
            for c in range(nx * ny):
                start[c + 1] = start[c] + counts[c]
            items = np.empty(start[-1], dtype=np.int64)
            fill = start[:-1].copy()
        for p in range(total):
            if p < k:
                ax, ay, bx, by = seg[p, 0], seg[p, 1], seg[p, 2], seg[p, 3]
                lx, hx = min(ax, bx), max(ax, bx)
                ly, hy = min(ay, by), max(ay, by)
            else:
                cx, cy, r = cir[p - k, 0], cir[p - k, 1], cir[p - k, 2]
                lx, hx, ly, hy = cx - r, cx + r, cy - r, cy + r
            i0 = max(int((lx - gx0) / cs) - 1, 0)
            i1 = min(int((hx - gx0) / cs) + 1, nx - 1)
            j0 = max(int((ly - gy0) / cs) - 1, 0)
            j1 = min(int((hy - gy0) / cs) + 1, ny - 1)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    bx0 = gx0 + i * cs - pad
                    by0 = gy0 + j * cs - pad
                    bx1 = bx0 + cs + 2 * pad
                    by1 = by0 + cs + 2 * pad
                    if p < k:
                        hit = _seg_hits_box(ax, ay, bx, by, bx0, by0, bx1, by1)
                    else:
                        ddx = max(bx0 - cx, 0.0, cx - bx1)
                        ddy = max(by0 - cy, 0.0, cy - by1)
                        hit = ddx * ddx + ddy * ddy <= r * r
                    if hit:
                        c = i + j * nx
                        if pass_ == 0:
                            counts[c] += 1
                        else:
                            items[fill[c]] = p
                            fill[c] += 1
    return start, items


@nb.njit(cache=True, inline="always")
def _ray_segment(ox, oy, dx, dy, ax, ay, bx, by):  # pragma: no cover - numba
    # ray o + t d (t >= 0) against segment a + s (b - a), s in [0, 1]
    ex = bx - ax
    ey = by - ay
    den = dx * ey - dy * ex
    if abs(den) < _EPS:
        return np.inf
    wx = ax - ox
    wy = ay - oy
    t = (wx * ey - wy * ex) / den
    s = (wx * dy - wy * dx) / den
    if t < 0.0 or s < -1e-9 or s > 1.0 + 1e-9:
        return np.inf
    return t


@nb.njit(cache=True, inline="always")
def _ray_circle(ox, oy, dx, dy, cx, cy, r):  # pragma: no cover - numba
    # |o + t d - c|^2 = r^2 with |d| = 1; first t >= 0 (0 when o is inside)
    fx = ox - cx
    fy = oy - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc < 0.0 or b > 0.0:
        return np.inf
    return -b - math.sqrt(disc)


@nb.njit(cache=True, inline="always")
def _dda_axis(f, d, cs):  # pragma: no cover - numba
    """Amanatides-Woo set-up on one axis: cell index, step, t per cell, t to the first border.

    ``f`` is the start coordinate in cell units, ``d`` the ray direction component, ``cs``
    the cell size (m).
    """
    i = math.floor(f)
    if d > 0.0:
        return i, 1, cs / d, ((i + 1) - f) * cs / d
    if d < 0.0:
        return i, -1, -cs / d, (f - i) * cs / -d
    return i, 0, np.inf, np.inf


@nb.njit(cache=True, parallel=True)
def _cast_index(
    poses, angles, seg, cir, start, items, gx0, gy0, cs, nx, ny, max_range, dyn
):  # pragma: no cover - numba
    m = poses.shape[0]
    n = angles.shape[0]
    k = seg.shape[0]
    out = np.empty((m, n))
    n_dyn = dyn.shape[1]
    for si in nb.prange(m):
        ox = poses[si, 0]
        oy = poses[si, 1]
        th = poses[si, 2]
        for bi in range(n):
            a = th + angles[bi]
            dx = math.cos(a)
            dy = math.sin(a)
            best = np.inf
            # moving clutter (people) is not binned: a handful of circles per scan
            for q in range(n_dyn):
                r = dyn[si, q, 2]
                if r > 0.0:
                    t = _ray_circle(ox, oy, dx, dy, dyn[si, q, 0], dyn[si, q, 1], r)
                    if t < best:
                        best = t
            # Amanatides-Woo traversal of the uniform grid
            ix, stepx, tdx, tmx = _dda_axis((ox - gx0) / cs, dx, cs)
            iy, stepy, tdy, tmy = _dda_axis((oy - gy0) / cs, dy, cs)
            t_enter = 0.0
            while t_enter <= max_range and t_enter < best:
                if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
                    if (ix < 0 and stepx <= 0) or (ix >= nx and stepx >= 0):
                        break
                    if (iy < 0 and stepy <= 0) or (iy >= ny and stepy >= 0):
                        break
                else:
                    c = ix + iy * nx
                    for p in range(start[c], start[c + 1]):
                        it = items[p]
                        if it < k:
                            t = _ray_segment(
                                ox, oy, dx, dy, seg[it, 0], seg[it, 1], seg[it, 2], seg[it, 3]
                            )
                        else:
                            j = it - k
                            t = _ray_circle(ox, oy, dx, dy, cir[j, 0], cir[j, 1], cir[j, 2])
                        if t < best:
                            best = t
                if tmx < tmy:
                    t_exit = tmx
                    tmx += tdx
                    ix += stepx
                else:
                    t_exit = tmy
                    tmy += tdy
                    iy += stepy
                if best <= t_exit:
                    break
                t_enter = t_exit
            out[si, bi] = best if best <= max_range else np.inf
    return out


def _check_poses_angles(poses: ArrayLike, angles: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    p = np.ascontiguousarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise SimError(f"ray casting: poses must have shape (M, 3) (x, y, theta), got {p.shape}")
    if not np.isfinite(p).all():
        raise SimError("ray casting: non-finite pose; expected finite x, y, theta")
    a = np.ascontiguousarray(angles, dtype=np.float64).ravel()
    if a.size == 0:
        raise SimError("ray casting: no beam angles; expected at least one")
    return p, a


def cast_world(
    index: SegmentIndex,
    poses: ArrayLike,
    angles: ArrayLike,
    *,
    max_range: float,
    dynamic: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Exact ranges ``(M, N)`` (m; ``inf`` = no hit within ``max_range``) from every pose.

    Parameters
    ----------
    index : SegmentIndex
        The static world, from :func:`build_index`.
    poses : ArrayLike
        ``(M, 3)`` sensor poses ``x, y, theta`` (m, m, rad).
    angles : ArrayLike
        ``(N,)`` beam angles in the sensor frame (rad).
    max_range : float
        Longest distance searched (m).
    dynamic : ArrayLike or None, default=None
        Optional ``(M, P, 3)`` per-scan circles ``cx, cy, r`` (moving people; r <= 0
        marks an unused slot).
    """
    p, a = _check_poses_angles(poses, angles)
    dyn = np.zeros((len(p), 0, 3)) if dynamic is None else np.asarray(dynamic, dtype=np.float64)
    if dyn.ndim != 3 or dyn.shape[0] != len(p) or dyn.shape[2] != 3:
        raise SimError(
            f"ray casting: dynamic circles must have shape ({len(p)}, P, 3), got {dyn.shape}"
        )
    return _cast_index(
        p,
        a,
        index.segments,
        index.circles,
        index.start,
        index.items,
        index.origin[0],
        index.origin[1],
        index.cell,
        index.shape[0],
        index.shape[1],
        float(max_range),
        np.ascontiguousarray(dyn),
    )


def cast_naive(
    segments: ArrayLike,
    circles: ArrayLike | None,
    poses: ArrayLike,
    angles: ArrayLike,
    *,
    max_range: float,
) -> NDArray[np.float64]:
    """Reference caster: every beam against every segment and circle (vectorised NumPy).

    Same result as :func:`cast_world`; used as the baseline in ``benchmarks/bench_sim.py`` and
    to check the fast caster in the tests. Memory grows as ``N * K`` per scan.
    """
    p, a = _check_poses_angles(poses, angles)
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    cir = np.zeros((0, 3)) if circles is None else np.asarray(circles, dtype=np.float64)
    out = np.empty((len(p), len(a)))
    ex = (seg[:, 2] - seg[:, 0])[None, :]
    ey = (seg[:, 3] - seg[:, 1])[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        for i, (ox, oy, th) in enumerate(p):
            dx = np.cos(th + a)[:, None]
            dy = np.sin(th + a)[:, None]
            den = dx * ey - dy * ex
            wx = (seg[:, 0] - ox)[None, :]
            wy = (seg[:, 1] - oy)[None, :]
            t = (wx * ey - wy * ex) / den
            s = (wx * dy - wy * dx) / den
            ok = (np.abs(den) >= _EPS) & (t >= 0) & (s >= -1e-9) & (s <= 1 + 1e-9)
            best = np.where(ok, t, np.inf).min(axis=1, initial=np.inf)
            if len(cir):
                fx = (ox - cir[:, 0])[None, :]
                fy = (oy - cir[:, 1])[None, :]
                b = fx * dx + fy * dy
                c = fx * fx + fy * fy - cir[:, 2][None, :] ** 2
                disc = b * b - c
                tc = np.where((disc >= 0) & (b <= 0), -b - np.sqrt(np.maximum(disc, 0)), np.inf)
                tc = np.where(c <= 0, 0.0, tc)
                best = np.minimum(best, tc.min(axis=1))
            out[i] = np.where(best <= max_range, best, np.inf)
    return out


# --------------------------------------------------------------------------- occupancy grids
@nb.njit(cache=True, parallel=True)
def _cast_grid(poses, angles, occ, gx0, gy0, res, max_range):  # pragma: no cover - numba
    m = poses.shape[0]
    n = angles.shape[0]
    ny, nx = occ.shape
    out = np.empty((m, n))
    for si in nb.prange(m):
        ox = poses[si, 0]
        oy = poses[si, 1]
        th = poses[si, 2]
        fx = (ox - gx0) / res
        fy = (oy - gy0) / res
        for bi in range(n):
            a = th + angles[bi]
            dx = math.cos(a)
            dy = math.sin(a)
            ix, stepx, tdx, tmx = _dda_axis(fx, dx, res)
            iy, stepy, tdy, tmy = _dda_axis(fy, dy, res)
            t = 0.0
            hit = np.inf
            while t <= max_range:
                if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
                    break  # left the map: nothing more to hit
                if occ[iy, ix]:
                    hit = t
                    break
                if tmx < tmy:
                    t = tmx
                    tmx += tdx
                    ix += stepx
                else:
                    t = tmy
                    tmy += tdy
                    iy += stepy
            out[si, bi] = hit if hit <= max_range else np.inf
    return out


def cast_grid(
    occupied: ArrayLike,
    resolution: float,
    origin: tuple[float, float],
    poses: ArrayLike,
    angles: ArrayLike,
    *,
    max_range: float,
) -> NDArray[np.float64]:
    """Ranges ``(M, N)`` (m) to the boundary of the first occupied cell along each beam.

    Parameters
    ----------
    occupied : ArrayLike
        ``(H, W)`` boolean grid, row 0 at the *bottom* (``y = origin[1]``), column 0
        at ``x = origin[0]``.
    resolution : float
        Cell side (m).
    origin : tuple[float, float]
        World ``(x, y)`` of the lower-left corner of cell ``[0, 0]`` (m).
    poses, angles, max_range : ArrayLike, ArrayLike, float
        As in :func:`cast_world`. A pose inside an occupied cell gives
        range 0; a beam leaving the grid without a hit gives ``inf``.
    """
    p, a = _check_poses_angles(poses, angles)
    occ = np.ascontiguousarray(occupied, dtype=np.bool_)
    if occ.ndim != 2:
        raise SimError(f"ray casting: occupancy grid must be 2-D, got shape {occ.shape}")
    if not (resolution > 0):
        raise SimError(f"ray casting: grid resolution must be > 0 m, got {resolution!r}")
    return _cast_grid(
        p, a, occ, float(origin[0]), float(origin[1]), float(resolution), float(max_range)
    )
