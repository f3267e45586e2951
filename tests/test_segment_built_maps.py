"""Segmentation of what maps built from scans look like: walls seen only in dots (glass), and
thin fans of rays hanging off a room."""

from __future__ import annotations

import numpy as np

from placelab.io import OccupancyMap
from placelab.mapping import segment_map

RES = 0.05


def _box(a: np.ndarray, x0: float, x1: float, y0: float, y1: float, value: bool = True) -> None:
    a[round(y0 / RES) : round(y1 / RES), round(x0 / RES) : round(x1 / RES)] = value


def _label_at(seg, x: float, y: float) -> str:  # type: ignore[no-untyped-def]
    code = seg.codes[int(y / RES), int(x / RES)]
    return seg.class_names[code] if code >= 0 else ""


def glass_room() -> OccupancyMap:
    """A 2 m wide corridor ring (solid outer walls) around a 10 x 6 m glass room whose walls
    the scans saw only as lines one cell thin (each side well under 1 m^2, the area of
    clutter), open at the corners by 0.8 m doors; the inside of the glass room is free, seen
    through the glass."""
    free = np.zeros((int(14 / RES), int(18 / RES)), dtype=bool)
    _box(free, 2.0, 16.0, 2.0, 12.0)  # everything inside the outer walls
    _box(free, 4.8, 13.2, 4.0, 4.05, False)  # glass walls, bottom and top
    _box(free, 4.8, 13.2, 9.95, 10.0, False)
    _box(free, 4.0, 4.05, 4.8, 9.2, False)  # left and right
    _box(free, 13.95, 14.0, 4.8, 9.2, False)
    return OccupancyMap(occupied=~free, free=free, resolution=RES, source="glass")


def test_a_thin_glass_wall_is_a_wall_not_clutter() -> None:
    seg = segment_map(glass_room())
    # the ring around the glass room is corridor on every side, the glass room a room
    for x, y in ((9.0, 3.0), (9.0, 11.0), (3.0, 7.0), (15.0, 7.0)):
        assert _label_at(seg, x, y) == "corridor", (x, y)
    assert _label_at(seg, 9.0, 7.0) == "room"


def test_the_same_specks_scattered_are_still_clutter() -> None:
    """Specks far apart (chair legs) still count as free space: the room stays one room."""
    free = np.zeros((int(10 / RES), int(10 / RES)), dtype=bool)
    _box(free, 2.0, 8.0, 2.0, 8.0)
    for x, y in ((3.5, 3.5), (5.0, 6.0), (6.5, 4.0), (4.0, 6.5)):
        _box(free, x, x + 0.1, y, y + 0.1, False)
    seg = segment_map(OccupancyMap(occupied=~free, free=free, resolution=RES, source="legs"))
    assert [r.label for r in seg.region_info] == ["room"]


def fanned_room() -> OccupancyMap:
    """A 4 x 4 m room with 0.4 m wide, 1.2 m long fans of free cells on every side (rays
    through gaps in its walls, in a map built from scans)."""
    free = np.zeros((int(10 / RES), int(10 / RES)), dtype=bool)
    _box(free, 3.0, 7.0, 3.0, 7.0)
    for c in np.arange(3.2, 6.9, 0.9):
        _box(free, c, c + 0.4, 1.8, 3.0)  # below
        _box(free, c, c + 0.4, 7.0, 8.2)  # above
        _box(free, 1.8, 3.0, c, c + 0.4)  # left
        _box(free, 7.0, 8.2, c, c + 0.4)  # right
    return OccupancyMap(occupied=~free, free=free, resolution=RES, source="fans")


def test_fans_of_rays_do_not_make_a_room_a_corridor() -> None:
    seg = segment_map(fanned_room())
    assert _label_at(seg, 5.0, 5.0) == "room"
    assert all(r.label == "room" for r in seg.region_info)


def open_fronted_rooms(desks_in_a: bool = True) -> OccupancyMap:
    """A 2 m x 22 m corridor with two 8 x 7 m rooms above it, each open onto it through a
    2 m gap (no door); room A has three desks (0.8 x 1.6 m) 0.4 m from its side wall, room B
    is empty."""
    free = np.zeros((int(15 / RES), int(26 / RES)), dtype=bool)
    _box(free, 2.0, 24.0, 4.0, 6.0)  # corridor
    _box(free, 2.0, 10.0, 6.2, 13.2)  # room A
    _box(free, 14.0, 22.0, 6.2, 13.2)  # room B
    for x in (6.0, 18.0):
        _box(free, x - 1.0, x + 1.0, 5.9, 6.3)  # open fronts, wider than any door
    if desks_in_a:
        for y in (7.0, 9.0, 11.0):
            _box(free, 2.4, 3.2, y, y + 1.6, False)
    return OccupancyMap(occupied=~free, free=free, resolution=RES, source="open fronts")


def test_a_furnished_place_off_a_corridor_is_a_room_an_empty_one_circulation() -> None:
    seg = segment_map(open_fronted_rooms())
    assert _label_at(seg, 6.0, 9.5) == "room" and _label_at(seg, 3.6, 11.8) == "room"
    assert _label_at(seg, 18.0, 9.5) == "corridor"  # empty, in a map that has furniture
    assert _label_at(seg, 12.0, 5.0) == "corridor"


def test_a_map_with_no_furniture_anywhere_keeps_its_open_rooms() -> None:
    """A drawn plan records no furniture, so an empty room says nothing there."""
    seg = segment_map(open_fronted_rooms(desks_in_a=False))
    assert _label_at(seg, 6.0, 9.5) == "room" and _label_at(seg, 18.0, 9.5) == "room"
