"""Worlds from real occupancy maps with label grids.

The simulator reads no files: a caller reads the map and its labels (``placelab.io.maps``:
``read_occupancy_map``, ``read_label_map``, ``label_map_from_polygons``) and passes the
records. Anything with the attributes of :class:`OccupancyGridLike` / :class:`LabelGridLike`
works, e.g. io's ``OccupancyMap`` / ``LabelMap`` or the :class:`OccupancyGrid` /
:class:`LabelGrid` records here, made from arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from placelab.sim.errors import SimError
from placelab.sim.world import GridWorld, Place, make_navgrid, world_to_cells


class OccupancyGridLike(Protocol):
    """An occupancy grid: ``occupied`` and ``free`` ``(H, W)`` bool, row 0 at the bottom
    (neither = unknown), ``resolution`` (m/cell), ``origin`` world ``(x, y, yaw)`` of the
    lower-left corner, ``source`` (where it came from, for messages and ``meta``)."""

    @property
    def occupied(self) -> NDArray[np.bool_]: ...
    @property
    def free(self) -> NDArray[np.bool_]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> tuple[float, float, float]: ...
    @property
    def source(self) -> str: ...


class LabelGridLike(Protocol):
    """Labels on an occupancy grid: ``codes`` ``(H, W)`` int into ``class_names`` (-1 = none),
    with the grid's ``resolution``, ``origin`` and a ``source``."""

    @property
    def codes(self) -> NDArray[np.int64]: ...
    @property
    def class_names(self) -> tuple[str, ...]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> tuple[float, float, float]: ...
    @property
    def source(self) -> str: ...


@dataclass(frozen=True)
class OccupancyGrid:
    """An occupancy grid from arrays (see :class:`OccupancyGridLike`); ``free`` defaults to
    every cell that is not occupied (no unknown cells).

    Parameters
    ----------
    occupied : NDArray[np.bool_]
        ``(H, W)`` bool, row 0 at the bottom.
    resolution : float
        Cell side (m).
    origin : tuple[float, float, float], default=(0.0, 0.0, 0.0)
        World ``(x, y, yaw)`` of the lower-left corner of cell (0, 0) (m, m, rad).
    free : NDArray[np.bool_] or None, default=None
        ``(H, W)`` bool; cells neither occupied nor free are unknown.
    source : str, default='array'
        What the grid came from, for messages and ``meta``.
    """

    occupied: NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    free: NDArray[np.bool_] | None = None
    source: str = "array"

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied, dtype=bool)
        if occ.ndim != 2:
            raise SimError(f"occupancy grid: expected a 2-D array, got shape {occ.shape}")
        free = ~occ if self.free is None else np.asarray(self.free, dtype=bool)
        if free.shape != occ.shape:
            raise SimError(f"occupancy grid: free {free.shape} and occupied {occ.shape} differ")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise SimError(f"occupancy grid: resolution must be > 0 m, got {self.resolution!r}")
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "free", free & ~occ)
        object.__setattr__(self, "origin", _origin3(self.origin))


@dataclass(frozen=True)
class LabelGrid:
    """Labels from arrays (see :class:`LabelGridLike`).

    Parameters
    ----------
    codes : NDArray[np.int64]
        ``(H, W)`` codes into ``class_names`` (-1 = no label), row 0 at the bottom.
    class_names : tuple[str, ...]
        The classes, in code order.
    resolution : float
        Cell side (m).
    origin : tuple[float, float, float], default=(0.0, 0.0, 0.0)
        World ``(x, y, yaw)`` of the lower-left corner of cell (0, 0) (m, m, rad).
    source : str, default='array'
        What the labels came from, for messages and ``meta``.
    """

    codes: NDArray[np.int64]
    class_names: tuple[str, ...]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = "array"

    def __post_init__(self) -> None:
        codes = np.asarray(self.codes, dtype=np.int64)
        if codes.ndim != 2:
            raise SimError(f"label grid: expected a 2-D array, got shape {codes.shape}")
        names = tuple(str(c) for c in self.class_names)
        if codes.size and (codes.min() < -1 or codes.max() >= len(names)):
            raise SimError(
                f"label grid: codes must lie in -1..{len(names) - 1} (one per class name), got "
                f"{int(codes.min())}..{int(codes.max())}"
            )
        object.__setattr__(self, "codes", codes)
        object.__setattr__(self, "class_names", names)
        object.__setattr__(self, "origin", _origin3(self.origin))


def _origin3(origin: ArrayLike) -> tuple[float, float, float]:
    o = [float(v) for v in np.asarray(origin, dtype=np.float64).ravel()]
    if len(o) == 2:
        o.append(0.0)
    if len(o) != 3:
        raise SimError(f"origin: expected (x, y) or (x, y, yaw), got {origin!r}")
    return (o[0], o[1], o[2])

NAV_RES = 0.1  #: planning grid resolution (m); coarser maps are planned at their own
MIN_ROOM_M2 = 1.0  #: labelled components smaller than this are not visited
AREA_M2 = 40.0  #: labelled components larger than this are open areas (visited repeatedly)
AREA_PER_VISIT = 150.0  #: m^2 of open area per visit at scale 1


def _boundary_segments(occ: NDArray[np.bool_], res: float, x0: float, y0: float) -> NDArray:
    """Edges between occupied and free cells, merged into runs, as ``(K, 4)`` segments (m)."""
    segs: list[tuple[float, float, float, float]] = []
    h, w = occ.shape
    pad = np.pad(occ, 1, constant_values=True)  # outside the map counts as occupied
    # horizontal edges: between row r-1 and r
    diff_h = pad[1:, 1:-1] != pad[:-1, 1:-1]  # (h+1, w)
    for r in np.flatnonzero(diff_h.any(axis=1)):
        row = diff_h[r].astype(np.int8)
        d = np.diff(np.concatenate([[0], row, [0]]))
        for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True):
            segs.append((x0 + a * res, y0 + r * res, x0 + b * res, y0 + r * res))
    diff_v = pad[1:-1, 1:] != pad[1:-1, :-1]  # (h, w+1)
    for c in np.flatnonzero(diff_v.any(axis=0)):
        col = diff_v[:, c].astype(np.int8)
        d = np.diff(np.concatenate([[0], col, [0]]))
        for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True):
            segs.append((x0 + c * res, y0 + a * res, x0 + c * res, y0 + b * res))
    del h, w
    return np.asarray(segs, dtype=np.float64).reshape(-1, 4)


#: Occupied pieces smaller than this (m^2, 8-connected cells) count as specks in
#: :func:`map_specks`: chair and table legs, furniture edges, walls broken where a beam grazed
#: them.
SPECK_M2 = 0.5

#: Specks per 100 m^2 of free floor from which :func:`map_is_furnished` takes a map as built
#: from a real robot's laser scans. The real laser maps here have 72-359 (ipa's SLAM maps of
#: FR52 and FR101, the maps ``placelab mapbuild`` builds from the intel, intel-lab, fr101,
#: csail, mit-cscail and aces logs); the ipa plans redrawn by hand 0-2.3, and the ipa plans
#: mapped in simulation (unknown outside; their variants with drawn furniture and trash bins
#: too, which this rule therefore calls bare) 1.0-18.3. The Freiburg 079 maps were left out
#: (that building is an independent test).
FURNISHED_SPECKS = 40.0


def map_specks(occ: OccupancyGridLike) -> float:
    """Specks of ``occ`` per 100 m^2 of its free cells: 8-connected pieces of occupied cells
    smaller than :data:`SPECK_M2`.

    Parameters
    ----------
    occ : OccupancyGridLike
        The occupancy grid.

    Returns
    -------
    float
        Pieces per 100 m^2 of free floor (0 for a grid without free cells).
    """
    occupied = np.asarray(occ.occupied, dtype=bool)
    free_m2 = float(np.asarray(occ.free, dtype=bool).sum()) * occ.resolution**2
    if free_m2 <= 0.0:
        return 0.0
    lab, n = ndimage.label(occupied, structure=np.ones((3, 3)))
    area = np.bincount(lab.ravel(), minlength=n + 1)[1:] * occ.resolution**2
    return float((area < SPECK_M2).sum()) / free_m2 * 100.0


def map_is_furnished(occ: OccupancyGridLike) -> bool:
    """Whether ``occ`` looks built from a real robot's laser scans, so that its occupied cells
    already hold the furniture the laser saw: at least :data:`FURNISHED_SPECKS` specks (small
    occupied pieces, :func:`map_specks`) per 100 m^2 of free floor. A plan drawn or cleaned by
    hand, or mapped in simulation from such a plan, has few, whether or not it has unknown
    cells.

    Parameters
    ----------
    occ : OccupancyGridLike
        The occupancy grid.

    Returns
    -------
    bool
        True for a map that is speckled.
    """
    return map_specks(occ) >= FURNISHED_SPECKS


def grid_world(
    occ: OccupancyGridLike, labels: LabelGridLike, *, unknown_is_occupied: bool = True
) -> GridWorld:
    """A :class:`GridWorld` from an occupancy map and its label map.

    Unknown cells block beams and the robot (``unknown_is_occupied``), as they lie outside the
    mapped building in practice. Places: each connected component of one label is a place;
    components larger than ``AREA_M2`` (corridors, halls) are open areas.

    Parameters
    ----------
    occ : OccupancyGridLike
        The occupancy grid (io's ``OccupancyMap`` or :class:`OccupancyGrid`).
    labels : LabelGridLike
        Per-cell classes on the same grid (io's ``LabelMap`` or :class:`LabelGrid`).
    unknown_is_occupied : bool, default=True
        Unknown cells block beams and the robot.

    Returns
    -------
    GridWorld
        The world, with its places and planning grid.
    """
    occupied = np.asarray(occ.occupied, dtype=bool)
    codes = np.asarray(labels.codes, dtype=np.int64)
    if codes.shape != occupied.shape:
        raise SimError(f"label map {codes.shape} and occupancy map {occupied.shape} differ in size")
    if not np.isclose(labels.resolution, occ.resolution) or not np.allclose(
        labels.origin[:2], occ.origin[:2]
    ):
        raise SimError(
            f"label map ({labels.resolution:g} m/cell, origin {tuple(labels.origin[:2])}) and "
            f"occupancy map ({occ.resolution:g} m/cell, origin {tuple(occ.origin[:2])}) are "
            f"not on the same grid"
        )
    unknown = ~(occupied | np.asarray(occ.free, dtype=bool))
    blocked = occupied | (unknown if unknown_is_occupied else np.zeros_like(occupied))
    res = occ.resolution
    f = max(round(NAV_RES / res), 1)
    h, w = blocked.shape
    hh, ww = -(-h // f), -(-w // f)
    padded = np.ones((hh * f, ww * f), dtype=bool)
    padded[:h, :w] = blocked
    nav_blocked = np.asarray(padded.reshape(hh, f, ww, f).any(axis=(1, 3)), dtype=bool)
    nav = make_navgrid(~nav_blocked, (occ.origin[0], occ.origin[1]), res * f)
    if not nav.free.any():
        raise SimError(f"map {occ.source!r}: no free cell at {res * f:.3g} m resolution")
    # labels on the planning grid: the label of each coarse cell's centre fine cell
    row, col, inside = world_to_cells(
        nav.centre_of(np.argwhere(np.ones((hh, ww), dtype=bool))), occ.origin, res, codes.shape
    )
    centre = np.where(inside, codes[row, col], -1)
    nav_labels = centre.reshape(hh, ww)
    places: list[Place] = []
    cell_m2 = (res * f) ** 2
    for code, cname in enumerate(labels.class_names):
        comp, n = ndimage.label((nav_labels == code) & nav.free)
        for k in range(1, n + 1):
            cells = np.argwhere(comp == k)
            area_m2 = len(cells) * cell_m2
            if area_m2 < MIN_ROOM_M2:
                continue
            big = area_m2 > AREA_M2
            places.append(
                Place(
                    f"{cname}-{k}",
                    cname,
                    cells.astype(np.int64),
                    area_m2 / AREA_PER_VISIT if big else 1.0,
                    area=big,
                )
            )
    if not places:
        raise SimError(f"map {occ.source!r}: no labelled free area to drive to")
    world = GridWorld(
        occupied=np.ascontiguousarray(blocked),
        labels=codes,
        class_names=labels.class_names,
        resolution=res,
        origin=(occ.origin[0], occ.origin[1]),
        nav=nav,
        places=places,
        meta={"map": occ.source, "label_image": labels.source, "resolution": res},
    )
    world.walls = _boundary_segments(blocked, res, occ.origin[0], occ.origin[1])
    world.meta["walls"] = world.walls.tolist()
    return world
