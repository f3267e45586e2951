"""Occupancy grids built from a log with poses: ray-cast log-odds mapping.

Every reading of every scan updates the cells its beam crosses (traced cell by cell, as
Amanatides & Woo's grid traversal): cells before the endpoint become more likely free
(``l_free``), the endpoint's cell more likely occupied (``l_occ``). A reading with no return
(infinite, or ``>= range_max`` of the sensor, e.g. the SICK's 81.91 m code) and a valid reading
longer than ``max_range`` mark cells free up to ``free_cap`` and no endpoint: open space, not a
wall. Readings that are NaN or ``<= range_min`` are skipped. Log-odds are clamped to
``[l_min, l_max]`` so that a wall a person walked past recovers, and so that no cell becomes
certain. A cell is occupied when its probability is at least ``occupied_p``, free when at most
``free_p``, unknown otherwise (and where no beam reached).

Memory is bounded: the log is read in chunks of scans (:func:`placelab.io.iter_scans`) and
the grid grows (by whole margins) to take in each chunk, so no per-beam array of the whole log
is ever held.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from placelab.io import OccupancyMap
from placelab.mapping.errors import MappingError
from placelab.scan import ScanSet


@dataclass(frozen=True)
class OccupancyParams:
    """Parameters of :func:`build_occupancy`.

    Attributes
    ----------
    resolution : float, default=0.05
        Cell side (m).
    max_range : float, default=30.0
        Valid readings longer than this (m) mark free space only (no endpoint).
    free_cap : float, default=10.0
        How far (m) no-return and too-long readings mark cells free.
    l_occ : float, default=0.85
        Log-odds added at the endpoint.
    l_free : float, default=-0.4
        Log-odds added along the beam.
    l_min : float, default=-2.0
        Log-odds clamp, low end.
    l_max : float, default=3.5
        Log-odds clamp, high end.
    occupied_p : float, default=0.65
        Probability threshold of occupied cells (at least).
    free_p : float, default=0.35
        Probability threshold of free cells (at most).
    margin : float, default=10.0
        The grid grows by at least this much (m) when a scan leaves it.

    Raises
    ------
    MappingError
        A length that is not a positive number, log-odds not ``l_free < 0 < l_occ`` and
        ``l_min < 0 < l_max``, or thresholds not ``0 < free_p < 0.5 < occupied_p < 1``.
    """

    resolution: float = 0.05
    max_range: float = 30.0
    free_cap: float = 10.0
    l_occ: float = 0.85
    l_free: float = -0.4
    l_min: float = -2.0
    l_max: float = 3.5
    occupied_p: float = 0.65
    free_p: float = 0.35
    margin: float = 10.0

    def __post_init__(self) -> None:
        for name in ("resolution", "max_range", "free_cap", "margin"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise MappingError(f"{name} {v!r}: expected a positive number (m)")
        if not (self.l_free < 0 < self.l_occ and self.l_min < 0 < self.l_max):
            raise MappingError(
                f"log-odds l_free={self.l_free}, l_occ={self.l_occ}, clamp "
                f"[{self.l_min}, {self.l_max}]: expected l_free < 0 < l_occ, l_min < 0 < l_max"
            )
        if not (0 < self.free_p < 0.5 < self.occupied_p < 1):
            raise MappingError(
                f"thresholds free_p={self.free_p}, occupied_p={self.occupied_p}: expected "
                "0 < free_p < 0.5 < occupied_p < 1"
            )


@dataclass(frozen=True)
class OccupancyGrid:
    """A log-odds occupancy grid, row 0 at the bottom (as the grids of :mod:`placelab.io`).

    Attributes
    ----------
    log_odds : ndarray of float32, shape (H, W)
        Log-odds of occupancy (0 = never observed, or balanced).
    observed : ndarray of bool, shape (H, W)
        Cells some beam reached.
    resolution : float
        Cell side (m).
    origin : tuple[float, float]
        World ``(x, y)`` of the lower-left corner of cell (0, 0) (m).
    params : OccupancyParams
        The parameters it was built with.
    n_scans : int
        Scans integrated.
    n_beams : int
        Readings integrated (with an endpoint or free only).
    n_skipped_scans : int
        Scans without a finite pose, left out.
    """

    log_odds: NDArray[np.float32]
    observed: NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float]
    params: OccupancyParams
    n_scans: int
    n_beams: int
    n_skipped_scans: int

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` cells."""
        return (int(self.log_odds.shape[0]), int(self.log_odds.shape[1]))

    @property
    def probability(self) -> NDArray[np.float64]:
        """``(H, W)`` occupancy probability (0.5 where unobserved)."""
        return 1.0 / (1.0 + np.exp(-self.log_odds.astype(np.float64)))

    def to_map(self, source: str = "") -> OccupancyMap:
        """The trinary :class:`~placelab.io.OccupancyMap` (thresholds of ``params``)."""
        p = self.probability
        occupied = self.observed & (p >= self.params.occupied_p)
        free = self.observed & (p <= self.params.free_p)
        return OccupancyMap(
            occupied=occupied,
            free=free,
            resolution=self.resolution,
            origin=(self.origin[0], self.origin[1], 0.0),
            source=source,
        )


class _Grid:
    """The growing grid while a log is integrated.

    Its lower-left cell is ``(ci, ri)`` on the global lattice of ``res`` (cell ``(i, j)`` covers
    ``[i, i + 1) * res`` in x), kept as integers so that where a point falls does not depend on
    how the log was chunked.
    """

    def __init__(self, res: float) -> None:
        self.res = res
        self.lo = np.zeros((0, 0), dtype=np.float32)
        self.seen = np.zeros((0, 0), dtype=np.bool_)
        self.ci = 0
        self.ri = 0

    @property
    def origin(self) -> tuple[float, float]:
        return (self.ci * self.res, self.ri * self.res)

    def cover(self, x0: float, y0: float, x1: float, y1: float, margin: float) -> None:
        """Grow (never shrink; by at least ``margin`` m) so that the box ``[x0, x1] x [y0, y1]``
        (m) is inside."""
        res = self.res
        h, w = self.lo.shape
        b0, b1 = math.floor(x0 / res), math.floor(x1 / res)
        a0, a1 = math.floor(y0 / res), math.floor(y1 / res)
        if h and b0 >= self.ci and a0 >= self.ri and b1 < self.ci + w and a1 < self.ri + h:
            return
        m = math.ceil(margin / res)
        if h:
            c_lo = self.ci if b0 >= self.ci else b0 - m
            r_lo = self.ri if a0 >= self.ri else a0 - m
            c_hi = self.ci + w if b1 < self.ci + w else b1 + 1 + m
            r_hi = self.ri + h if a1 < self.ri + h else a1 + 1 + m
        else:
            c_lo, r_lo, c_hi, r_hi = b0 - m, a0 - m, b1 + 1 + m, a1 + 1 + m
        lo = np.zeros((r_hi - r_lo, c_hi - c_lo), dtype=np.float32)
        seen = np.zeros(lo.shape, dtype=np.bool_)
        if h:
            dr, dc = self.ri - r_lo, self.ci - c_lo
            lo[dr : dr + h, dc : dc + w] = self.lo
            seen[dr : dr + h, dc : dc + w] = self.seen
        self.ci, self.ri = c_lo, r_lo
        self.lo, self.seen = lo, seen


def build_occupancy(
    chunks: Iterable[ScanSet], params: OccupancyParams | None = None
) -> OccupancyGrid:
    """Integrate scans with poses (in chunks, e.g. :func:`placelab.io.iter_scans`) into a
    log-odds grid (method in the module docstring).

    Parameters
    ----------
    chunks : iterable of ScanSet
        The log's scans with poses, in chunks.
    params : OccupancyParams or None, default=None
        How to build it (None: the defaults of :class:`OccupancyParams`).

    Returns
    -------
    OccupancyGrid
        The grid, cropped to the observed cells plus one metre.

    Raises
    ------
    MappingError
        The scans have no poses, or no scan has a finite pose.
    """
    prm = params or OccupancyParams()
    grid = _Grid(prm.resolution)
    n_scans = n_beams = skipped = 0
    for scans in chunks:
        if len(scans) == 0:
            continue
        if scans.poses is None or not scans.has_poses:
            raise MappingError(
                f"{scans.info.source or 'the input'}: the scans have no poses; an "
                "occupancy map needs poses (a corrected CARMEN log, ROBOTLASER1 + VERTEX2, a "
                "bag with odometry or tf)"
            )
        poses = scans.poses
        ok = np.isfinite(poses).all(axis=1)
        skipped += int((~ok).sum())
        if not ok.any():
            continue
        poses = poses[ok]
        r = scans.ranges[ok]
        lim = max(prm.max_range, prm.free_cap)
        reach = min(lim, float(np.nanmax(np.where(np.isfinite(r), r, lim), initial=0.0)))
        x0, y0 = poses[:, 0].min() - reach, poses[:, 1].min() - reach
        x1, y1 = poses[:, 0].max() + reach, poses[:, 1].max() + reach
        grid.cover(x0, y0, x1, y1, prm.margin)
        n_beams += _integrate(
            grid.lo,
            grid.seen,
            float(grid.ci),
            float(grid.ri),
            grid.res,
            np.ascontiguousarray(poses),
            np.ascontiguousarray(r, dtype=np.float64),
            scans.layout.angles,
            float(scans.range_min),
            float(scans.range_max),
            prm.max_range,
            prm.free_cap,
            prm.l_free,
            prm.l_occ,
            prm.l_min,
            prm.l_max,
        )
        n_scans += len(poses)
    if n_scans == 0:
        raise MappingError("no scan with a finite pose: nothing to map")
    # crop the growth margins: the observed cells plus one metre
    rows, cols = np.nonzero(grid.seen.any(axis=1))[0], np.nonzero(grid.seen.any(axis=0))[0]
    pad = math.ceil(1.0 / prm.resolution)
    h, w = grid.seen.shape
    r0, r1 = (max(rows[0] - pad, 0), min(rows[-1] + pad + 1, h)) if rows.size else (0, h)
    c0, c1 = (max(cols[0] - pad, 0), min(cols[-1] + pad + 1, w)) if cols.size else (0, w)
    return OccupancyGrid(
        log_odds=np.ascontiguousarray(grid.lo[r0:r1, c0:c1]),
        observed=np.ascontiguousarray(grid.seen[r0:r1, c0:c1]),
        resolution=prm.resolution,
        origin=((grid.ci + c0) * prm.resolution, (grid.ri + r0) * prm.resolution),
        params=prm,
        n_scans=n_scans,
        n_beams=n_beams,
        n_skipped_scans=skipped,
    )


@njit(cache=True)
def _integrate(
    lo: NDArray[np.float32],
    seen: NDArray[np.bool_],
    oc: float,
    orow: float,
    res: float,
    poses: NDArray[np.float64],
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64],
    range_min: float,
    range_max: float,
    max_range: float,
    free_cap: float,
    l_free: float,
    l_occ: float,
    l_min: float,
    l_max: float,
) -> int:  # pragma: no cover - compiled; tested through build_occupancy
    """Trace every beam of ``(M, N)`` readings into ``lo``/``seen`` (whose cell (0, 0) is lattice
    cell ``(oc, orow)``); returns the readings used."""
    h, w = lo.shape
    used = 0
    for k in range(poses.shape[0]):
        px, py, pth = poses[k, 0], poses[k, 1], poses[k, 2]
        for j in range(angles.shape[0]):
            r = ranges[k, j]
            if math.isnan(r) or r <= range_min:
                continue
            hit = True
            if r >= range_max or r > max_range:  # no return / too long: free space only
                hit = False
                r = min(r, free_cap)
            used += 1
            a = pth + angles[j]
            # grid coordinates (cells) of the start and the end
            sx = px / res - oc
            sy = py / res - orow
            dx = math.cos(a)
            dy = math.sin(a)
            ex = sx + r * dx / res
            ey = sy + r * dy / res
            cx = math.floor(sx)
            cy = math.floor(sy)
            tx_cell = math.floor(ex)
            ty_cell = math.floor(ey)
            step_x = 1 if dx > 0 else -1
            step_y = 1 if dy > 0 else -1
            # distance along the ray (cells) to the first vertical / horizontal cell border
            if dx != 0.0:
                nb = cx + 1 if dx > 0 else cx
                t_max_x = (nb - sx) / dx
                t_dx = abs(1.0 / dx)
            else:
                t_max_x = 1e30
                t_dx = 1e30
            if dy != 0.0:
                nb = cy + 1 if dy > 0 else cy
                t_max_y = (nb - sy) / dy
                t_dy = abs(1.0 / dy)
            else:
                t_max_y = 1e30
                t_dy = 1e30
            n_cells = abs(tx_cell - cx) + abs(ty_cell - cy)
            for _ in range(n_cells):
                if 0 <= cx < w and 0 <= cy < h:
                    v = lo[cy, cx] + l_free
                    lo[cy, cx] = l_min if v < l_min else v
                    seen[cy, cx] = True
                if t_max_x < t_max_y:
                    t_max_x += t_dx
                    cx += step_x
                else:
                    t_max_y += t_dy
                    cy += step_y
            if 0 <= cx < w and 0 <= cy < h:
                if hit:
                    v = lo[cy, cx] + l_occ
                    lo[cy, cx] = l_max if v > l_max else v
                else:
                    v = lo[cy, cx] + l_free
                    lo[cy, cx] = l_min if v < l_min else v
                seen[cy, cx] = True
    return used
