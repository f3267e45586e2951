"""Worlds the robot drives in: static geometry for ray casting, labelled regions, and the
free-space grid the trajectory planner uses.

Two kinds share one interface (:class:`World`):

* :class:`PolygonWorld` (procedural buildings): walls and furniture as exact segments and
  circles, place regions as shapely polygons (later regions in the list win, so doorways,
  listed last, override the room or corridor they overlap);
* :class:`GridWorld` (real occupancy maps): an occupancy grid and a label grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from placelab.scan import UNLABELED, world_to_cells
from placelab.sim.errors import SimError
from placelab.sim.raycast import SegmentIndex, build_index, cast_grid, cast_world


@dataclass
class Place:
    """A place the planner can send the robot to: a region of one class.

    Parameters
    ----------
    name : str
        Id, e.g. ``"room-3"``.
    label : str
        Class name.
    cells : NDArray[np.int64]
        ``(K, 2)`` integer ``(row, col)`` planning-grid cells inside the place.
    weight : float, default=1.0
        For an ``area`` place, how many times a run visits it at scale 1.
    area : bool, default=False
        A large open area (corridor, hall) visited ``weight`` times with one waypoint
        each, rather than a room entered once with a few waypoints.
    waypoints : float or None, default=None
        Mean waypoints per visit (None: the drive config's, for rooms; 1 for areas).
    """

    name: str
    label: str
    cells: NDArray[np.int64]
    weight: float = 1.0
    area: bool = False
    waypoints: float | None = None


@dataclass
class NavGrid:
    """Free-space grid for planning: row 0 at ``origin[1]``, column 0 at ``origin[0]``.

    ``clearance`` is the distance (m) from each cell centre to the nearest obstacle cell.
    """

    free: NDArray[np.bool_]
    clearance: NDArray[np.float64]
    origin: tuple[float, float]
    resolution: float

    def cell_of(self, xy: ArrayLike) -> NDArray[np.int64]:
        """``(M, 2)`` (row, col) of world points ``(M, 2)``, clipped to the grid."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        col = np.floor((p[:, 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((p[:, 1] - self.origin[1]) / self.resolution).astype(np.int64)
        h, w = self.free.shape
        return np.column_stack([np.clip(row, 0, h - 1), np.clip(col, 0, w - 1)])

    def centre_of(self, cells: ArrayLike) -> NDArray[np.float64]:
        """World ``(M, 2)`` centres of ``(M, 2)`` (row, col) cells."""
        c = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        return np.column_stack(
            [
                self.origin[0] + (c[:, 1] + 0.5) * self.resolution,
                self.origin[1] + (c[:, 0] + 0.5) * self.resolution,
            ]
        )

    def clearance_at(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Clearance (m) of the cell containing each point ``(M, 2)``; 0 outside the grid."""
        row, col, inside = world_to_cells(xy, self.origin, self.resolution, self.free.shape)
        return np.where(inside, self.clearance[row, col], 0.0)


def make_navgrid(free: NDArray[np.bool_], origin: tuple[float, float], res: float) -> NavGrid:
    """A :class:`NavGrid` with the Euclidean distance transform of ``free`` as clearance."""
    clearance = ndimage.distance_transform_edt(free) * res
    return NavGrid(free, clearance, origin, res)


class World:
    """Interface of the worlds: casting, labelling, planning grid and places."""

    class_names: tuple[str, ...]
    nav: NavGrid
    places: list[Place]
    walls: NDArray[np.float64]
    meta: dict[str, Any]

    def cast(
        self,
        poses: ArrayLike,
        angles: ArrayLike,
        *,
        max_range: float,
        dynamic: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        raise NotImplementedError

    def label_codes(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Class code (into :attr:`class_names`) of the region containing each point ``(M, 2)``;
        :data:`~placelab.scan.UNLABELED` outside every region."""
        raise NotImplementedError

    def is_free(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """True where a point ``(M, 2)`` lies in free space (not in a wall or furniture)."""
        raise NotImplementedError


@dataclass
class Region:
    """A labelled area of a polygon world."""

    name: str
    label: str
    polygon: shapely.Polygon


@dataclass
class PolygonWorld(World):
    """A procedural building: exact geometry for casting, polygons for labels.

    Parameters
    ----------
    segments : NDArray[np.float64]
        ``(K, 4)`` wall and furniture segments (m).
    circles : NDArray[np.float64]
        ``(C, 3)`` round obstacles ``cx, cy, r`` (table legs, bins, pillars).
    free_space : Any
        The navigable area (building interior minus solid furniture).
    regions : list[Region]
        Labelled regions; a point takes the label of the *last* region containing it.
    class_names : tuple[str, ...]
        Classes in code order.
    nav : NavGrid
        Planning grid.
    places : list[Place]
        Where routes go.
    meta : dict[str, Any], default={}
        JSON-shaped description of the building (``building``, ``style``, ``walls``: segments
        for plots, ...); it seeds the ``meta`` of the scans simulated in it.
    index : SegmentIndex or None, default=None
        Spatial index of ``segments`` for ray casting (None: built when first needed).
    """

    segments: NDArray[np.float64]
    circles: NDArray[np.float64]
    free_space: Any
    regions: list[Region]
    class_names: tuple[str, ...]
    nav: NavGrid
    places: list[Place]
    meta: dict[str, Any] = field(default_factory=dict)
    index: SegmentIndex | None = None

    def __post_init__(self) -> None:
        if self.index is None:
            self.index = build_index(self.segments, self.circles, cell=0.5)
        shapely.prepare(self.free_space)
        for r in self.regions:
            shapely.prepare(r.polygon)

    @property
    def walls(self) -> NDArray[np.float64]:  # type: ignore[override]
        return self.segments

    def cast(self, poses, angles, *, max_range, dynamic=None):
        assert self.index is not None
        return cast_world(self.index, poses, angles, max_range=max_range, dynamic=dynamic)

    def label_codes(self, xy: ArrayLike) -> NDArray[np.int64]:
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        codes = np.full(len(p), UNLABELED, dtype=np.int64)
        lut = {c: k for k, c in enumerate(self.class_names)}
        for r in self.regions:
            inside = shapely.contains_xy(r.polygon, p[:, 0], p[:, 1])
            codes[inside] = lut[r.label]
        return codes

    def is_free(self, xy: ArrayLike) -> NDArray[np.bool_]:
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        inside = shapely.contains_xy(self.free_space, p[:, 0], p[:, 1])
        if len(self.circles):
            d = np.hypot(
                p[:, None, 0] - self.circles[None, :, 0], p[:, None, 1] - self.circles[None, :, 1]
            )
            inside &= ~(d <= self.circles[None, :, 2]).any(axis=1)
        return inside


@dataclass
class GridWorld(World):
    """A world from an occupancy map with a label grid of the same shape.

    Parameters
    ----------
    occupied : NDArray[np.bool_]
        ``(H, W)`` bool, row 0 at the bottom (``origin[1]``).
    labels : NDArray[np.int64]
        ``(H, W)`` int codes into ``class_names`` (-1 = no label).
    class_names : tuple[str, ...]
        Classes in code order.
    resolution : float
        Cell side (m).
    origin : tuple[float, float]
        World ``(x, y)`` of the lower-left corner of cell (0, 0) (m).
    nav : NavGrid
        Planning grid.
    places : list[Place]
        Where routes go.
    meta : dict[str, Any], default={}
        JSON-shaped description of the world; it seeds the ``meta`` of the scans simulated in
        it.
    walls : NDArray[np.float64], default=empty
        ``(K, 4)`` wall segments ``x0, y0, x1, y1`` (m) for plots.
    """

    occupied: NDArray[np.bool_]
    labels: NDArray[np.int64]
    class_names: tuple[str, ...]
    resolution: float
    origin: tuple[float, float]
    nav: NavGrid
    places: list[Place]
    meta: dict[str, Any] = field(default_factory=dict)
    walls: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))

    def cast(self, poses, angles, *, max_range, dynamic=None):
        r = cast_grid(
            self.occupied, self.resolution, self.origin, poses, angles, max_range=max_range
        )
        if dynamic is not None and np.asarray(dynamic).shape[1]:
            # people on a grid map: cast them exactly and keep the nearer hit
            dyn = np.asarray(dynamic, dtype=np.float64)
            p = np.asarray(poses, dtype=np.float64)
            idx = build_index(np.zeros((0, 4)), None, allow_empty=True)
            r = np.minimum(r, cast_world(idx, p, angles, max_range=max_range, dynamic=dyn))
        return r

    def _cells(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray]:
        return world_to_cells(xy, self.origin, self.resolution, self.occupied.shape)

    def label_codes(self, xy: ArrayLike) -> NDArray[np.int64]:
        row, col, inside = self._cells(xy)
        return np.where(inside, self.labels[row, col], UNLABELED)

    def is_free(self, xy: ArrayLike) -> NDArray[np.bool_]:
        row, col, inside = self._cells(xy)
        return inside & ~self.occupied[row, col]


def rasterise_free(
    free_space: Any,
    circles: NDArray[np.float64],
    bounds: tuple[float, float, float, float],
    res: float,
) -> tuple[NDArray[np.bool_], tuple[float, float]]:
    """Boolean grid: True for cells that lie wholly (up to rounding) inside ``free_space`` and
    outside every circle ``(C, 3)``; ``bounds`` ``(x0, y0, x1, y1)`` (m), ``res`` (m)."""
    x0, y0, x1, y1 = bounds
    x0 -= res
    y0 -= res
    w = int(np.ceil((x1 + res - x0) / res))
    h = int(np.ceil((y1 + res - y0) / res))
    xs = x0 + (np.arange(w) + 0.5) * res
    ys = y0 + (np.arange(h) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys)
    # shrink the free space by half a cell diagonal first, so that thin obstacles (door
    # leaves, partitions) block every cell they touch instead of slipping between centres
    inner = free_space.buffer(-res * 0.71, join_style="mitre")
    shapely.prepare(inner)
    free = shapely.contains_xy(inner, gx.ravel(), gy.ravel()).reshape(h, w)
    for cx, cy, r in circles:
        c0 = max(int((cx - r - x0) / res) - 1, 0)
        c1 = min(int((cx + r - x0) / res) + 2, w)
        r0 = max(int((cy - r - y0) / res) - 1, 0)
        r1 = min(int((cy + r - y0) / res) + 2, h)
        sub = (gx[r0:r1, c0:c1] - cx) ** 2 + (gy[r0:r1, c0:c1] - cy) ** 2 <= (r + 0.5 * res) ** 2
        free[r0:r1, c0:c1] &= ~sub
    if not free.any():
        raise SimError("world: no free space (the building interior is empty)")
    return free, (x0, y0)
