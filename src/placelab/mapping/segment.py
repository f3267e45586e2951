"""Segmenting an occupancy map into rooms, corridors and doorways without labels.

The method (every parameter in metres; ``docs/segmentation.md`` explains each choice):

1. **Clearance.** ``clearance[p]`` = distance (m) from a free cell to the nearest cell that is
   not free (occupied or unknown both bound the free space).
2. **Cores and basins.** The free space is *eroded* to the cells of clearance above
   ``door_width_max / 2``; its connected pieces of at least ``core_min_area`` are the cores
   (one per room or open area: a door narrower than ``door_width_max`` separates them). A
   watershed on the clearance grows each core over the free space, so two basins meet along
   the bottleneck between them (the line of least clearance).
3. **Doorways.** Where two basins meet, the passage is a **doorway** when its width (2 x the
   largest clearance on the meeting line) is at least ``door_width_min`` and the meeting line
   lies within ``door_depth_max`` of the cores (a longer narrow passage is a narrow corridor;
   its cells farther than ``door_depth_max`` from every core form regions of their own). The
   doorway label goes on a band ``door_band`` thick across the passage, centred on the meeting
   line (the ipa labelled maps mark doors as a short band of door width).
4. **Regions.** The free space without the doorway bands falls into connected regions. A region
   is a **corridor** when it is long and narrow: with its mean width ``W = 4 * mean
   clearance`` (a strip of width b has mean clearance b/4), its elongation ``A / W**2``
   (length over width, for a strip) is at least ``corridor_elongation``; else it is a
   **room**. Regions smaller than ``min_region_area`` take the label of the region
   around them.
5. **Rooms off corridors.** Inside a corridor region, places wider than ``room_width_ratio``
   x its width are rooms that open onto it without a door, grown to their mouth; a place the
   corridor meets along more than ``room_opening_ratio`` x its own width (a junction, a
   hall's wide end), or one bounded almost only by walls, with no furniture in it (less than
   ``furnished_share`` of its border on obstacles under ``furniture_extent`` across, free of
   the walls: circulation space), stays corridor.

The result is a :class:`Segmentation`: per-cell class codes and region ids on the map's grid,
the doorways found, and the parameters; :meth:`Segmentation.label_image` gives the ipa value
convention (77 room, 115 corridor, 179 doorway, 0 none) as an image (row 0 at the top).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from PIL import Image
from scipy import ndimage

from placelab.io import LabelMap, OccupancyMap
from placelab.mapping.errors import MappingError
from placelab.viz import class_colours, use_agg

#: Class names of a segmentation, in code order (code -1 = no label).
SEGMENT_CLASSES: tuple[str, ...] = ("room", "corridor", "doorway")
#: ipa_room_segmentation's label-image values of the classes (0 = none/obstacle/unknown).
IPA_VALUES: dict[str, int] = {"room": 77, "corridor": 115, "doorway": 179}

_ROOM, _CORRIDOR, _DOOR = 0, 1, 2
_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = ndimage.generate_binary_structure(2, 2)


@dataclass(frozen=True)
class SegmentParams:
    """Parameters of :func:`segment_map`, all in metres (m) or square metres (m^2).

    Attributes
    ----------
    door_width_min, door_width_max : float
        A doorway is a passage between regions at most ``door_width_max`` wide (the diameter of
        the opening disk) and at least ``door_width_min`` wide (2 x its largest clearance);
        narrower gaps are mapping noise or gaps between furniture, wider ones open areas.
    door_depth_max : float
        A passage whose farthest cell lies more than this from the nearer region is a narrow
        corridor, not a door.
    door_band : float
        Thickness of the doorway band across the passage.
    corridor_elongation : float
        Smallest elongation (area / mean width^2, i.e. length / width) of a corridor region.
    min_region_area : float
        Regions smaller than this (m^2) join the region around them.
    core_min_area : float
        Smallest area (m^2) of a piece of the eroded free space that seeds a region (smaller
        pieces are wide spots of a passage, not rooms).
    free_width_min : float
        Free space narrower than this is trimmed before segmenting (rays through windows in
        a map built from scans, slivers); its cells get no label.
    clutter_area : float
        Obstacles smaller than this (m^2: furniture legs, bins, noise specks) count as free
        space when clearances are measured; their cells get no label.
    room_width_ratio : float
        Within a corridor region, the cells covered by a disk wider than this times the
        corridor's mean width are a room opening onto the corridor (no door between them).
    room_opening_ratio : float
        Such a wide place stays corridor when its border with the corridor is at least this
        times its own width long (a junction, the wide end of a hall): a room meets the
        corridor through one mouth, no longer than the room is wide.
    furniture_extent, furnished_share : float
        An obstacle standing free of the walls and less than ``furniture_extent`` (m) across
        is furniture; such a wide place is a room only when at least ``furnished_share`` of
        its cells next to an obstacle are next to furniture (rooms hold desks and tables; an
        open place with none is circulation space: a crossing, a hall).
    """

    door_width_min: float = 0.6
    door_width_max: float = 1.3
    door_depth_max: float = 1.5
    door_band: float = 0.9
    corridor_elongation: float = 6.5
    min_region_area: float = 0.5
    core_min_area: float = 0.25
    free_width_min: float = 0.3
    clutter_area: float = 1.0
    room_width_ratio: float = 1.5
    room_opening_ratio: float = 1.25
    furniture_extent: float = 4.0
    furnished_share: float = 0.25

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise MappingError(
                    f"SegmentParams.{name}: expected a positive number, got {value!r}"
                )
        if self.door_width_min > self.door_width_max:
            raise MappingError(
                f"SegmentParams: door_width_min {self.door_width_min} m is more than "
                f"door_width_max {self.door_width_max} m"
            )

    def to_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (for JSON/YAML at the file edge)."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Doorway:
    """One doorway found: where it is and how wide.

    Attributes
    ----------
    centre : tuple of float
        World ``(x, y)`` (m) of the cell of largest clearance on the line where the regions on
        either side meet (the middle of the door gap).
    width : float
        2 x the clearance there (m): the door's width.
    cells : int
        Cells of its band.
    """

    centre: tuple[float, float]
    width: float
    cells: int


@dataclass(frozen=True)
class RegionInfo:
    """One region (room or corridor) of a segmentation.

    Attributes
    ----------
    region : int
        Its id in :attr:`Segmentation.regions` (1-based).
    label : str
        ``"room"`` or ``"corridor"``.
    area : float
        m^2.
    width : float
        Mean width ``4 * mean clearance`` (m), over its cells in places at least
        ``door_width_max`` wide where it has any.
    elongation : float
        ``area / width**2`` over those cells (what the room/corridor decision reads).
    """

    region: int
    label: str
    area: float
    width: float
    elongation: float


@dataclass(frozen=True)
class Segmentation:
    """A map segmented into rooms, corridors and doorways.

    Attributes
    ----------
    codes : ndarray of int64, shape (H, W)
        Class code per cell into :attr:`class_names` (-1 = not free); row 0 at the bottom, as
        the grids of :mod:`placelab.io`.
    regions : ndarray of int64, shape (H, W)
        Region id per cell: 1..R for rooms and corridors (:attr:`region_info`), R+1.. for the
        doorway bands (one id each, in :attr:`doorways` order), 0 = not free.
    class_names : tuple of str
        :data:`SEGMENT_CLASSES`.
    resolution : float
        Cell side (m).
    origin : tuple of float
        World ``(x, y, yaw)`` of the lower-left corner of cell (0, 0).
    doorways : tuple of Doorway
        The doorways found (their bands' region ids R+1.. in this order).
    region_info : tuple of RegionInfo
        The rooms and corridors, region ids 1..R in order.
    params : SegmentParams
        The parameters it was segmented with.
    source : str, default=""
        The map file segmented.
    """

    codes: NDArray[np.int64]
    regions: NDArray[np.int64]
    class_names: tuple[str, ...]
    resolution: float
    origin: tuple[float, float, float]
    doorways: tuple[Doorway, ...]
    region_info: tuple[RegionInfo, ...]
    params: SegmentParams
    source: str = ""

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` cells."""
        return (int(self.codes.shape[0]), int(self.codes.shape[1]))

    def counts(self) -> dict[str, int]:
        """Cells per class."""
        return {c: int((self.codes == k).sum()) for k, c in enumerate(self.class_names)}

    def label_image(self, values: dict[str, int] | None = None) -> NDArray[np.uint8]:
        """The label image, row 0 at the *top* (as written to a PNG).

        Parameters
        ----------
        values : dict[str, int] or None, default=None
            Class -> grey value (None: :data:`IPA_VALUES`, 77 room, 115 corridor, 179
            doorway).

        Returns
        -------
        ndarray of uint8, shape (H, W)
            The grey value of each cell's class; other cells are 0.
        """
        vals = IPA_VALUES if values is None else values
        lut = np.zeros(len(self.class_names) + 1, dtype=np.uint8)
        for k, c in enumerate(self.class_names):
            lut[k] = int(vals[c])
        return np.flipud(lut[self.codes])  # code -1 indexes the trailing 0

    def label_map(self) -> LabelMap:
        """The segmentation as a :class:`placelab.io.LabelMap` (for ``labels_from_map``)."""
        return LabelMap(
            codes=self.codes.copy(),
            class_names=self.class_names,
            resolution=self.resolution,
            origin=self.origin,
            source=self.source,
        )

    def room_segments(self) -> NDArray[np.int64]:
        """Region ids with each doorway band given to its largest neighbouring region.

        ``(H, W)``, 0 = not free: the room segmentation (one id per room or corridor) that the
        room-segmentation literature scores.
        """
        n_reg = len(self.region_info)
        out = self.regions.copy()
        door = out > n_reg
        if door.any():
            base = np.where(door, 0, out)
            _, (ri, ci) = ndimage.distance_transform_edt(base == 0, return_indices=True)
            out[door] = base[ri[door], ci[door]]
        return out


def _edt(mask: NDArray[np.bool_], res: float) -> NDArray[np.float64]:
    return np.asarray(ndimage.distance_transform_edt(mask), dtype=np.float64) * res


def segment_map(occ: OccupancyMap, params: SegmentParams | None = None) -> Segmentation:
    """Segment an occupancy map into rooms, corridors and doorways (no labels needed).

    Parameters
    ----------
    occ : OccupancyMap
        The map (:func:`placelab.io.read_occupancy_map`); its free cells are segmented,
        occupied and unknown cells bound them.
    params : SegmentParams or None, default=None
        The method's parameters (m); None: :class:`SegmentParams()`.

    Returns
    -------
    Segmentation
        The per-cell classes and regions, the doorways and the parameters.

    Raises
    ------
    MappingError
        The map has no free cell, or a cell side too coarse for the door widths.
    """
    p = SegmentParams() if params is None else params
    res = float(occ.resolution)
    free = np.asarray(occ.free, dtype=bool)
    if not free.any():
        raise MappingError(f"map {occ.source!r} has no free cell to segment")
    if p.door_width_min < 2 * res:
        raise MappingError(
            f"map {occ.source!r}: cells of {res:g} m are too coarse for doors of "
            f"{p.door_width_min:g} m (expected a resolution of at most door_width_min / 2)"
        )
    kept, free = _clean(free, res, p)
    if not kept.any():
        raise MappingError(
            f"map {occ.source!r}: no free area wider than free_width_min "
            f"{p.free_width_min:g} m and larger than min_region_area {p.min_region_area:g} m²"
        )
    clear = _edt(free, res)
    door_mask, door_parts, narrow = _doorways(free, clear, res, p)
    # 4. regions of the free space without the doorway bands
    # (narrow passages, farther than door_depth_max from every core, are regions of their own)
    rest = free & ~door_mask
    wide_reg, n_wide = ndimage.label(rest & ~narrow, structure=_FOUR)
    narrow_reg, n_narrow = ndimage.label(rest & narrow, structure=_FOUR)
    reg = np.where(narrow_reg > 0, narrow_reg + n_wide, wide_reg).astype(np.int64)
    n_reg = n_wide + n_narrow
    cell_area = res * res
    if n_reg:
        areas = ndimage.sum_labels(np.ones_like(clear), reg, index=np.arange(1, n_reg + 1))
        small = np.flatnonzero(areas * cell_area < p.min_region_area) + 1
        if len(small) and len(small) < n_reg:
            drop = np.isin(reg, small)
            keep = np.where(drop, 0, reg)
            _, (ri, ci) = ndimage.distance_transform_edt(
                (keep == 0) | door_mask, return_indices=True
            )
            reg = np.where(drop, keep[ri, ci], reg)
            reg, n_reg = _relabel(reg)
    codes = np.full(free.shape, -1, dtype=np.int64)
    info: list[RegionInfo] = []
    if n_reg:
        body = _body(clear, res, p)
        corridor = _region_stats(reg, n_reg, clear, cell_area, body)[2] >= p.corridor_elongation
        # rooms that open onto a corridor through a gap wider than a door: carved out
        reg, n_reg, carved = _rooms_off_corridors(
            reg, n_reg, corridor, clear, res, p, _beside_furniture(free, res, p)
        )
        is_corr = np.zeros(n_reg + 1, dtype=bool)
        is_corr[1 : len(corridor) + 1] = corridor
        is_corr[carved] = False
        areas = _region_stats(reg, n_reg, clear, cell_area)[0]
        _, widths, elongs = _region_stats(reg, n_reg, clear, cell_area, body)
        lut = np.where(is_corr, _CORRIDOR, _ROOM).astype(np.int64)
        lut[0] = -1
        for i in range(n_reg):
            info.append(
                RegionInfo(
                    region=i + 1,
                    label=SEGMENT_CLASSES[lut[i + 1]],
                    area=float(areas[i]),
                    width=float(widths[i]),
                    elongation=float(elongs[i]),
                )
            )
        codes = np.where(reg > 0, lut[reg], -1)
    # the cells of small obstacles and of the trimmed slivers get no label
    codes[~kept] = -1
    regions = np.where(kept, reg, 0).astype(np.int64)
    doors: list[Doorway] = []
    for part, (rr, cc), width in door_parts:
        part = part & kept & (regions == 0)  # bands of two doors may touch: the first keeps a cell
        if not part.any():
            continue
        regions[part] = n_reg + len(doors) + 1
        codes[part] = _DOOR
        xy = occ.centres(np.array([rr]), np.array([cc]))[0]
        doors.append(
            Doorway(centre=(float(xy[0]), float(xy[1])), width=width, cells=int(part.sum()))
        )
    return Segmentation(
        codes=codes,
        regions=regions,
        class_names=SEGMENT_CLASSES,
        resolution=res,
        origin=occ.origin,
        doorways=tuple(doors),
        region_info=tuple(info),
        params=p,
        source=occ.source,
    )


def _body(clear: NDArray[np.float64], res: float, p: SegmentParams) -> NDArray[np.bool_]:
    """The cells of places at least ``door_width_max`` wide (covered by a disk of that
    diameter inside the free space): a region's shape is measured over these, so that thin
    fans of rays and slivers hanging off it in a map built from scans do not make it look
    long and narrow."""
    r = p.door_width_max / 2.0
    centres = clear > r
    return (_edt(~centres, res) <= r) if centres.any() else np.zeros(clear.shape, dtype=bool)


def _region_stats(
    reg: NDArray[np.int64],
    n_reg: int,
    clear: NDArray[np.float64],
    cell_area: float,
    body: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Area (m^2), mean width ``4 * mean clearance`` (m) and elongation ``area / width**2``
    of regions 1..n_reg; with ``body``, measured over a region's body cells where it has
    any (a region narrower than a door everywhere is measured over all its cells)."""
    idx = np.arange(1, n_reg + 1)
    ones = np.ones_like(clear)
    areas = np.asarray(ndimage.sum_labels(ones, reg, index=idx)) * cell_area
    widths = 4.0 * np.asarray(ndimage.mean(clear, reg, index=idx), dtype=np.float64)
    if body is not None:
        b_cells = np.asarray(ndimage.sum_labels(body.astype(np.float64), reg, index=idx))
        b_clear = np.asarray(ndimage.sum_labels(np.where(body, clear, 0.0), reg, index=idx))
        has = b_cells > 0
        areas = np.where(has, b_cells * cell_area, areas)
        widths = np.where(has, 4.0 * b_clear / np.maximum(b_cells, 1.0), widths)
    elongs = areas / np.maximum(widths * widths, cell_area)
    return areas, widths, elongs


def _rooms_off_corridors(
    reg: NDArray[np.int64],
    n_reg: int,
    corridor: NDArray[np.bool_],
    clear: NDArray[np.float64],
    res: float,
    p: SegmentParams,
    near: tuple[NDArray[np.bool_], NDArray[np.bool_]],
) -> tuple[NDArray[np.int64], int, list[int]]:
    """Carve rooms out of corridor regions: the cells of a corridor region covered by a disk
    wider than ``room_width_ratio`` x the corridor's mean width (``4 x`` the mean clearance of
    its cells at least door-wide; disks inside the free space) are a room that opens onto the
    corridor without a door-sized bottleneck. Each such place is grown to its mouth (a
    watershed on the clearance against the corridor's own cells) and stays corridor when the
    corridor meets it along more than ``room_opening_ratio`` x its width (:func:`_opens_onto`)
    or when it has no furniture in it (``near``: the cells next to furniture and those next
    to any obstacle, from :func:`_beside_furniture`).

    Returns the new region ids, their count, and the ids of the carved rooms.
    """
    # a corridor's width is measured where it is at least door-wide: thin fans of rays and
    # slivers that hang off it in a map built from scans would pull a plain mean down
    body = _body(clear, res, p)
    idx = np.arange(1, n_reg + 1)
    body_clear = ndimage.sum_labels(np.where(body, clear, 0.0), reg, index=idx)
    body_cells = ndimage.sum_labels(body.astype(np.float64), reg, index=idx)
    widths = 4.0 * np.asarray(body_clear) / np.maximum(np.asarray(body_cells), 1.0)
    from skimage.segmentation import watershed

    reg = reg.copy()
    carved: list[int] = []
    h, w = reg.shape
    has_furniture = bool(near[0].any())
    travelled = np.concatenate([[False], corridor & (widths > 0)])
    for i in np.flatnonzero(corridor) + 1:
        corr_width = float(widths[i - 1])
        radius = p.room_width_ratio * corr_width / 2.0
        pad = int(np.ceil(radius / res)) + 2
        rows, cols = np.nonzero(reg == i)
        r0, r1 = max(int(rows.min()) - pad, 0), min(int(rows.max()) + pad + 1, h)
        c0, c1 = max(int(cols.min()) - pad, 0), min(int(cols.max()) + pad + 1, w)
        mine = reg[r0:r1, c0:c1] == i
        cl = clear[r0:r1, c0:c1]
        centres = mine & (cl > radius)
        if radius <= 0.0 or not centres.any():
            continue
        wide = mine & (_edt(~centres, res) <= radius)
        pieces, n = ndimage.label(wide, structure=_FOUR)
        p_area = ndimage.sum_labels(np.ones_like(cl), pieces, index=np.arange(1, n + 1))
        big = np.flatnonzero(np.asarray(p_area) * res * res >= p.min_region_area) + 1
        if not len(big):
            continue
        pieces = np.where(np.isin(pieces, big), pieces, 0).astype(np.int64)
        # the rest of the corridor, more than half a corridor's width from every wide place,
        # seeds the corridor; a watershed on the clearance then moves each wide place's border
        # out to the narrowest line between it and the corridor within that reach (the room's
        # mouth, between the corridor's walls) instead of the envelope of the disks, so the
        # room keeps its corners and the corridor its own arms
        seed = mine & (pieces == 0) & (_edt(pieces == 0, res) > corr_width / 2.0)
        if seed.any():
            markers = np.where(seed, n + 1, pieces)
            grown = np.asarray(watershed(-cl, markers=markers, mask=mine), dtype=np.int64)
        else:
            grown = pieces
        rest = mine & (grown == n + 1) if seed.any() else mine & (grown == 0)
        # a wide place meets the corridor also where it touches another corridor region (one
        # with door-wide places: not a sliver behind furniture or a fan of rays)
        other = reg[r0:r1, c0:c1]
        beside = (other > 0) & (other != i) & (other < len(travelled))  # not a carved room
        beside[beside] = travelled[other[beside]]
        rest = rest | beside
        for k in big:
            piece = grown == k
            if not piece.any():
                continue
            if _opens_onto(piece, rest, cl, res, p):
                continue  # a wide part of the corridor itself (a junction, a hall's end)
            # an open place with no furniture in it is circulation space, not a room (in a
            # map that records furniture at all: a drawn plan has none anywhere)
            if has_furniture and _unfurnished(piece, near, (r0, r1, c0, c1), p):
                continue
            n_reg += 1
            reg[r0:r1, c0:c1][piece] = n_reg
            carved.append(n_reg)
    return reg, n_reg, carved


def _beside_furniture(
    space: NDArray[np.bool_], res: float, p: SegmentParams
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The cells of ``space`` next to furniture, and those next to any obstacle (4-neighbours).

    Furniture is an obstacle piece (8-connected, after the clutter of step 0 is counted as
    free) that stands free of the walls and the map's edge and is less than
    ``furniture_extent`` across (the diagonal of its bounding box): desks, tables, cabinets
    that the scans saw from around them. A wall is long or joins the building's outline.
    """
    obstacle = ~space
    lab, n = ndimage.label(obstacle, structure=_EIGHT)
    furniture = np.zeros(n + 1, dtype=bool)
    if n:
        boxes = ndimage.find_objects(lab)
        extent = np.array(
            [np.inf if b is None else np.hypot(b[0].stop - b[0].start, b[1].stop - b[1].start)
             * res for b in boxes]
        )  # fmt: skip
        furniture[1:] = extent < p.furniture_extent
        furniture[np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))] = False
        furniture[0] = False
    near_furniture = space & ndimage.binary_dilation(furniture[lab], structure=_FOUR)
    near_obstacle = space & ndimage.binary_dilation(obstacle, structure=_FOUR)
    return near_furniture, near_obstacle


def _unfurnished(
    piece: NDArray[np.bool_],
    near: tuple[NDArray[np.bool_], NDArray[np.bool_]],
    window: tuple[int, int, int, int],
    p: SegmentParams,
) -> bool:
    """True when less than ``furnished_share`` of the place's cells next to an obstacle are
    next to furniture (``near``: the cells next to furniture and those next to any obstacle,
    on the whole map; ``window``: the rows and columns ``piece`` covers)."""
    r0, r1, c0, c1 = window
    by_furniture = float((piece & near[0][r0:r1, c0:c1]).sum())
    by_obstacle = float((piece & near[1][r0:r1, c0:c1]).sum())
    return by_furniture < p.furnished_share * max(by_obstacle, 1.0)


def _opens_onto(
    piece: NDArray[np.bool_],
    rest: NDArray[np.bool_],
    clear: NDArray[np.float64],
    res: float,
    p: SegmentParams,
) -> bool:
    """True when a wide place of a corridor region is part of the corridor, not a room off
    it: the border where it meets the corridor is longer than ``room_opening_ratio`` times
    its own width (2 x its largest clearance). A room opens onto a corridor through one mouth
    between the corridor's walls, at most as long as the room is wide; a place the corridor
    meets along more than its own width is one the corridor runs into on several sides or
    widens into (a junction, the wide end of a hall)."""
    mouth = piece & ndimage.binary_dilation(rest, structure=_FOUR)
    width = 2.0 * float(clear[piece].max())
    return float(mouth.sum()) * res >= p.room_opening_ratio * width


def _clean(
    free: NDArray[np.bool_], res: float, p: SegmentParams
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The free cells that are segmented and labelled, and the space the shapes are measured
    in (those cells plus the small obstacles among them).

    Free space narrower than ``free_width_min`` (rays through windows and gaps in a map built
    from scans, slivers along walls) is trimmed by an opening with a disk of that diameter;
    free pieces smaller than ``min_region_area`` are dropped; obstacles (occupied or unknown
    pieces not on the map's edge) smaller than ``clutter_area`` count as free space when
    clearances are measured (chair legs, bins, noise specks), though their cells stay
    unlabelled.
    """
    r = p.free_width_min / 2.0
    centres = _edt(free, res) > r
    kept = free & (_edt(~centres, res) <= r) if centres.any() else np.zeros_like(free)
    lab, n = ndimage.label(kept, structure=_FOUR)
    cell = res * res
    if n:
        areas = ndimage.sum_labels(np.ones(lab.shape), lab, index=np.arange(1, n + 1)) * cell
        big = np.zeros(n + 1, dtype=bool)
        big[1:] = areas >= p.min_region_area
        kept = big[lab]
    # obstacle pieces less than free_width_min apart are one obstacle: no robot passes
    # between them, and a wall seen only in dots (glass, rays through it) is a long obstacle,
    # not a heap of specks (the middle cell of a gap of n free cells lies (n + 1) / 2 cells
    # from either side: gaps up to free_width_min - res link)
    obstacle = ~kept
    linked = _edt(~obstacle, res) < p.free_width_min / 2.0
    groups, ng = ndimage.label(linked, structure=_EIGHT)
    space = kept.copy()
    if ng:
        idx = np.arange(1, ng + 1)
        areas = ndimage.sum_labels(obstacle.astype(np.float64), groups, index=idx) * cell
        # the group's extent: the diagonal of its bounding box, over the obstacle cells only
        boxes = ndimage.find_objects(np.where(obstacle, groups, 0), max_label=ng)
        extent = np.array(
            [np.inf if b is None else np.hypot(b[0].stop - b[0].start, b[1].stop - b[1].start)
             * res for b in boxes]
        )  # fmt: skip
        small = np.zeros(ng + 1, dtype=bool)
        small[1:] = (areas < p.clutter_area) & (extent <= np.sqrt(2.0 * p.clutter_area))
        edge = np.unique(np.concatenate([groups[0], groups[-1], groups[:, 0], groups[:, -1]]))
        small[edge] = False
        small[0] = False
        space |= obstacle & small[groups]
    return kept, space


#: A doorway band, the (row, col) of its meeting line's widest cell, and the width there (m).
_Band = tuple[NDArray[np.bool_], tuple[int, int], float]


def _doorways(
    free: NDArray[np.bool_], clear: NDArray[np.float64], res: float, p: SegmentParams
) -> tuple[NDArray[np.bool_], list[_Band], NDArray[np.bool_]]:
    """Doorway bands: where the watershed regions grown from the eroded free space meet at a
    bottleneck of door width (see the module docstring).

    Returns the union of the bands, each band on its own (with the cell of the meeting line of
    largest clearance and the passage width there), and the cells farther than
    ``door_depth_max`` from every core (narrow passages).
    """
    from skimage.segmentation import watershed

    r = p.door_width_max / 2.0
    cores, n_cores = ndimage.label(clear > r, structure=_FOUR)
    if n_cores:
        areas = ndimage.sum_labels(np.ones_like(clear), cores, index=np.arange(1, n_cores + 1))
        keep = np.zeros(n_cores + 1, dtype=bool)
        keep[1:] = areas * res * res >= p.core_min_area
        cores = np.where(keep[cores], cores, 0)
    to_core = _edt(cores == 0, res)
    narrow = free & (to_core > p.door_depth_max)
    door_mask = np.zeros_like(free)
    parts: list[_Band] = []
    if not (cores > 0).any():
        return door_mask, parts, narrow
    basins = np.asarray(watershed(-clear, markers=cores, mask=free & ~narrow), dtype=np.int64)
    # pairs of basins that touch (4-neighbours), and the cells on their common border
    h, w = free.shape
    border: dict[tuple[int, int], list[NDArray[np.int64]]] = {}
    for da, db in (
        ((slice(None), slice(0, w - 1)), (slice(None), slice(1, w))),
        ((slice(0, h - 1), slice(None)), (slice(1, h), slice(None))),
    ):
        a, b = basins[da], basins[db]
        touch = (a > 0) & (b > 0) & (a != b)
        if not touch.any():
            continue
        rows, cols = np.nonzero(touch)
        lo, hi = np.minimum(a[touch], b[touch]), np.maximum(a[touch], b[touch])
        ro = da[0].start or 0
        co = da[1].start or 0
        for key in set(zip(lo.tolist(), hi.tolist(), strict=True)):
            sel = (lo == key[0]) & (hi == key[1])
            border.setdefault(key, []).append(np.column_stack([rows[sel] + ro, cols[sel] + co]))
    half_band = p.door_band / 2.0
    pad = int(np.ceil(half_band / res)) + 2
    for cells in border.values():
        rc = np.unique(np.concatenate(cells), axis=0)
        on_line = clear[rc[:, 0], rc[:, 1]]
        width = 2.0 * float(on_line.max())
        if not (p.door_width_min <= width <= p.door_width_max + 2 * res):
            continue
        if float(to_core[rc[:, 0], rc[:, 1]].mean()) > p.door_depth_max:
            continue
        r0, r1 = max(int(rc[:, 0].min()) - pad, 0), min(int(rc[:, 0].max()) + pad + 1, h)
        c0, c1 = max(int(rc[:, 1].min()) - pad, 0), min(int(rc[:, 1].max()) + pad + 1, w)
        line = np.ones((r1 - r0, c1 - c0), dtype=bool)
        line[rc[:, 0] - r0, rc[:, 1] - c0] = False
        top = rc[int(np.argmax(on_line))]
        # within half a band of the meeting line, and no farther from the door's middle than
        # a corner of a (width x door_band) rectangle: the band does not spill along the walls
        yy, xx = np.mgrid[r0:r1, c0:c1]
        reach = np.hypot(width / 2.0, half_band) + res
        near = (
            (_edt(line, res) <= half_band)
            & free[r0:r1, c0:c1]
            & (np.hypot(yy - top[0], xx - top[1]) * res <= reach)
        )
        full = np.zeros_like(free)
        full[r0:r1, c0:c1] = near
        door_mask |= full
        parts.append((full, (int(top[0]), int(top[1])), width))
    return door_mask, parts, narrow


def _relabel(reg: NDArray[np.int64]) -> tuple[NDArray[np.int64], int]:
    """Region ids made consecutive (1..R), 0 kept."""
    ids = np.unique(reg)
    ids = ids[ids > 0]
    lut = np.zeros(int(reg.max()) + 1, dtype=np.int64)
    lut[ids] = np.arange(1, len(ids) + 1)
    return lut[reg], len(ids)


@dataclass(frozen=True)
class ClassScore:
    """Pixel precision, recall and F-measure (0-1) of one class, with its true cells.

    Attributes
    ----------
    precision : float
        Share of the cells found as the class that the truth labels so (0-1).
    recall : float
        Share of the class's true cells found as it (0-1).
    f_measure : float
        Harmonic mean of precision and recall (0-1).
    support : int
        The class's true cells.
    """

    precision: float
    recall: float
    f_measure: float
    support: int


@dataclass(frozen=True)
class SegmentScore:
    """A segmentation scored against a labelled map of the same grid.

    Attributes
    ----------
    per_class : dict of str to ClassScore
        Pixel scores per class, over the cells the truth labels (its unlabelled cells are left
        out: walls, unknown, stray values).
    room_recall, room_precision : float, default=nan
        Room-segmentation quality (Bormann et al. 2016): the mean over true segments of the
        largest share of it that one found segment covers, and the mean over found segments
        of the largest share of it that one true segment covers (0-1); NaN when no true
        segmentation was given.
    n_true_segments, n_found_segments : int, default=0
        Segments compared (true ones of at least ``min_segment_area``).
    """

    per_class: dict[str, ClassScore]
    room_recall: float = float("nan")
    room_precision: float = float("nan")
    n_true_segments: int = 0
    n_found_segments: int = 0


def pixel_scores(
    found: NDArray[np.int64], truth: NDArray[np.int64], class_names: tuple[str, ...]
) -> dict[str, ClassScore]:
    """Per-class pixel scores of ``found`` codes against ``truth`` codes; cells where the
    truth has no label are left out.

    Parameters
    ----------
    found : ndarray of int64, shape (H, W)
        Class codes found into ``class_names``, -1 = no label.
    truth : ndarray of int64, shape (H, W)
        True class codes into ``class_names``, -1 = no label.
    class_names : tuple[str, ...]
        The classes, in code order.

    Returns
    -------
    dict[str, ClassScore]
        The scores of each class (precision 0 where no cell was found as the class, recall
        0 where it has no true cell).

    Raises
    ------
    MappingError
        The two grids differ in shape.
    """
    if found.shape != truth.shape:
        raise MappingError(
            f"segmentation is {found.shape[1]} x {found.shape[0]} cells, the labelled map "
            f"{truth.shape[1]} x {truth.shape[0]}; expected the same grid"
        )
    scored = truth >= 0
    out: dict[str, ClassScore] = {}
    for k, c in enumerate(class_names):
        f, t = (found == k) & scored, truth == k
        tp, nf, nt = int((f & t).sum()), int(f.sum()), int(t.sum())
        prec = tp / nf if nf else 0.0
        rec = tp / nt if nt else 0.0
        fm = 2 * prec * rec / (prec + rec) if prec + rec > 0 else 0.0
        out[c] = ClassScore(precision=prec, recall=rec, f_measure=fm, support=nt)
    return out


def room_overlap(
    found: NDArray[np.int64], truth: NDArray[np.int64]
) -> tuple[float, float, int, int]:
    """Room-segmentation recall and precision of segment ids ``found`` against ``truth``.

    Both are ``(H, W)`` segment ids (0 = none), compared on the cells where both have one.
    Recall: mean over true segments of ``max_j |T_i & F_j| / |T_i|``; precision: mean over
    found segments of ``max_i |T_i & F_j| / |F_j|`` (Bormann et al. 2016).

    Parameters
    ----------
    found : ndarray of int64, shape (H, W)
        Segment ids found, 0 = none.
    truth : ndarray of int64, shape (H, W)
        True segment ids, 0 = none.

    Returns
    -------
    recall, precision : float
        Room-segmentation recall and precision (0-1).
    n_true, n_found : int
        True and found segments compared.

    Raises
    ------
    MappingError
        The two grids differ in shape, or share no cell with a segment in both.
    """
    if found.shape != truth.shape:
        raise MappingError(
            f"segment images of {found.shape} and {truth.shape} cells; expected the same grid"
        )
    both = (found > 0) & (truth > 0)
    _, t = np.unique(truth[both], return_inverse=True)
    _, f = np.unique(found[both], return_inverse=True)
    if not len(t):
        raise MappingError("the segmentations share no cell")
    m = np.zeros((int(t.max()) + 1, int(f.max()) + 1), dtype=np.int64)
    np.add.at(m, (t, f), 1)
    recall = float(np.mean(m.max(axis=1) / m.sum(axis=1)))
    precision = float(np.mean(m.max(axis=0) / m.sum(axis=0)))
    return recall, precision, m.shape[0], m.shape[1]


def segments_from_drawn_borders(
    image: NDArray[np.uint8], resolution: float, *, min_segment_area: float = 0.5
) -> NDArray[np.int64]:
    """True room segments from a ground-truth image of the ipa kind: free space white (> 250)
    with the borders between rooms drawn in black; each 4-connected white area of at least
    ``min_segment_area`` (m^2) is one segment.

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W) or (H, W, C)
        The ground-truth image, row 0 at the top.
    resolution : float
        Cell side (m).
    min_segment_area : float, default=0.5
        Smallest area (m^2) of a segment.

    Returns
    -------
    ndarray of int64, shape (H, W)
        Segment ids 1..S, row 0 at the bottom (the grids of :mod:`placelab.io`), 0 = no
        segment.
    """
    a = np.asarray(image)
    white = (a > 250) if a.ndim == 2 else (a[..., :3] > 250).all(axis=-1)
    lab, n = ndimage.label(np.flipud(white), structure=_FOUR)
    if n:
        areas = ndimage.sum_labels(np.ones(lab.shape), lab, index=np.arange(1, n + 1))
        keep = np.zeros(n + 1, dtype=bool)
        keep[1:] = areas * resolution * resolution >= min_segment_area
        lab = np.where(keep[lab], lab, 0)
    return _relabel(lab.astype(np.int64))[0]


def score_segmentation(
    seg: Segmentation,
    truth: LabelMap,
    *,
    true_segments: NDArray[np.int64] | None = None,
) -> SegmentScore:
    """Score ``seg`` against a labelled map (:class:`placelab.io.LabelMap` on the same grid,
    classes named as :data:`SEGMENT_CLASSES`) and, optionally, true room segments.

    Parameters
    ----------
    seg : Segmentation
        The segmentation.
    truth : LabelMap
        The labelled map, on the same grid.
    true_segments : ndarray of int64 of shape (H, W), or None, default=None
        True room segments (ids per cell, row 0 at the bottom, 0 = none, e.g. from
        :func:`segments_from_drawn_borders`); None: no room-segmentation scores.

    Returns
    -------
    SegmentScore
        Pixel scores per class and, given ``true_segments``, the room-segmentation scores.

    Raises
    ------
    MappingError
        The labelled map has classes a segmentation does not have, or another grid.
    """
    names = tuple(truth.class_names)
    unknown = sorted(set(names) - set(seg.class_names))
    if unknown:
        raise MappingError(
            f"labelled map {truth.source!r} has classes {unknown} that a segmentation does not "
            f"have; expected some of {list(seg.class_names)}"
        )
    lut = np.array([seg.class_names.index(c) for c in names] + [-1], dtype=np.int64)
    codes = lut[np.asarray(truth.codes, dtype=np.int64)]
    per_class = pixel_scores(seg.codes, codes, seg.class_names)
    if true_segments is None:
        return SegmentScore(per_class=per_class)
    rec, prec, nt, nf = room_overlap(seg.room_segments(), true_segments)
    return SegmentScore(
        per_class=per_class, room_recall=rec, room_precision=prec, n_true_segments=nt,
        n_found_segments=nf,
    )  # fmt: skip


def write_segmentation(
    seg: Segmentation,
    path: str | Path,
    *,
    plot: str | Path | None = None,
    background: OccupancyMap | None = None,
    title: str = "",
) -> Path:
    """Write the label image (ipa values, PNG) to ``path`` and, with ``plot``, the figure.

    A ``<stem>.yaml`` beside the PNG gives its geometry (resolution, origin) and the value ->
    class mapping in the labelled-map YAML of :func:`placelab.io.read_labelled_map`, so the
    PNG can be given wherever placelab takes a labelled map (``classify --labels``).

    Parameters
    ----------
    seg : Segmentation
        The segmentation.
    path : str or Path
        The PNG to write (ipa values: 77 room, 115 corridor, 179 doorway, 0 none).
    plot : str, Path or None, default=None
        Where to write the figure (:func:`plot_segmentation`); None: no figure.
    background : OccupancyMap or None, default=None
        The map drawn under the figure.
    title : str, default=""
        The figure's title.

    Returns
    -------
    Path
        The PNG's path.
    """
    from placelab.io import atomic_write

    path = Path(path)
    img = seg.label_image()
    with atomic_write(path, "wb") as fh:
        Image.fromarray(img).save(fh, format="PNG")
    meta = {
        "image": path.name,
        "resolution": seg.resolution,
        "origin": [float(v) for v in seg.origin],
        "values": {int(IPA_VALUES[c]): c for c in seg.class_names},
        "segment_params": seg.params.to_dict(),
        "source": seg.source,
    }
    with atomic_write(path.with_suffix(".yaml")) as fh:
        fh.write(yaml.safe_dump(meta, sort_keys=False))
    if plot is not None:
        fig = plot_segmentation(seg, background=background, title=title)
        import matplotlib.pyplot as plt

        with atomic_write(Path(plot), "wb") as fh:
            fig.savefig(fh, dpi=130, bbox_inches="tight", format=Path(plot).suffix[1:] or "png")
        plt.close(fig)
    return path


def plot_segmentation(
    seg: Segmentation, *, background: OccupancyMap | None = None, title: str = ""
) -> Any:
    """The segmentation over the map (a matplotlib Figure): classes coloured as everywhere in
    placelab (``viz.class_colours``), walls black, unknown grey, each doorway's width (m)
    written at the middle of its gap, the legend below the map.

    Parameters
    ----------
    seg : Segmentation
        The segmentation.
    background : OccupancyMap or None, default=None
        The map: its walls black, its unknown cells grey (used when it has the
        segmentation's grid; else the cells without a class are black).
    title : str, default=""
        The figure's title (empty: the numbers of rooms, corridors and doorways).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (the caller closes it).
    """
    use_agg()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    colours = class_colours(seg.class_names)
    h, w = seg.shape
    rgb = np.full((h, w, 3), 255, dtype=np.uint8)
    if background is not None and background.shape == seg.shape:
        rgb[background.unknown] = (205, 205, 205)
        rgb[background.occupied] = (0, 0, 0)
    else:
        rgb[seg.codes < 0] = (0, 0, 0)
    for k, c in enumerate(seg.class_names):
        hexc = colours[c].lstrip("#")
        rgb[seg.codes == k] = tuple(int(hexc[i : i + 2], 16) for i in (0, 2, 4))
    x0, y0 = seg.origin[0], seg.origin[1]
    extent = (x0, x0 + w * seg.resolution, y0, y0 + h * seg.resolution)
    aspect = h / max(w, 1)
    fig, ax = plt.subplots(figsize=(8, max(3.0, min(12.0, 8 * aspect))))
    ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    counts = seg.counts()
    handles = [
        Patch(color=colours[c], label=f"{c} ({counts[c] * seg.resolution**2:.0f} m²)")
        for c in seg.class_names
    ]
    for door in seg.doorways:  # each door's width (m) at the middle of its gap
        ax.annotate(
            f"{door.width:.2f}", door.centre, fontsize=6, ha="center", va="bottom",
            xytext=(0, 2), textcoords="offset points",
        )  # fmt: skip
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    n_rooms = sum(r.label == "room" for r in seg.region_info)
    n_corr = len(seg.region_info) - n_rooms
    n_door = len(seg.doorways)
    ax.set_title(
        title
        or f"segmentation: {n_rooms} room{'s' * (n_rooms != 1)}, {n_corr} "
        f"corridor{'s' * (n_corr != 1)}, {n_door} doorway{'s' * (n_door != 1)}"
    )
    fig.tight_layout()
    # below the map, not over it: a legend inside the axes hides cells of the map
    fig.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=len(handles),
        fontsize=8, frameon=False,
    )  # fmt: skip
    return fig
