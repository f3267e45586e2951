"""The trail: a full-circle view assembled from the last metres of scans.

A front laser sees half of the place around the robot. The other half is what it saw over
the last metres of its drive: a robot that has just come through a door saw the door's wall
and the corridor behind it, one that drives down a corridor saw its walls run on behind it.
The trail is a virtual 360 deg scan in the current scan's frame: the end points of the
current scan and of the scans of the same run up to :data:`TRAIL_M` metres of driving back
(at most :data:`TRAIL_SCANS` rows back), moved into the current frame with the poses, binned by
bearing into :data:`TRAIL_BINS` one-degree bins, each bin the nearest end point in it (a
bin without one is a beam without a return). Its 50 B & P features at the fixed 5 m cap
(:data:`~placelab.features.config.HORIZON_CAP`) are the trail block of
``FeatureConfig(trail=True)``.

Why it should transfer from simulation to real logs: it uses the same end points as the
50 features of the scans it is made of, placed by the robot's own poses over a few metres,
where odometry drifts by centimetres; no map is read. Without poses (a log with none, a
pose that is not finite) the trail of a scan is that scan alone, so it degrades to the
scan's own features on a full circle, never to an error.

The online path (:class:`TrailBuffer`) keeps the end points of the last scans and gives
each new scan the same virtual scan as the batch path (tested equal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from placelab.features.errors import FeatureError
from placelab.scan import BeamLayout

#: Metres of driving back over which the trail collects scans (the current scan's included).
TRAIL_M = 1.5
#: Rows looked back at most (the current one included): a robot that turns on the spot or
#: stands still would otherwise collect its scans without end.
TRAIL_SCANS = 40
#: Metres of driving between the scans a trail takes when a model is applied: 0, every scan
#: (the densest trail the log has; the training rows draw sparser ones too).
TRAIL_GAP = 0.0
#: Gaps (m) the training rows' trails are drawn from, one per scan
#: (:func:`~placelab.features.training_features`): real logs keep a scan every 0.15-1 m (the
#: simulator every 0.15 m), so a model sees trails of every density it may be applied to;
#: applying it takes every scan (:data:`TRAIL_GAP`).
TRAIL_TRAIN_GAPS: tuple[float, ...] = (0.0, 0.5, 1.0)
#: Bearing bins of the virtual scan (one degree each, from -180 deg).
TRAIL_BINS = 360
#: End points farther than this (m) from the scan that saw them are left out (far readings
#: carry the most pose error into the current frame; the block is capped at 5 m anyway).
TRAIL_REACH = 30.0

#: The virtual scan's beam layout: :data:`TRAIL_BINS` bins from -pi, a full circle.
TRAIL_LAYOUT = BeamLayout(
    angle_min=-math.pi, angle_increment=2.0 * math.pi / TRAIL_BINS, n_beams=TRAIL_BINS
)


@njit(cache=True)
def _trail_row(  # type: ignore[no-untyped-def]
    r, cosb, sinb, rmin, rmax, poses, start, d_max, k_max, gap, i, out
):  # pragma: no cover
    """``out`` (bins): the nearest end point per bearing bin of rows i, i-1, ... of one run
    (stored order) back to ``d_max`` metres or ``k_max`` rows, a row only when it lies at
    least ``gap`` metres of driving before the last one taken, stopping after a row flagged
    in ``start`` (no known pose link to the row before)."""
    n = r.shape[1]
    nb = out.shape[0]
    scale = nb / (2.0 * math.pi)
    for b in range(nb):
        out[b] = np.inf
    ci = math.cos(poses[i, 2])
    si = math.sin(poses[i, 2])
    j = i
    dist = 0.0  # metres driven from row j to row i
    taken = 0.0  # the same for the last row taken
    while True:
        if j == i or dist - taken >= gap:
            taken = dist
            cd = math.cos(poses[j, 2] - poses[i, 2])
            sd = math.sin(poses[j, 2] - poses[i, 2])
            dx = poses[j, 0] - poses[i, 0]
            dy = poses[j, 1] - poses[i, 1]
            ox = ci * dx + si * dy  # R(-theta_i) (t_j - t_i)
            oy = -si * dx + ci * dy
            for k in range(n):
                v = r[j, k]
                if not ((v > rmin) & (v < rmax)):  # NaN fails too
                    continue
                x = ox + v * (cosb[k] * cd - sinb[k] * sd)
                y = oy + v * (sinb[k] * cd + cosb[k] * sd)
                b = int((math.atan2(y, x) + math.pi) * scale)
                if b >= nb:  # atan2 = pi exactly
                    b = nb - 1
                elif b < 0:
                    b = 0
                d = math.sqrt(x * x + y * y)
                if d < out[b]:
                    out[b] = d
        if start[j] or j == 0 or i - j + 1 >= k_max:
            break
        dist += math.sqrt(
            (poses[j, 0] - poses[j - 1, 0]) ** 2 + (poses[j, 1] - poses[j - 1, 1]) ** 2
        )
        if dist > d_max:
            break
        j -= 1


@njit(cache=True)
def _trail_kernel(  # type: ignore[no-untyped-def]
    r, cosb, sinb, rmin, rmax, poses, start, d_max, k_max, gap, out
):  # pragma: no cover
    """:func:`_trail_row` for every row of one run."""
    for i in range(r.shape[0]):
        _trail_row(r, cosb, sinb, rmin, rmax, poses, start, d_max, k_max, gap, i, out[i])


def _metres(what: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise FeatureError(f"{what}: got {value!r}, expected a number of metres >= 0") from None
    if not (math.isfinite(v) and v >= 0.0):
        raise FeatureError(f"{what}: got {v!r} m, expected a finite value >= 0")
    return v


def _check_trail_args(d_max: float, k_max: int, gap: float) -> tuple[float, int, float]:
    d = _metres("trail d_max", d_max)
    g = _metres("trail gap", gap)
    if isinstance(k_max, bool) or not isinstance(k_max, int | np.integer) or k_max < 1:
        raise FeatureError(f"trail k_max: got {k_max!r}, expected an int >= 1")
    return d, int(k_max), g


def trail_scans(
    ranges: ArrayLike,
    layout: BeamLayout,
    range_min: float,
    range_max: float,
    poses: ArrayLike | None,
    runs: ArrayLike | None = None,
    *,
    d_max: float = TRAIL_M,
    k_max: int = TRAIL_SCANS,
    gap: float = TRAIL_GAP,
) -> NDArray[np.float64]:
    """The virtual full-circle scan of every row (module docstring).

    Parameters
    ----------
    ranges : array_like
        ``(M, N)`` ranges (m), ``N = layout.n_beams``, rows of each run in driving order.
    layout : BeamLayout
        Their beam layout.
    range_min, range_max : float
        The sensor's valid range limits (m); readings outside, NaN and inf are no end point.
    poses : array_like or None
        ``(M, 3)`` ``x, y`` (m) and ``theta`` (rad) of every scan; None: no poses, each
        trail is its scan alone. A row whose pose is not finite starts a new trail.
    runs : array_like or None, default=None
        ``(M,)`` the run of each row (None: one run); a trail never crosses runs.
    d_max : float, default=TRAIL_M
        Metres of driving back (>= 0; 0 keeps the scan alone unless it did not move).
    k_max : int, default=TRAIL_SCANS
        Rows looked back at most (>= 1).
    gap : float, default=TRAIL_GAP
        Metres of driving between the scans a trail takes (>= 0; 0 takes every one).

    Returns
    -------
    ndarray
        ``(M, TRAIL_BINS)`` ranges (m) in :data:`TRAIL_LAYOUT`, inf where a bin has no end
        point.
    """
    d, k, g = _check_trail_args(d_max, k_max, gap)
    r = np.ascontiguousarray(ranges, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != layout.n_beams:
        raise FeatureError(
            f"ranges: expected shape (M, {layout.n_beams}) for the layout, got {r.shape}"
        )
    m = r.shape[0]
    if poses is None:
        p = np.zeros((m, 3))
        start = np.ones(m, dtype=np.bool_)
    else:
        p = np.ascontiguousarray(poses, dtype=np.float64)
        if p.shape != (m, 3):
            raise FeatureError(f"poses: expected shape ({m}, 3) like the ranges, got {p.shape}")
        # a row with an unknown pose is its own trail, and the row after it has no link back
        bad = np.asarray(~np.isfinite(p).all(axis=1), dtype=np.bool_)
        start = bad | np.concatenate([[False], bad[:-1]])
        p = np.where(bad[:, None], 0.0, p)
    codes = np.zeros(m, dtype=np.int64) if runs is None else _codes(runs, m)
    cosb, sinb = _beam_cos_sin(layout)
    out = np.empty((m, TRAIL_BINS))
    reach = min(float(range_max), TRAIL_REACH)
    for c in np.unique(codes):
        rows = np.flatnonzero(codes == c)
        part = np.empty((rows.size, TRAIL_BINS))
        st = start[rows].copy()
        st[0] = True
        _trail_kernel(
            np.ascontiguousarray(r[rows]), cosb, sinb, float(range_min), reach,
            np.ascontiguousarray(p[rows]), st, d, k, g, part,
        )  # fmt: skip
        out[rows] = part
    return out


def _beam_cos_sin(layout: BeamLayout) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    angles = layout.angle_min + np.arange(layout.n_beams) * layout.angle_increment
    return np.cos(angles), np.sin(angles)


def _codes(runs: ArrayLike, m: int) -> NDArray[np.int64]:
    arr = np.asarray(runs)
    if arr.shape != (m,):
        raise FeatureError(f"runs: expected shape ({m},) like the ranges, got {arr.shape}")
    _, codes = np.unique(arr, return_inverse=True)
    return codes.astype(np.int64)


class TrailBuffer:
    """The online trail: feed scans one at a time, get each one's virtual scan.

    Gives the rows of :func:`trail_scans` for the same scans, poses and limits (one run).

    Parameters
    ----------
    layout : BeamLayout
        The beam layout of the scans.
    range_min, range_max : float
        The sensor's valid range limits (m).
    d_max : float, default=TRAIL_M
        Metres of driving back.
    k_max : int, default=TRAIL_SCANS
        Rows looked back at most.
    gap : float, default=TRAIL_GAP
        Metres of driving between the scans a trail takes.
    """

    def __init__(
        self,
        layout: BeamLayout,
        range_min: float,
        range_max: float,
        *,
        d_max: float = TRAIL_M,
        k_max: int = TRAIL_SCANS,
        gap: float = TRAIL_GAP,
    ) -> None:
        self.layout = layout
        self.range_min = float(range_min)
        self.range_max = float(range_max)
        self.d_max, self.k_max, self.gap = _check_trail_args(d_max, k_max, gap)
        self._cosb, self._sinb = _beam_cos_sin(layout)
        self._reach = min(self.range_max, TRAIL_REACH)
        # the last k_max scans as rows lo..t-1 of a buffer twice that long: a push writes row
        # t, and a full buffer moves its last rows to the front (amortised: no copy per scan)
        self._ranges = np.empty((2 * self.k_max, layout.n_beams))
        self._poses = np.empty((2 * self.k_max, 3))
        self._start = np.zeros(2 * self.k_max, dtype=np.bool_)  # a view's row 0 stops anyway
        self._t = 0
        self._n = 0
        self._after_unknown = False

    def reset(self) -> None:
        """Forget every scan (a new run)."""
        self._t = 0
        self._n = 0

    def push(self, ranges: ArrayLike, pose: ArrayLike | None) -> NDArray[np.float64]:
        """Add one scan ``(N,)`` with its pose ``(3,)`` (``x, y`` m, ``theta`` rad; None or
        not finite: unknown, the trail restarts here) and return its virtual scan
        ``(TRAIL_BINS,)`` (m, inf where a bin has no end point)."""
        r = np.asarray(ranges, dtype=np.float64)
        if r.shape != (self.layout.n_beams,):
            raise FeatureError(
                f"ranges: expected shape ({self.layout.n_beams},) for the layout, got {r.shape}"
            )
        p = None if pose is None else np.asarray(pose, dtype=np.float64)
        if p is not None and p.shape != (3,):
            raise FeatureError(f"pose: expected (x, y, theta), got shape {p.shape}")
        unknown = p is None or not bool(np.isfinite(p).all())
        if unknown or self._after_unknown:  # no link back: the trail restarts at this scan
            self.reset()
        self._after_unknown = unknown  # ... and the next scan has no link to this one
        if unknown:
            p = np.zeros(3)
        if self._t == self._ranges.shape[0]:  # full: keep the last k_max - 1 rows
            keep = self.k_max - 1
            self._ranges[:keep] = self._ranges[self._t - keep : self._t]
            self._poses[:keep] = self._poses[self._t - keep : self._t]
            self._t = keep
        self._ranges[self._t] = r
        self._poses[self._t] = p
        self._t += 1
        self._n = min(self._n + 1, self.k_max)
        lo = self._t - self._n
        out = np.empty(TRAIL_BINS)
        _trail_row(
            self._ranges[lo : self._t], self._cosb, self._sinb, self.range_min, self._reach,
            self._poses[lo : self._t], self._start[lo : self._t], self.d_max, self.k_max,
            self.gap, self._n - 1, out,
        )  # fmt: skip
        return out
