"""Worlds from real occupancy maps with label images (see :mod:`placelab.io.maps`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from placelab.io.maps import LabelMap, OccupancyMap
from placelab.sim.errors import SimError
from placelab.sim.world import GridWorld, Place, make_navgrid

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


def grid_world(
    occ: OccupancyMap, labels: LabelMap, *, unknown_is_occupied: bool = True
) -> GridWorld:
    """A :class:`GridWorld` from an occupancy map and its label map.

    Unknown cells block beams and the robot (``unknown_is_occupied``), as they lie outside the
    mapped building in practice. Places: each connected component of one label is a place;
    components larger than ``AREA_M2`` (corridors, halls) are open areas.
    """
    if labels.shape != occ.shape:
        raise SimError(f"label map {labels.shape} and occupancy map {occ.shape} differ in size")
    blocked = occ.occupied | (occ.unknown if unknown_is_occupied else np.zeros_like(occ.occupied))
    res = occ.resolution
    f = max(round(NAV_RES / res), 1)
    h, w = blocked.shape
    hh, ww = -(-h // f), -(-w // f)
    padded = np.ones((hh * f, ww * f), dtype=bool)
    padded[:h, :w] = blocked
    nav_blocked = padded.reshape(hh, f, ww, f).any(axis=(1, 3))
    nav = make_navgrid(~nav_blocked, (occ.origin[0], occ.origin[1]), res * f)
    if not nav.free.any():
        raise SimError(f"map {occ.source!r}: no free cell at {res * f:.3g} m resolution")
    # labels on the planning grid: the label of each coarse cell's centre fine cell
    centre = labels.lookup_codes(nav.centre_of(np.argwhere(np.ones((hh, ww), dtype=bool))))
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
        labels=labels.codes,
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
