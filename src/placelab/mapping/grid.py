"""Semantic maps: the class beliefs of a classified run accumulated onto a grid.

Every scan votes with its posterior (K,) for the cells it stands for: the cells within
``radius`` of the robot's pose (``mode="trajectory"``), and optionally the free cells its
beams cross up to ``view_range`` (``mode="view"``), since a robot in a room sees the room. A
cell's belief is the weighted mean of the posteriors of the scans that voted for it, so it stays
a probability distribution and one confident scan cannot overrule many; cells along the
trajectory weigh ``1``, seen cells ``view_weight`` (default 0.25), so that where the robot was
counts more than what it saw from afar. Each scan votes once per cell.

Grids follow :mod:`placelab.io.maps`: row 0 at the bottom (``y = origin_y``), ``resolution``
metres per cell.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.mapping.errors import MappingError
from placelab.scan import BeamLayout, world_to_cells

MapMode = Literal["trajectory", "view"]


@dataclass(frozen=True)
class SemanticMap:
    """Per-cell class beliefs.

    Attributes
    ----------
    class_names : tuple[str, ...]
        The K classes.
    belief : ndarray of float32, shape (K, H, W)
        The mean posterior of the scans that voted for each cell (all zero where none did).
    weight : ndarray of float32, shape (H, W)
        The summed vote weight of each cell (0 = no information).
    resolution : float
        Cell side (m).
    origin : tuple[float, float]
        World (x, y) of the lower-left corner of cell (0, 0) (m).
    """

    class_names: tuple[str, ...]
    belief: NDArray[np.float32]
    weight: NDArray[np.float32]
    resolution: float
    origin: tuple[float, float]

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) cells."""
        return (int(self.weight.shape[0]), int(self.weight.shape[1]))

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) in metres, for ``imshow(..., origin="lower")``."""
        h, w = self.shape
        x0, y0 = self.origin
        return (x0, x0 + w * self.resolution, y0, y0 + h * self.resolution)

    def labels(self, *, min_weight: float = 1e-9) -> NDArray[np.int64]:
        """(H, W) most probable class code of every cell; -1 where fewer than ``min_weight``
        votes fell."""
        codes = np.argmax(self.belief, axis=0).astype(np.int64)
        return np.where(self.weight >= min_weight, codes, -1)

    def lookup(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Class codes (M,) at world points (M, 2) (m); -1 outside the map or where no scan
        voted."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        rows, cols, inside = world_to_cells(p, self.origin, self.resolution, self.shape)
        lab = self.labels()
        return np.where(inside, lab[rows, cols], -1)


def _check(
    poses: ArrayLike, proba: ArrayLike, class_names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    p = np.asarray(poses, dtype=np.float64)
    q = np.asarray(proba, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise MappingError(f"poses: expected (M, 3) x, y, theta, got shape {p.shape}")
    if q.shape != (p.shape[0], len(class_names)):
        raise MappingError(
            f"posteriors: expected shape ({p.shape[0]}, {len(class_names)}) for {p.shape[0]} "
            f"poses and classes {list(class_names)}, got {q.shape}"
        )
    if not np.isfinite(q).all() or (q < 0).any():
        raise MappingError("posteriors must be finite and >= 0")
    if not np.isfinite(p).all(axis=1).any():
        raise MappingError("no scan has a pose; a semantic map needs poses (x, y, theta)")
    return p, q


def build_semantic_map(
    poses: ArrayLike,
    proba: ArrayLike,
    class_names: Sequence[str],
    *,
    resolution: float = 0.1,
    radius: float = 0.5,
    mode: MapMode = "trajectory",
    ranges: ArrayLike | None = None,
    layout: BeamLayout | None = None,
    range_max: float = float("inf"),
    view_range: float = 4.0,
    view_weight: float = 0.25,
    margin: float = 1.0,
) -> SemanticMap:
    """Accumulate the posteriors of a classified run onto a grid.

    Parameters
    ----------
    poses : array-like, shape (M, 3)
        Robot poses x, y, theta (m, m, rad); scans with a NaN pose are left out (they cannot
        be placed).
    proba : array-like, shape (M, K)
        Posteriors, columns in ``class_names`` order.
    class_names : sequence of str
        The K classes.
    resolution : float, default=0.1
        Cell side (m).
    radius : float, default=0.5
        Cells within this distance (m) of a pose get the scan's vote.
    mode : {"trajectory", "view"}, default="trajectory"
        ``"trajectory"`` (only around the poses) or ``"view"`` (also the cells the beams
        cross, which needs ``ranges`` and ``layout``).
    ranges : array-like of shape (M, N) or None, default=None
        Ranges (m) for ``mode="view"``; readings that are not finite or ``>= range_max``
        count as ``view_range`` (the beam saw free space that far).
    layout : BeamLayout or None, default=None
        Beam layout of ``ranges``.
    range_max : float, default=inf
        The sensor's maximum range (m): readings at or beyond it are no return.
    view_range : float, default=4.0
        Seen cells farther than this (m) from the pose are not voted for.
    view_weight : float, default=0.25
        Weight of a seen cell's vote (a trajectory cell weighs 1).
    margin : float, default=1.0
        Free border around what was voted for (m).

    Returns
    -------
    SemanticMap
        The per-cell beliefs.

    Raises
    ------
    MappingError
        Shapes that do not match, posteriors not finite or negative, no scan with a pose, a
        bad ``resolution``, ``radius`` or ``mode``, or ``mode="view"`` without ``ranges``
        and ``layout``.
    """
    p, q = _check(poses, proba, class_names)
    if not resolution > 0 or not radius >= 0:
        raise MappingError(
            f"resolution and radius: expected resolution > 0 and radius >= 0 (m), got "
            f"{resolution} and {radius}"
        )
    if mode not in ("trajectory", "view"):
        raise MappingError(f"mode: expected 'trajectory' or 'view', got {mode!r}")
    ok = np.isfinite(p).all(axis=1)
    p, q = p[ok], q[ok]
    r: NDArray[np.float64] | None = None
    if mode == "view":
        if ranges is None or layout is None:
            raise MappingError("mode 'view' needs the scans' ranges and beam layout")
        r = np.asarray(ranges, dtype=np.float64)
        if r.shape[0] != ok.shape[0] or r.shape[1] != layout.n_beams:
            raise MappingError(
                f"ranges: expected shape ({ok.shape[0]}, {layout.n_beams}), got {r.shape}"
            )
        r = view_ranges(r[ok], range_max, view_range)
    reach = max(radius, view_range if mode == "view" else 0.0) + margin
    x0 = float(np.min(p[:, 0]) - reach)
    y0 = float(np.min(p[:, 1]) - reach)
    w = int(np.ceil((np.max(p[:, 0]) + reach - x0) / resolution))
    h = int(np.ceil((np.max(p[:, 1]) + reach - y0) / resolution))
    k = len(class_names)
    acc = np.zeros((k, h * w), dtype=np.float64)
    wsum = np.zeros(h * w, dtype=np.float64)
    dr, dc = disc_offsets(radius, resolution)
    rows, cols, _ = world_to_cells(p[:, :2], (x0, y0), resolution, (h, w))
    for i in range(p.shape[0]):
        flat, weights = scan_votes(
            int(rows[i]), int(cols[i]), dr, dc, (h, w),
            None if r is None or layout is None else (p[i], r[i], layout.angles, (x0, y0),
                                                      resolution),
            view_weight,
        )  # fmt: skip
        np.add.at(wsum, flat, weights)
        acc[:, flat] += q[i][:, None] * weights[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        belief = np.where(wsum > 0, acc / np.where(wsum > 0, wsum, 1.0), 0.0)
    return SemanticMap(
        class_names=tuple(str(c) for c in class_names),
        belief=belief.reshape(k, h, w).astype(np.float32),
        weight=wsum.reshape(h, w).astype(np.float32),
        resolution=float(resolution),
        origin=(x0, y0),
    )


def view_ranges(
    ranges: NDArray[np.float64], range_max: float, view_range: float
) -> NDArray[np.float64]:
    """Ranges (m) as far as the beams saw free space: a reading that is not finite or
    ``>= range_max`` counts as ``view_range``, and none reaches further."""
    r = np.where(np.isfinite(ranges) & (ranges > 0) & (ranges < range_max), ranges, view_range)
    return np.minimum(r, view_range)


def disc_offsets(radius: float, resolution: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(row, column) offsets (D,) of the cells within ``radius`` (m) of a cell's centre."""
    n = int(np.ceil(radius / resolution))
    dr, dc = np.mgrid[-n : n + 1, -n : n + 1]
    disc = (dr * resolution) ** 2 + (dc * resolution) ** 2 <= radius**2 + 1e-12
    return dr[disc].astype(np.int64), dc[disc].astype(np.int64)


def scan_votes(
    row: int,
    col: int,
    dr: NDArray[np.int64],
    dc: NDArray[np.int64],
    shape: tuple[int, int],
    view: tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], tuple[float, float], float
    ]
    | None,
    view_weight: float,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The cells one scan votes for (flat indices into ``shape``) and their weights: the disc
    ``dr, dc`` around the pose's cell ``(row, col)`` (weight 1) and, given ``view`` (pose,
    capped ranges, beam angles, grid origin, resolution), the free cells its beams cross
    (``view_weight``), each cell once."""
    h, w = shape
    rr, cc = row + dr, col + dc
    keep = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    flat = rr[keep] * w + cc[keep]
    weights = np.ones(flat.shape[0])
    if view is not None:
        pose, r, angles, origin, res = view
        seen = _seen_cells(pose, r, angles, origin, res, shape)
        seen = np.setdiff1d(seen, flat, assume_unique=False)
        flat = np.concatenate([flat, seen])
        weights = np.concatenate([weights, np.full(seen.shape[0], view_weight)])
    return flat, weights


def _seen_cells(
    pose: NDArray[np.float64],
    r: NDArray[np.float64],
    angles: NDArray[np.float64],
    origin: tuple[float, float],
    res: float,
    shape: tuple[int, int],
) -> NDArray[np.int64]:
    """Unique flat indices of the free cells the beams of one scan cross before their hit
    (sampled every half cell along each beam)."""
    step = 0.5 * res
    n_steps = int(np.ceil(float(np.max(r)) / step)) + 1
    t = np.arange(n_steps) * step
    a = pose[2] + angles
    free = t[None, :] < r[:, None]  # (N, S): the free space before the hit, not the wall
    beam, sample = np.nonzero(free)
    x = pose[0] + t[sample] * np.cos(a[beam])
    y = pose[1] + t[sample] * np.sin(a[beam])
    xy = np.column_stack([x, y])
    rows, cols, inside = world_to_cells(xy, origin, res, shape)
    return np.unique(rows[inside] * shape[1] + cols[inside])
