"""3-D buildings for the RGB-D simulator: five place kinds along corridors, as boxes and cylinders.

A building (:func:`generate_scene`) is one straight corridor (22-40 m long, 1.8-2.6 m wide,
ceiling 2.6-3.0 m) with rooms on both sides. Every building has at least one room of each
kind, the rest drawn at random:

* ``kitchen`` (3-5 x 3.5-5 m, tiled floor): counter runs with cabinets under a worktop, wall
  cabinets above a tiled splash-back, a fridge, a microwave and a kettle on the worktop, and a
  small table with chairs when there is room;
* ``labs`` (6-9 x 5-7 m, linoleum): benches along the walls with instruments, monitors and
  boxes on them, tall equipment racks, gas bottles, an island bench;
* ``office`` (3-4.5 x 4-5.5 m, carpet): desks with monitors and swivel chairs, book shelves,
  filing cabinets;
* ``room`` (5-8 x 5-7 m): a meeting room (big table, chairs, whiteboard, sideboard) or a
  living room (sofa, armchair, coffee table, TV on a low cabinet, plants);
* ``corridor``: the long corridor itself, with the room doors (open, leaf swung into the
  room) and closed doors of rooms not modelled, door frames, radiators, notice boards, bins
  and fire extinguishers.

Walls are 0.12 m thick boxes from floor to ceiling; a door is a gap in the corridor wall with
a lintel above 2.05 m; back walls get windows (glass between 0.9 and 2.1 m) with probability
:data:`WINDOW_P`. Everything is an axis-aligned (or rotated) box ``(cx, cy, half length, half
width, angle, z0, z1, side material, top material)`` or an upright cylinder ``(cx, cy, r, z0,
z1, material)``; materials index :data:`MATERIALS`. Objects with ``z0 > 0`` (worktops on legs,
wall cabinets, lintels) leave the floor under them visible; the planner still treats every
footprint as an obstacle. The same scene is a :class:`~placelab.sim.PolygonWorld` (box and
cylinder outlines as walls and circles, rooms and corridor as labelled regions), so the
robot's routes come from :func:`~placelab.sim.drive` and the laser simulator could scan it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Point, Polygon, box

from placelab.sim.errors import SimError
from placelab.sim.world import Place, PolygonWorld, Region, make_navgrid, rasterise_free

#: The five place classes, in label-code order.
RGBD_CLASSES = ("corridor", "kitchen", "labs", "office", "room")

WALL_T = 0.12  #: wall thickness (m)
DOOR_H = 2.05  #: door height (m)
WINDOW_P = 0.6  #: probability that a room's back wall has a window
NAV_RES = 0.1  #: planning grid and floor-material raster resolution (m)
ROOM_WAYPOINTS = 8.0  #: mean waypoints per room visit

#: Materials: name -> (albedo 0..1, texture kind, texture contrast, IR dropout probability).
#: Texture kinds (see ``kinect._texture``): 0 plain, 1 wood grain, 2 tiles, 3 books,
#: 4 cabinet fronts, 5 brushed metal, 6 screen, 7 carpet, 8 glass, 9 ceiling tiles with lights,
#: 10 door, 11 fabric, 12 checker floor, 13 leaves, 14 whiteboard, 15 instrument panel.
MATERIALS: dict[str, tuple[float, int, float, float]] = {
    "plaster": (0.78, 0, 0.05, 0.0),
    "plaster-warm": (0.70, 0, 0.06, 0.0),
    "corridor-wall": (0.62, 0, 0.05, 0.0),
    "wood": (0.55, 1, 0.25, 0.0),
    "wood-dark": (0.33, 1, 0.25, 0.01),
    "tiles": (0.85, 2, 0.35, 0.0),
    "books": (0.45, 3, 0.6, 0.02),
    "cabinet": (0.72, 4, 0.35, 0.0),
    "cabinet-dark": (0.40, 4, 0.35, 0.01),
    "metal": (0.60, 5, 0.2, 0.08),
    "metal-dark": (0.25, 5, 0.2, 0.15),
    "screen": (0.08, 6, 0.5, 0.3),
    "carpet": (0.35, 7, 0.35, 0.0),
    "glass": (0.92, 8, 0.15, 1.0),
    "ceiling": (0.88, 9, 0.1, 0.0),
    "door": (0.50, 10, 0.2, 0.0),
    "fabric": (0.30, 11, 0.3, 0.02),
    "checker": (0.65, 12, 0.5, 0.0),
    "lino": (0.58, 2, 0.12, 0.0),
    "lino-lab": (0.50, 7, 0.12, 0.0),
    "parquet": (0.50, 1, 0.3, 0.0),
    "plant": (0.28, 13, 0.5, 0.05),
    "whiteboard": (0.95, 14, 0.3, 0.0),
    "instrument": (0.30, 15, 0.5, 0.1),
    "worktop": (0.42, 0, 0.1, 0.0),
    "cork": (0.52, 7, 0.4, 0.0),
    "red": (0.30, 5, 0.15, 0.02),
}
MATERIAL_NAMES: tuple[str, ...] = tuple(MATERIALS)
_M = {n: i for i, n in enumerate(MATERIAL_NAMES)}


@dataclass
class Scene3D:
    """A 3-D building: geometry for the camera, and the planar world for routes and labels.

    Parameters
    ----------
    boxes : NDArray[np.float64]
        ``(B, 9)`` ``cx, cy, hl, hw, angle, z0, z1, side material, top material``
        (m, m, m, m, rad, m, m, index, index): a box of ``2 hl x 2 hw`` m rotated by
        ``angle``.
    cylinders : NDArray[np.float64]
        ``(C, 6)`` ``cx, cy, r, z0, z1, material``.
    floor : NDArray[np.int64]
        ``(H, W)`` material index of the floor per :data:`NAV_RES` cell (-1 outside).
    light : NDArray[np.float64]
        ``(H, W)`` brightness factor of the place each cell belongs to.
    origin : tuple[float, float]
        World ``(x, y)`` of cell (0, 0)'s lower-left corner; resolution: cell side (m).
    ceiling : float
        Ceiling height (m).
    world : PolygonWorld
        The planar world (routes, labels, free space).
    """

    boxes: NDArray[np.float64]
    cylinders: NDArray[np.float64]
    floor: NDArray[np.int64]
    light: NDArray[np.float64]
    origin: tuple[float, float]
    resolution: float
    ceiling: float
    world: PolygonWorld
    meta: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Room:
    kind: str
    x0: float
    x1: float
    y0: float
    y1: float
    side: int  # +1: above the corridor (y > 0), -1: below
    door: tuple[float, float] = (0.0, 0.0)  # x centre, width

    @property
    def wall_y(self) -> float:
        """y of the inner face of the corridor wall, on the room side."""
        return self.y0 if self.side > 0 else self.y1


class _Builder:
    """Collects boxes, cylinders and footprints of one building."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.boxes: list[list[float]] = []
        self.cyls: list[list[float]] = []
        self.solid: list[Polygon] = []  # footprints that block the robot

    def u(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))

    def box(
        self,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        z0: float,
        z1: float,
        side: str,
        top: str | None = None,
        *,
        block: bool = True,
    ) -> None:
        """An axis-aligned box over ``[x0, x1] x [y0, y1] x [z0, z1]``."""
        xa, xb = sorted((x0, x1))
        ya, yb = sorted((y0, y1))
        self.boxes.append(
            [
                0.5 * (xa + xb),
                0.5 * (ya + yb),
                0.5 * (xb - xa),
                0.5 * (yb - ya),
                0.0,
                z0,
                z1,
                _M[side],
                _M[top or side],
            ]
        )
        if block:
            self.solid.append(box(xa, ya, xb, yb))

    def cyl(self, cx: float, cy: float, r: float, z0: float, z1: float, mat: str) -> None:
        self.cyls.append([cx, cy, r, z0, z1, _M[mat]])
        self.solid.append(Point(cx, cy).buffer(r, quad_segs=4))


# ----------------------------------------------------------------------------- furniture
class _Wall:
    """A wall of a room seen from inside: a 1-D free list of intervals to put things against."""

    def __init__(self, room: _Room, which: str) -> None:
        self.room, self.which = room, which
        if which in ("front", "back"):
            self.a, self.b = room.x0, room.x1
        else:
            self.a, self.b = room.y0, room.y1
        self.free: list[tuple[float, float]] = [(self.a + 0.05, self.b - 0.05)]

    def block(self, lo: float, hi: float) -> None:
        out = []
        for a, b in self.free:
            if hi <= a or lo >= b:
                out.append((a, b))
                continue
            if lo > a:
                out.append((a, lo))
            if hi < b:
                out.append((hi, b))
        self.free = [(a, b) for a, b in out if b - a > 0.05]

    def take(self, length: float, rng: np.random.Generator) -> float | None:
        """Start of a free stretch of ``length`` m (random among those that fit), or None."""
        fits = [(a, b) for a, b in self.free if b - a >= length]
        if not fits:
            return None
        a, b = fits[int(rng.integers(len(fits)))]
        s = float(rng.uniform(a, b - length))
        self.block(s, s + length)
        return s

    def rect(self, s: float, length: float, depth: float) -> tuple[float, float, float, float]:
        """Footprint ``x0, y0, x1, y1`` of a piece ``length`` long and ``depth`` deep at ``s``."""
        r = self.room
        if self.which == "back":
            y = r.y1 if r.side > 0 else r.y0
            return s, y - r.side * depth, s + length, y
        if self.which == "front":
            y = r.wall_y
            return s, y, s + length, y + r.side * depth
        x = r.x0 if self.which == "left" else r.x1
        d = depth if self.which == "left" else -depth
        return x, s, x + d, s + length


def _walls_of(room: _Room) -> dict[str, _Wall]:
    walls = {w: _Wall(room, w) for w in ("back", "left", "right", "front")}
    c, w = room.door
    walls["front"].block(c - w / 2 - 0.5, c + w / 2 + 0.5)  # keep the door clear
    # side walls: keep 1.0 m next to the corridor wall clear near the door's corner
    for side in ("left", "right"):
        near = walls[side]
        if room.side > 0:
            near.block(room.y0, room.y0 + 0.9)
        else:
            near.block(room.y1 - 0.9, room.y1)
    return walls


def _against(
    bld: _Builder,
    wall: _Wall,
    length: tuple[float, float],
    depth: float,
    put: Any,
) -> tuple[float, float, float, float] | None:
    """Place one piece against ``wall``; ``put(x0, y0, x1, y1, wall)`` draws it."""
    ln = bld.u(*length)
    s = wall.take(ln, bld.rng)
    if s is None:
        return None
    r = wall.rect(s, ln, depth)
    put(*r, wall)
    return r


def _legs(bld: _Builder, x0: float, y0: float, x1: float, y1: float, z1: float, mat: str) -> None:
    for x in (x0 + 0.05, x1 - 0.05):
        for y in (y0 + 0.05, y1 - 0.05):
            bld.cyls.append([x, y, 0.025, 0.0, z1, _M[mat]])


def _table(bld: _Builder, x0: float, y0: float, x1: float, y1: float, top: str) -> None:
    bld.box(x0, y0, x1, y1, 0.71, 0.75, top)
    _legs(bld, x0, y0, x1, y1, 0.71, "metal")


def _chair(bld: _Builder, cx: float, cy: float, facing: float, mat: str = "fabric") -> None:
    bld.cyl(cx, cy, 0.24, 0.42, 0.48, mat)
    bld.cyls.append([cx, cy, 0.03, 0.0, 0.42, _M["metal-dark"]])
    bx, by = cx - 0.22 * math.cos(facing), cy - 0.22 * math.sin(facing)
    hl, hw = 0.2, 0.03
    bld.boxes.append([bx, by, hw, hl, facing, 0.5, 0.95, _M[mat], _M[mat]])


def _centre(room: _Room, margin: float) -> tuple[float, float, float, float] | None:
    x0, x1 = room.x0 + margin, room.x1 - margin
    y0, y1 = room.y0 + margin, room.y1 - margin
    if x1 - x0 < 0.8 or y1 - y0 < 0.8:
        return None
    return x0, y0, x1, y1


def _furnish_kitchen(bld: _Builder, room: _Room) -> None:
    walls = _walls_of(room)

    def counter(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, 0.88, "cabinet", "worktop")
        bld.box(x0, y0, x1, y1, 0.88, 0.92, "worktop")
        # splash-back tiles and wall cabinets above, 0.35 m deep
        r2 = wall.rect(*_span(wall, x0, y0, x1, y1), 0.02)
        bld.box(*r2, 0.92, 1.45, "tiles", block=False)
        r3 = wall.rect(*_span(wall, x0, y0, x1, y1), 0.35)
        if bld.rng.random() < 0.8:
            bld.box(*r3, 1.45, 2.15, "cabinet", block=False)
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        if bld.rng.random() < 0.7:  # a microwave
            bld.box(cx - 0.25, cy - 0.2, cx + 0.25, cy + 0.2, 0.92, 1.2, "metal", block=False)
        if bld.rng.random() < 0.6:  # a kettle
            bld.cyls.append([x0 + 0.25, y0 + 0.25, 0.08, 0.92, 1.15, _M["metal"]])

    for which in ("back", "left", "right"):
        if bld.rng.random() < (0.95 if which == "back" else 0.6):
            _against(bld, walls[which], (1.6, 3.2), 0.62, counter)

    def fridge(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, bld.u(1.7, 1.95), "metal")

    for which in ("left", "right", "back"):
        if _against(bld, walls[which], (0.6, 0.75), 0.68, fridge):
            break
    c = _centre(room, 1.6)
    if c is not None and bld.rng.random() < 0.8:
        cx, cy = 0.5 * (c[0] + c[2]), 0.5 * (c[1] + c[3])
        _table(bld, cx - 0.45, cy - 0.4, cx + 0.45, cy + 0.4, "wood")
        for k in range(int(bld.rng.integers(2, 5))):
            a = k * math.pi / 2
            _chair(bld, cx + 0.75 * math.cos(a), cy + 0.7 * math.sin(a), a + math.pi, "wood")


def _span(wall: _Wall, x0: float, y0: float, x1: float, y1: float) -> tuple[float, float]:
    """(start, length) of a footprint along its wall."""
    if wall.which in ("back", "front"):
        return min(x0, x1), abs(x1 - x0)
    return min(y0, y1), abs(y1 - y0)


def _furnish_labs(bld: _Builder, room: _Room) -> None:
    walls = _walls_of(room)

    def bench(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(
            x0,
            y0,
            x1,
            y1,
            0.0,
            0.9,
            "cabinet-dark" if bld.rng.random() < 0.5 else "metal",
            "worktop",
        )
        s, ln = _span(wall, x0, y0, x1, y1)
        pos = s + 0.1
        while pos < s + ln - 0.4:  # instruments, monitors and boxes on the bench
            w = bld.u(0.3, 0.7)
            if pos + w > s + ln - 0.05:
                break
            r = wall.rect(pos, w, bld.u(0.3, 0.55))
            mat = ["instrument", "metal", "metal-dark", "screen", "cabinet"][
                int(bld.rng.integers(5))
            ]
            bld.box(*r, 0.9, 0.9 + bld.u(0.15, 0.55), mat, block=False)
            pos += w + bld.u(0.05, 0.4)

    for which in ("back", "left", "right", "front"):
        for _ in range(2):
            _against(bld, walls[which], (1.5, 3.0), 0.8, bench)

    def rack(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, bld.u(1.8, 2.1), "instrument", "metal-dark")

    for _ in range(int(bld.rng.integers(1, 3))):
        _against(
            bld, walls[["left", "right", "back"][int(bld.rng.integers(3))]], (0.6, 0.8), 0.8, rack
        )
    for _ in range(int(bld.rng.integers(0, 3))):
        c = _centre(room, 0.35)
        if c is None:
            break
        # gas bottles in a corner
        x = room.x0 + 0.2 if bld.rng.random() < 0.5 else room.x1 - 0.2
        y = room.y1 - 0.2 if room.side > 0 else room.y0 + 0.2
        y -= room.side * bld.u(0.0, 0.6)
        if not any(b.intersects(Point(x, y).buffer(0.12)) for b in bld.solid):
            bld.cyl(x, y, 0.11, 0.0, 1.5, "red" if bld.rng.random() < 0.5 else "metal")
    c = _centre(room, 2.0)
    if c is not None:
        cx, cy = 0.5 * (c[0] + c[2]), 0.5 * (c[1] + c[3])
        hl = min(1.4, 0.5 * (c[2] - c[0]))
        bld.box(cx - hl, cy - 0.45, cx + hl, cy + 0.45, 0.0, 0.9, "cabinet", "worktop")
        bld.box(cx - 0.3, cy - 0.2, cx + 0.3, cy + 0.2, 0.9, 1.3, "instrument", block=False)


def _furnish_office(bld: _Builder, room: _Room) -> None:
    walls = _walls_of(room)

    def desk(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.71, 0.75, "wood")
        s, ln = _span(wall, x0, y0, x1, y1)
        for end in (s, s + ln - 0.03):  # side panels
            r = wall.rect(end, 0.03, 0.7)
            bld.box(*r, 0.0, 0.71, "wood", block=False)
        m = wall.rect(s + ln / 2 - 0.27, 0.54, 0.12)
        # the monitor stands a little off the wall
        bld.box(*_inset(m, wall, 0.15), 0.8, 1.12, "screen", "metal-dark", block=False)
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        nx, ny = _normal(wall)
        _chair(bld, cx + nx * 0.75, cy + ny * 0.75, math.atan2(-ny, -nx))

    for which in ("back", "left", "right"):
        _against(bld, walls[which], (1.2, 1.8), 0.75, desk)

    def shelf(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, bld.u(1.6, 2.2), "books", "wood")

    def filing(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, bld.u(0.7, 1.3), "metal", "metal")

    for which in ("left", "right", "back", "front"):
        if bld.rng.random() < 0.7:
            _against(bld, walls[which], (0.8, 1.8), 0.35, shelf)
        if bld.rng.random() < 0.4:
            _against(bld, walls[which], (0.45, 0.9), 0.6, filing)


def _inset(
    r: tuple[float, float, float, float], wall: _Wall, d: float
) -> tuple[float, float, float, float]:
    nx, ny = _normal(wall)
    return r[0] + nx * d, r[1] + ny * d, r[2] + nx * d, r[3] + ny * d


def _normal(wall: _Wall) -> tuple[float, float]:
    """Unit normal of a wall, pointing into the room."""
    s = wall.room.side
    return {"back": (0.0, -s), "front": (0.0, s), "left": (1.0, 0.0), "right": (-1.0, 0.0)}[
        wall.which
    ]


def _furnish_room(bld: _Builder, room: _Room) -> None:
    walls = _walls_of(room)
    if bld.rng.random() < 0.5:  # meeting room
        c = _centre(room, 1.7)
        if c is not None:
            x0, y0, x1, y1 = c
            _table(bld, x0, y0, x1, y1, "wood-dark" if bld.rng.random() < 0.5 else "wood")
            step = 0.7
            for x in np.arange(x0 + 0.35, x1 - 0.2, step):
                for y, a in ((y0 - 0.45, math.pi / 2), (y1 + 0.45, -math.pi / 2)):
                    if bld.rng.random() < 0.85:
                        _chair(bld, float(x), y, a)

        def board(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
            bld.box(x0, y0, x1, y1, 0.9, 2.0, "whiteboard", block=False)

        _against(bld, walls["back" if bld.rng.random() < 0.5 else "left"], (1.5, 2.5), 0.03, board)

        def sideboard(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
            bld.box(x0, y0, x1, y1, 0.0, 0.8, "cabinet-dark", "wood")

        _against(bld, walls["right"], (1.2, 2.0), 0.45, sideboard)
        return
    # living room

    def sofa(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, 0.42, "fabric")
        back = wall.rect(*_span(wall, x0, y0, x1, y1), 0.22)
        bld.box(*back, 0.0, 0.85, "fabric", block=False)

    r = _against(bld, walls["back"], (1.8, 2.4), 0.9, sofa)

    def tv(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, 0.5, "cabinet-dark", "wood-dark")
        s, ln = _span(wall, x0, y0, x1, y1)
        t = wall.rect(s + 0.1, ln - 0.2, 0.08)
        bld.box(*_inset(t, wall, 0.15), 0.55, 0.55 + bld.u(0.5, 0.7), "screen", block=False)

    _against(bld, walls["left" if bld.rng.random() < 0.5 else "right"], (1.2, 1.8), 0.45, tv)

    def armchair(x0: float, y0: float, x1: float, y1: float, wall: _Wall) -> None:
        bld.box(x0, y0, x1, y1, 0.0, 0.45, "fabric")
        back = wall.rect(*_span(wall, x0, y0, x1, y1), 0.2)
        bld.box(*back, 0.0, 0.85, "fabric", block=False)

    _against(bld, walls["right"], (0.8, 0.95), 0.85, armchair)
    if r is not None:
        nx, ny = _normal(walls["back"])
        cx, cy = 0.5 * (r[0] + r[2]) + nx * 1.3, 0.5 * (r[1] + r[3]) + ny * 1.3
        bld.box(cx - 0.5, cy - 0.3, cx + 0.5, cy + 0.3, 0.0, 0.42, "wood", "wood")
    for _ in range(int(bld.rng.integers(1, 4))):  # plants in the corners
        x = room.x0 + 0.35 if bld.rng.random() < 0.5 else room.x1 - 0.35
        y = room.y1 - 0.35 if room.side > 0 else room.y0 + 0.35
        if not any(b.intersects(Point(x, y).buffer(0.35)) for b in bld.solid):
            bld.cyl(x, y, 0.18, 0.0, 0.4, "cabinet")
            bld.cyls.append([x, y, 0.3, 0.4, bld.u(1.0, 1.6), _M["plant"]])


_FURNISH = {
    "kitchen": _furnish_kitchen,
    "labs": _furnish_labs,
    "office": _furnish_office,
    "room": _furnish_room,
}
#: Room kinds: (width range along the corridor, depth range, floor material, light factor).
ROOM_KINDS: dict[str, tuple[tuple[float, float], tuple[float, float], str, float]] = {
    "kitchen": ((3.0, 5.0), (3.5, 5.0), "checker", 1.05),
    "labs": ((6.0, 9.0), (5.0, 7.0), "lino-lab", 1.1),
    "office": ((3.0, 4.5), (4.0, 5.5), "carpet", 0.95),
    "room": ((5.0, 8.0), (5.0, 7.0), "parquet", 0.9),
}
_KIND_WEIGHTS = {"kitchen": 0.15, "labs": 0.25, "office": 0.4, "room": 0.2}


def _corridor(bld: _Builder, rooms: list[_Room], length: float, width: float, ceil: float) -> None:
    """Corridor walls with door gaps and lintels, end walls, closed doors and clutter."""
    t = WALL_T
    for side in (1, -1):
        y_in = side * width / 2
        y_out = side * (width / 2 + t)
        gaps = sorted(
            (r.door[0] - r.door[1] / 2, r.door[0] + r.door[1] / 2) for r in rooms if r.side == side
        )
        x = -t
        for a, b in [*gaps, (length + t, length + t)]:
            if a > x:
                bld.box(x, y_in, a, y_out, 0.0, ceil, "corridor-wall")
            if b > a:  # lintel over the door, and a frame
                bld.box(a, y_in, b, y_out, DOOR_H, ceil, "corridor-wall", block=False)
                for fx in (a - 0.05, b):
                    bld.box(
                        fx,
                        y_in - side * 0.02,
                        fx + 0.05,
                        y_out,
                        0.0,
                        DOOR_H + 0.05,
                        "wood-dark",
                        block=False,
                    )
            x = b
        # closed doors of rooms that are not modelled, where the wall has nothing behind it
        behind = [(r.x0 - t, r.x1 + t) for r in rooms if r.side == side]
        for _ in range(int(bld.rng.poisson(length / 9.0))):
            c = bld.u(1.0, length - 1.0)
            if any(a - 0.8 < c < b + 0.8 for a, b in gaps):
                continue
            if any(a < c < b for a, b in behind) and bld.rng.random() < 0.5:
                continue
            bld.box(c - 0.45, y_in, c + 0.45, y_in - side * 0.03, 0.0, DOOR_H, "door", block=False)
            for fx in (c - 0.5, c + 0.45):
                bld.box(
                    fx,
                    y_in,
                    fx + 0.05,
                    y_in - side * 0.04,
                    0.0,
                    DOOR_H + 0.05,
                    "wood-dark",
                    block=False,
                )
        # clutter along the wall, away from doors
        for _ in range(int(bld.rng.poisson(length / 6.0))):
            c = bld.u(0.8, length - 0.8)
            if any(a - 0.9 < c < b + 0.9 for a, b in gaps):
                continue
            k = int(bld.rng.integers(4))
            if k == 0:  # radiator
                bld.box(c - 0.5, y_in, c + 0.5, y_in - side * 0.1, 0.15, 0.75, "metal")
            elif k == 1:  # notice board
                bld.box(c - 0.6, y_in, c + 0.6, y_in - side * 0.02, 1.1, 1.8, "cork", block=False)
            elif k == 2 and width > 2.0:  # bin
                bld.cyl(c, y_in - side * 0.25, 0.2, 0.0, 0.6, "metal-dark")
            else:  # fire extinguisher
                bld.cyl(c, y_in - side * 0.1, 0.08, 0.25, 0.8, "red")
    for x0, x1 in ((-t, 0.0), (length, length + t)):
        bld.box(x0, -width / 2 - t, x1, width / 2 + t, 0.0, ceil, "corridor-wall")


def _room_walls(bld: _Builder, room: _Room, ceil: float) -> bool:
    """Side and back walls of a room (the corridor wall is the corridor's); True: a window."""
    t = WALL_T
    wall = "plaster" if room.kind in ("labs", "office") else "plaster-warm"
    ya, yb = (room.y0, room.y1 + t) if room.side > 0 else (room.y0 - t, room.y1)
    bld.box(room.x0 - t, ya, room.x0, yb, 0.0, ceil, wall)
    bld.box(room.x1, ya, room.x1 + t, yb, 0.0, ceil, wall)
    yb0, yb1 = (room.y1, room.y1 + t) if room.side > 0 else (room.y0 - t, room.y0)
    width = room.x1 - room.x0
    if bld.rng.random() < WINDOW_P and width > 2.2:
        w = bld.u(1.2, min(3.0, width - 1.0))
        a = bld.u(room.x0 + 0.5, room.x1 - 0.5 - w)
        bld.box(room.x0 - t, yb0, a, yb1, 0.0, ceil, wall)
        bld.box(a + w, yb0, room.x1 + t, yb1, 0.0, ceil, wall)
        bld.box(a, yb0, a + w, yb1, 0.0, 0.9, wall)
        bld.box(a, yb0, a + w, yb1, 2.1, ceil, wall)
        bld.box(a, yb0 + t / 2 - 0.01, a + w, yb0 + t / 2 + 0.01, 0.9, 2.1, "glass")
        return True
    bld.box(room.x0 - t, yb0, room.x1 + t, yb1, 0.0, ceil, wall)
    return False


def _door_leaf(bld: _Builder, room: _Room) -> None:
    """The open door leaf: swung into the room, against the hinge side of the opening."""
    c, w = room.door
    hinge_left = bld.rng.random() < 0.5
    x = c - w / 2 if hinge_left else c + w / 2 - 0.04
    y = room.wall_y
    bld.box(
        x, y + room.side * 0.02, x + 0.04, y + room.side * (w - 0.02), 0.0, DOOR_H - 0.02, "door"
    )


def generate_scene(
    seed: int = 0, *, name: str | None = None, n_rooms: int | None = None
) -> Scene3D:
    """A procedural 3-D building of the five RGB-D place kinds (module docstring).

    Parameters
    ----------
    seed : int, default=0
        The building's random seed (the result is a function of it).
    name : str or None, default=None
        Building name recorded in ``meta`` (default ``"rgbd-<seed>"``).
    n_rooms : int or None, default=None
        Rooms along the corridor (default: as many as fit a 22-40 m corridor).
    """
    rng = np.random.default_rng([int(seed), 4242])
    bld = _Builder(rng)
    width = bld.u(1.8, 2.6)
    ceil = bld.u(2.6, 3.0)
    length = bld.u(22.0, 40.0)
    kinds = ["kitchen", "labs", "office", "room"]
    required = [kinds[i] for i in rng.permutation(4)]
    rooms: list[_Room] = []
    e = width / 2 + WALL_T
    for side in (1, -1):
        x = bld.u(0.0, 1.5)
        while True:
            if n_rooms is not None and len(rooms) >= n_rooms:
                break
            if required:
                kind = required.pop(0)
            else:
                kind = str(rng.choice(kinds, p=[_KIND_WEIGHTS[k] for k in kinds]))
            wr, dr, _, _ = ROOM_KINDS[kind]
            w = bld.u(*wr)
            if x + w > length:
                if kind not in {r.kind for r in rooms}:
                    required.insert(0, kind)  # a kind still missing: try the other side
                break
            d = bld.u(*dr)
            y0, y1 = (e, e + d) if side > 0 else (-e - d, -e)
            dw = bld.u(0.85, 1.05)
            dc = bld.u(x + 0.3 + dw / 2, x + w - 0.3 - dw / 2)
            rooms.append(_Room(kind, x, x + w, y0, y1, side, (dc, dw)))
            x += w + WALL_T
            if rng.random() < 0.25:  # a stretch of plain corridor wall
                x += bld.u(1.0, 4.0)
    if required:
        raise SimError(f"RGB-D building {seed}: no space for the room kinds {required}")
    length = max(length, max(r.x1 for r in rooms) + bld.u(0.5, 3.0))
    _corridor(bld, rooms, length, width, ceil)
    n_windows = sum(_room_walls(bld, r, ceil) for r in rooms)
    for r in rooms:
        if rng.random() < 0.75:
            _door_leaf(bld, r)
        _FURNISH[r.kind](bld, r)

    corridor = box(0.0, -width / 2, length, width / 2)
    gaps = [
        box(
            r.door[0] - r.door[1] / 2,
            min(r.wall_y, r.side * width / 2) - 0.01,
            r.door[0] + r.door[1] / 2,
            max(r.wall_y, r.side * width / 2) + 0.01,
        )
        for r in rooms
    ]
    room_polys = [box(r.x0, r.y0, r.x1, r.y1) for r in rooms]
    interior = shapely.unary_union([corridor, *room_polys, *gaps])
    if interior.geom_type != "Polygon":
        raise SimError(f"RGB-D building {seed}: the interior is not connected")
    # walls lie outside the interior; what they cut off is furniture, doors and clutter
    free_space = interior.difference(shapely.unary_union(bld.solid))
    regions = [Region("corridor", "corridor", corridor)]
    regions += [
        Region(f"room-{i}", r.kind, p)
        for i, (r, p) in enumerate(zip(rooms, room_polys, strict=True))
    ]
    regions += [
        Region(f"gap-{i}", r.kind, g) for i, (r, g) in enumerate(zip(rooms, gaps, strict=True))
    ]

    boxes = np.array(bld.boxes, dtype=np.float64).reshape(-1, 9)
    cyls = np.array(bld.cyls, dtype=np.float64).reshape(-1, 6)
    blocking = cyls[cyls[:, 2] >= 0.05][:, :3]  # table legs alone do not stop the robot
    nav_free, origin = rasterise_free(free_space, blocking, interior.bounds, NAV_RES)
    nav = make_navgrid(nav_free, origin, NAV_RES)
    places = _places(nav, regions, corridor.area)
    floor, light = _floor_maps(nav_free.shape, origin, rooms, width, length)
    segments = np.array([s for b in boxes for s in _box_outline(b)], dtype=np.float64)
    world = PolygonWorld(
        segments=segments.reshape(-1, 4),
        circles=cyls[:, :3].copy(),
        free_space=free_space,
        regions=regions,
        class_names=RGBD_CLASSES,
        nav=nav,
        places=places,
        meta={
            "building": name or f"rgbd-{seed}",
            "seed": int(seed),
            "n_rooms": len(rooms),
            "rooms": {k: sum(r.kind == k for r in rooms) for k in kinds},
            "n_windows": int(n_windows),
            "corridor_length_m": round(length, 2),
            "area_m2": round(float(interior.area), 1),
            "walls": segments.reshape(-1, 4).round(3).tolist(),
        },
    )
    return Scene3D(
        boxes=boxes,
        cylinders=cyls,
        floor=floor,
        light=light,
        origin=origin,
        resolution=NAV_RES,
        ceiling=ceil,
        world=world,
        meta=dict(world.meta),
    )


def _box_outline(b: NDArray[np.float64]) -> list[list[float]]:
    cx, cy, hl, hw, a = b[:5]
    c, s = math.cos(a), math.sin(a)
    pts = [
        (cx + c * u - s * v, cy + s * u + c * v)
        for u, v in ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))
    ]
    return [[*pts[i], *pts[(i + 1) % 4]] for i in range(4)]


def _places(nav: Any, regions: list[Region], corridor_area: float) -> list[Place]:
    rows, cols = np.nonzero(nav.clearance >= 0.45)
    xy = nav.centre_of(np.column_stack([rows, cols]))
    out = []
    for reg in regions:
        if reg.name.startswith("gap-"):
            continue
        inside = shapely.contains_xy(reg.polygon, xy[:, 0], xy[:, 1])
        if not inside.any():
            continue
        cells = np.column_stack([rows[inside], cols[inside]])
        big = reg.label == "corridor"
        # the corridor: visited in several stretches, as often as about two rooms
        out.append(
            Place(
                reg.name,
                reg.label,
                cells,
                corridor_area / 30.0 if big else 1.0,
                area=big,
                waypoints=None,
            )
        )
    return out


def _floor_maps(
    shape: tuple[int, int],
    origin: tuple[float, float],
    rooms: list[_Room],
    width: float,
    length: float,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Floor material and light factor per cell (corridor lino, each room its kind's floor)."""
    h, w = shape
    xs = origin[0] + (np.arange(w) + 0.5) * NAV_RES
    ys = origin[1] + (np.arange(h) + 0.5) * NAV_RES
    gx, gy = np.meshgrid(xs, ys)
    floor = np.full(shape, _M["lino"], dtype=np.int64)
    light = np.full(shape, 0.8)
    for r in rooms:
        _, _, mat, lf = ROOM_KINDS[r.kind]
        if r.kind == "room" and mat == "parquet" and (int(r.x0 * 10) % 2):
            mat = "carpet"
        inside = (
            (gx >= r.x0 - 0.01) & (gx <= r.x1 + 0.01) & (gy >= r.y0 - 0.01) & (gy <= r.y1 + 0.01)
        )
        floor[inside] = _M[mat]
        light[inside] = lf
    return floor, light
