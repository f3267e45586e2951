"""Registration of a log onto an occupancy map: the similarity transform that lays the log's
scan endpoints onto the map's walls.

A labelled map drawn from another SLAM run (or redrawn by hand) is in its own frame and at its
own, often only roughly known, scale. :func:`register_scans` finds the similarity transform
``q = s R(theta) p + t`` from the log's world frame (``p``, m) to the map's (``q``, m) in two
steps:

1. coarse, global: for every rotation (``rotation_step``) and scale (``scale_step`` over
   ``scale_range``) the endpoints are rasterised at ``coarse_resolution`` and cross-correlated
   (FFT) with a blurred image of the map's walls, which scores every translation at once;
2. fine, local: the best ``n_candidates`` coarse poses are refined by trimmed ICP with a
   similarity (Umeyama) step against the wall cells, with a shrinking inlier distance.

The map's walls are its occupied cells next to a free cell (only those can end a beam; an
occupied area drawn solid, as in the ipa maps, has no inside). The fit is reported as the
fraction of endpoints within ``inlier_distance`` of a wall (in log metres) and the RMS distance
of those inliers; :func:`register_scans` refuses a fit whose inlier fraction is below
``min_inlier_fraction`` with a :class:`MappingError` naming both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab import viz
from placelab.io import OccupancyMap
from placelab.mapping.errors import MappingError
from placelab.scan import ScanSet


@dataclass(frozen=True)
class Similarity2D:
    """``q = scale * R(theta) @ p + (tx, ty)``: log world frame -> map frame (m).

    Attributes
    ----------
    scale : float, default=1.0
        Map metres per log metre.
    theta : float, default=0.0
        Rotation (rad, counter-clockwise).
    tx, ty : float, default=0.0
        Translation (map m).
    """

    scale: float = 1.0
    theta: float = 0.0
    tx: float = 0.0
    ty: float = 0.0

    @property
    def matrix(self) -> NDArray[np.float64]:
        """``(2, 2)`` ``scale * R(theta)``."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return self.scale * np.array([[c, -s], [s, c]])

    def apply(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Points ``(M, 2)`` (log m) in the map frame (m)."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return p @ self.matrix.T + np.array([self.tx, self.ty])

    def apply_poses(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Poses ``(M, 3)`` ``(x, y, theta)`` in the map frame (the heading turns by ``theta``)."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        out = np.empty_like(p)
        out[:, :2] = self.apply(p[:, :2])
        out[:, 2] = np.mod(p[:, 2] + self.theta + math.pi, 2 * math.pi) - math.pi
        return out

    def inverse(self) -> Similarity2D:
        """The transform from the map frame back to the log's."""
        s = 1.0 / self.scale
        c, n = math.cos(-self.theta), math.sin(-self.theta)
        tx = -s * (c * self.tx - n * self.ty)
        ty = -s * (n * self.tx + c * self.ty)
        return Similarity2D(s, -self.theta, tx, ty)

    def describe(self) -> str:
        """One line: the scale, the rotation (deg) and the translation (m)."""
        return (
            f"scale {self.scale:.4f}, rotation {math.degrees(self.theta):.2f} deg, "
            f"translation ({self.tx:.3f}, {self.ty:.3f}) m"
        )


@dataclass(frozen=True)
class Registration:
    """A fitted log -> map transform and how well it fits.

    Attributes
    ----------
    transform : Similarity2D
        The similarity transform (log frame -> map frame).
    inlier_fraction : float
        Fraction of the endpoints within ``inlier_distance`` of a map wall.
    rms : float
        RMS distance (log m) of the inlier endpoints to the nearest wall.
    inlier_distance : float
        The inlier distance used (log m).
    n_points : int
        Endpoints used.
    map_resolution : float
        The map's resolution in log metres per cell (its nominal resolution divided by
        ``scale``): what the map's cells measure if the log's metres are right.
    runner_up_fraction : float, default=0.0
        Inlier fraction of the best refined candidate that is a different pose (over 5 deg
        or 1 m from the fit): near ``inlier_fraction`` = ambiguous.
    scale_interval : tuple[float, float], default=(1.0, 1.0)
        The scales whose best rigid fit has an inlier fraction within 0.01 of the best (how
        well the scale is fixed).
    """

    transform: Similarity2D
    inlier_fraction: float
    rms: float
    inlier_distance: float
    n_points: int
    map_resolution: float
    runner_up_fraction: float = 0.0
    scale_interval: tuple[float, float] = (1.0, 1.0)

    def describe(self) -> str:
        """One line: the transform, the inliers and their RMS, the map cell, the scale
        interval and the next distinct candidate's inlier fraction.
        """
        return (
            f"{self.transform.describe()}; {100 * self.inlier_fraction:.1f} % of "
            f"{self.n_points} endpoints within {self.inlier_distance:g} m of a wall, "
            f"RMS {self.rms:.3f} m; map cell {self.map_resolution:.5f} m; scale within 1 % of "
            f"the best fit {self.scale_interval[0]:.3f}..{self.scale_interval[1]:.3f}; next "
            f"distinct candidate {100 * self.runner_up_fraction:.1f} %"
        )


def scan_endpoints(
    scans: ScanSet,
    *,
    max_range: float = 20.0,
    max_points: int = 40_000,
    seed: int = 0,
) -> NDArray[np.float64]:
    """World endpoints ``(K, 2)`` (m) of the valid readings of scans with poses.

    Readings that are not finite, ``<= range_min``, ``>= range_max`` of the sensor (no return)
    or beyond ``max_range`` (long readings carry the most angular error) are left out; at most
    ``max_points`` endpoints are kept, an evenly random subset (``seed``).

    Parameters
    ----------
    scans : ScanSet
        The scans, with poses.
    max_range : float, default=20.0
        Readings beyond this (m) are left out.
    max_points : int, default=40_000
        At most this many endpoints are kept.
    seed : int, default=0
        Seed of the random subset.

    Returns
    -------
    ndarray of float64
        ``(K, 2)`` world endpoints (m).

    Raises
    ------
    MappingError
        The scans have no poses, or no valid reading.
    """
    if scans.poses is None or not scans.has_poses:
        raise MappingError(
            f"{scans.info.source or 'the input'}: the scans have no poses; registration "
            "needs scans with poses (a corrected CARMEN log, ROBOTLASER1 + VERTEX2, a bag "
            "with odometry)"
        )
    r = np.asarray(scans.ranges, dtype=np.float64)
    # too short (<= range_min) or too long to trust: left out like no-return readings
    r = np.where((r > max(scans.range_min, 0.0)) & (r <= max_range), r, np.nan)
    pts = viz.scan_endpoints(r, scans.layout.angles, scans.poses, range_max=scans.range_max,
                             max_points=max_points, seed=seed)  # fmt: skip
    if not len(pts):
        raise MappingError(
            f"{scans.info.source or 'the input'}: no valid reading within {max_range} m to register"
        )
    return pts


def wall_cells(occ: OccupancyMap) -> NDArray[np.bool_]:
    """``(H, W)`` occupied cells with a free 8-neighbour: the cells a beam can end in.

    Parameters
    ----------
    occ : OccupancyMap
        The map.

    Returns
    -------
    ndarray of bool
        ``(H, W)`` wall mask.

    Raises
    ------
    MappingError
        The map has no occupied cell next to a free one.
    """
    from scipy import ndimage

    near_free = ndimage.binary_dilation(occ.free, structure=np.ones((3, 3), dtype=bool))
    walls = occ.occupied & near_free
    if not walls.any():
        raise MappingError(
            f"{occ.source or 'the map'}: no occupied cell next to a free one; expected a map "
            "with walls around free space"
        )
    return walls


def register_points(
    points: ArrayLike,
    occ: OccupancyMap,
    *,
    scale_range: tuple[float, float] = (0.85, 1.2),
    scale_step: float = 0.03,
    rotation_step_deg: float = 2.0,
    coarse_resolution: float = 0.5,
    inlier_distance: float = 0.2,
    n_candidates: int = 8,
    min_inlier_fraction: float = 0.35,
    scale_sweep: float = 0.08,
    coarse_points: int = 6000,
) -> Registration:
    """Register world points (log m) onto the walls of ``occ`` (method in the module docstring).

    Parameters
    ----------
    points : array-like
        ``(K, 2)`` scan endpoints in the log frame (m), e.g. :func:`scan_endpoints`.
    occ : OccupancyMap
        The map; its resolution is taken as nominal (the fitted scale corrects it).
    scale_range : tuple[float, float], default=(0.85, 1.2)
        Searched scales (map m per log m), ``lo <= hi``, both > 0.
    scale_step : float, default=0.03
        Relative step of the coarse scale search.
    rotation_step_deg : float, default=2.0
        Step of the coarse rotation search (deg, full circle).
    coarse_resolution : float, default=0.5
        Cell of the coarse search (map m).
    inlier_distance : float, default=0.2
        Endpoints closer to a wall than this (log m) are inliers.
    n_candidates : int, default=8
        Coarse poses refined.
    min_inlier_fraction : float, default=0.35
        Fits with fewer inliers are refused.
    scale_sweep : float, default=0.08
        Relative half-width of the scale sweep around the refined fit.
    coarse_points : int, default=6000
        Endpoints (an even subset) used by the coarse search.

    Returns
    -------
    Registration
        The fit and how well it fits.

    Raises
    ------
    MappingError
        Bad arguments, or the best fit's inlier fraction is below ``min_inlier_fraction``
        (the message gives the measured fit and the threshold).
    """
    from scipy import ndimage

    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    lo, hi = scale_range
    if not (0 < lo <= hi and math.isfinite(hi)):
        raise MappingError(f"scale_range {scale_range}: expected 0 < lo <= hi")
    if p.shape[0] < 10:
        raise MappingError(f"{p.shape[0]} endpoints to register; expected at least 10")
    walls = wall_cells(occ)
    tree = _NearestWall(walls, occ)
    centre = p.mean(axis=0)
    pc = p - centre

    # coarse: blurred wall image at the coarse cell, FFT cross-correlation per (scale, rotation)
    f = max(1, round(coarse_resolution / occ.resolution))
    cres = occ.resolution * f
    h, w = walls.shape
    hc, wc_ = -(-h // f), -(-w // f)
    pad = np.zeros((hc * f, wc_ * f), dtype=bool)
    pad[:h, :w] = walls
    coarse = np.asarray(pad.reshape(hc, f, wc_, f).any(axis=(1, 3)), dtype=bool)
    dist = np.asarray(ndimage.distance_transform_edt(~coarse)) * cres
    score_img = np.exp(-0.5 * (dist / max(cres, 0.15)) ** 2)
    scales = np.exp(np.arange(math.log(lo), math.log(hi) + 1e-9, math.log1p(scale_step)))
    thetas = np.deg2rad(np.arange(0.0, 360.0, rotation_step_deg))
    extent = float(np.abs(pc).max()) * hi
    margin = math.ceil(extent / cres) + 2
    sh, sw = hc + 2 * margin, wc_ + 2 * margin
    fh, fw = _fft_size(sh), _fft_size(sw)
    big = np.zeros((fh, fw))
    big[margin : margin + hc, margin : margin + wc_] = score_img
    spec = np.fft.rfft2(big)
    ox, oy = occ.origin[0] - margin * cres, occ.origin[1] - margin * cres
    cands: list[tuple[float, float, float, float, float]] = []
    sub = pc[:: max(1, pc.shape[0] // coarse_points)]
    for s in scales:
        for th in thetas:
            m = s * _rot(th)
            q = sub @ m.T
            # points rasterised relative to the grid's cell (0, 0): shift = centre's cell
            cq = np.floor(q / cres).astype(np.int64)
            cmin = cq.min(axis=0)
            cq -= cmin
            if cq[:, 0].max() >= fw or cq[:, 1].max() >= fh:
                continue
            img = np.zeros((fh, fw))
            np.add.at(img, (cq[:, 1], cq[:, 0]), 1.0)
            corr = np.fft.irfft2(spec * np.conj(np.fft.rfft2(img)), s=(fh, fw))
            k = int(np.argmax(corr))
            dy, dx = divmod(k, fw)
            val = float(corr[dy, dx]) / sub.shape[0]
            # translation: cell (dx, dy) of the big grid holds the point cell cmin
            tx = ox + (dx - cmin[0]) * cres
            ty = oy + (dy - cmin[1]) * cres
            cands.append((val, float(s), float(th), tx, ty))
    if not cands:
        raise MappingError("the log's endpoints do not fit in the map at any searched scale")
    cands.sort(key=lambda c: -c[0])
    # distinct candidates: skip ones within 5 deg / 1 m of a better one
    chosen: list[tuple[float, float, float, float, float]] = []
    for c in cands:
        if all(
            abs(_wrap(c[2] - o[2])) > math.radians(5) or math.hypot(c[3] - o[3], c[4] - o[4]) > 1
            for o in chosen
        ):
            chosen.append(c)
        if len(chosen) >= n_candidates:
            break

    fits: list[tuple[float, Similarity2D]] = []
    for _, s, th, tx, ty in chosen:
        # the coarse translation is of the centred points
        fit = _icp(pc, tree, s, th, np.array([tx, ty]), inlier_distance)
        fits.append((_inlier_fraction(pc, tree, fit, inlier_distance), fit))
    fits.sort(key=lambda f: -f[0])
    fit = fits[0][1]
    runner_up = max(
        (
            fr
            for fr, other in fits[1:]
            if abs(_wrap(other.theta - fit.theta)) > math.radians(5)
            or math.hypot(other.tx - fit.tx, other.ty - fit.ty) > 1.0
        ),
        default=0.0,
    )
    # the scale is the least well fixed parameter (a redrawn plan is not a survey): sweep it
    # around the fit, refitting rotation and translation at each scale, and keep the best
    sweep = fit.scale * (1.0 + np.arange(-scale_sweep, scale_sweep + 1e-9, 0.01))
    sub = pc[:: max(1, pc.shape[0] // 10_000)]
    profile: list[tuple[float, Similarity2D]] = []
    for s in sweep:
        rigid = _icp(sub, tree, float(s), fit.theta, np.array([fit.tx, fit.ty]),
                     inlier_distance, fixed_scale=True)  # fmt: skip
        profile.append((_inlier_fraction(sub, tree, rigid, inlier_distance), rigid))
    k_best = int(np.argmax([fr for fr, _ in profile]))
    top = profile[k_best][0]
    near = [float(g.scale) for fr, g in profile if fr >= top - 0.01]
    if top > _inlier_fraction(sub, tree, fit, inlier_distance):
        f0 = profile[k_best][1]
        fit = _icp(pc, tree, f0.scale, f0.theta, np.array([f0.tx, f0.ty]),
                   inlier_distance, fixed_scale=True)  # fmt: skip
    # undo the centring: q = M (p - c) + t = M p + (t - M c)
    t_full = np.array([fit.tx, fit.ty]) - fit.matrix @ centre
    transform = Similarity2D(fit.scale, float(_wrap(fit.theta)), float(t_full[0]), float(t_full[1]))
    d, _ = tree.query(transform.apply(p))
    d_log = d / transform.scale
    inl = d_log <= inlier_distance
    rms = float(np.sqrt(np.mean(d_log[inl] ** 2))) if inl.any() else math.inf
    reg = Registration(
        transform=transform,
        inlier_fraction=float(inl.mean()),
        rms=rms,
        inlier_distance=inlier_distance,
        n_points=int(p.shape[0]),
        map_resolution=occ.resolution / transform.scale,
        runner_up_fraction=float(runner_up),
        scale_interval=(min(near), max(near)),
    )
    if reg.inlier_fraction < min_inlier_fraction:
        raise MappingError(
            f"registration onto {occ.source or 'the map'} is poor: {reg.describe()}; expected "
            f"at least {100 * min_inlier_fraction:.0f} % of the endpoints within "
            f"{inlier_distance:g} m of a wall (is this the map of the log's building, and is "
            f"the map's scale within scale_range {scale_range}?)"
        )
    return reg


def register_scans(scans: ScanSet, occ: OccupancyMap, **options: float) -> Registration:
    """Register a log (scans with poses) onto ``occ``: :func:`scan_endpoints` then
    :func:`register_points`.

    Parameters
    ----------
    scans : ScanSet
        The log's scans, with poses.
    occ : OccupancyMap
        The map.
    **options : float
        Keyword arguments of :func:`register_points`.

    Returns
    -------
    Registration
        The fit (see :func:`register_points`, which also says what it raises).
    """
    return register_points(scan_endpoints(scans), occ, **options)  # type: ignore[arg-type]


class _NearestWall:
    """The nearest wall cell of any point, from a distance transform with indices: one
    lookup per point (a k-d tree query per ICP step was 95 % of the time)."""

    def __init__(self, walls: NDArray[np.bool_], occ: OccupancyMap) -> None:
        from scipy import ndimage

        self.occ = occ
        _, (ir, ic) = ndimage.distance_transform_edt(~walls, return_indices=True)
        w = walls.shape[1]
        self.w = w
        # flat index of each cell's nearest wall cell (int32 halves the memory of big maps)
        self.index = (ir * w + ic).astype(np.int32)

    def centres(self, idx: NDArray[np.int64]) -> NDArray[np.float64]:
        """World centres ``(K, 2)`` of wall cells given by flat index."""
        r, c = np.divmod(idx.astype(np.int64), self.w)
        return self.occ.centres(r, c)

    def query(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """(distance (map m), flat index) of each point's nearest wall cell; points outside
        the map get an infinite distance."""
        rows, cols, inside = self.occ.cells(q)
        idx = self.index[rows, cols].astype(np.int64)
        d = np.linalg.norm(self.centres(idx) - q, axis=1)
        d[~inside] = np.inf
        return d, idx


def _icp(
    pc: NDArray[np.float64],
    tree: _NearestWall,
    s: float,
    th: float,
    t: NDArray[np.float64],
    inlier_distance: float,
    *,
    fixed_scale: bool = False,
) -> Similarity2D:
    """Trimmed ICP with a similarity step (rigid at scale ``s`` with ``fixed_scale``), from
    ``(s, th, t)``; the inlier gate shrinks from 5x to 1x ``inlier_distance``."""
    m = s * _rot(th)
    for it in range(60):
        gate = inlier_distance * max(1.0, 5.0 * (1 - it / 30))
        q = pc @ m.T + t
        d, idx = tree.query(q)
        sel = d <= gate * np.sqrt(np.linalg.det(m))
        if sel.sum() < 10:
            break
        m_new, t_new = _umeyama(pc[sel], tree.centres(idx[sel]), scale=s if fixed_scale else None)
        done = np.abs(m_new - m).max() < 1e-7 and np.abs(t_new - t).max() < 1e-6
        m, t = m_new, t_new
        if done and it > 30:
            break
    scale = float(math.sqrt(abs(np.linalg.det(m))))
    theta = float(math.atan2(m[1, 0], m[0, 0]))
    return Similarity2D(scale, theta, float(t[0]), float(t[1]))


def _inlier_fraction(
    pc: NDArray[np.float64], tree: _NearestWall, fit: Similarity2D, inlier_distance: float
) -> float:
    d, _ = tree.query(fit.apply(pc))
    return float(np.mean(d / fit.scale <= inlier_distance))


def _umeyama(
    src: NDArray[np.float64], dst: NDArray[np.float64], *, scale: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares similarity ``dst ~ M src + t`` (Umeyama 1991), no reflection; with
    ``scale`` given only rotation and translation are fitted."""
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - ms, dst - md
    cov = b.T @ a / len(src)
    u, sv, vt = np.linalg.svd(cov)
    dmat = np.eye(2)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        dmat[1, 1] = -1
    r = u @ dmat @ vt
    if scale is None:
        var = (a**2).sum() / len(src)
        scale = float(np.trace(np.diag(sv) @ dmat) / var)
    m = scale * r
    return m, md - m @ ms


def _rot(th: float) -> NDArray[np.float64]:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _fft_size(n: int) -> int:
    """The smallest 2^a 3^b 5^c >= n (fast FFT sizes)."""
    from scipy import fft

    return int(fft.next_fast_len(n, real=True))
