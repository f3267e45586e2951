"""Procedural floor plans: corridors, rooms with furniture, doors and halls -> PolygonWorld.

Geometry, in metres. Every corridor is a straight *spine* (origin, axis-aligned direction,
length, width). Rooms line its sides, separated from the corridor and from each other by walls
of ``WALL`` m; a door is a 0.8-1.2 m gap in the wall. The building interior is the union of
corridors, rooms, the hall and the door gaps; its boundary gives the walls. Furniture is placed
by rejection sampling so that every room stays reachable from its door: solid pieces (shelves,
cabinets, counters, machines) are boxes; tables and desks show only their legs to the laser
(small circles) but block the robot; chairs, bins, robots and pillars are circles.

Labels: corridors ``corridor``, rooms their kind's label, the hall ``hall``, and - when the
style has a doorway class - the region within ``DOORWAY_DEPTH`` m of a door opening on both
sides ``doorway`` (as in the Freiburg labelling).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from placelab.sim.errors import SimError
from placelab.sim.rooms import BuildingStyle, RoomKind, get_style
from placelab.sim.world import NavGrid, Place, PolygonWorld, Region, make_navgrid, rasterise_free

WALL = 0.15  #: wall thickness (m)
DOOR_LEAF_P = 0.85  #: probability that a door's open leaf stands in the room
WINDOW_P = 0.25  #: probability that a long outer wall has a window (transparent to the laser)
#: realism ``geometry``: door openings (m) and corridor widths (m). Corridors as measured on
#: the human-labelled maps (``benchmarks/measure_maps.py``; table in docs/simulator.md), doors
#: as the laser sees the narrowest passage of real door passes, which is narrower than the
#: labelled doorway (``benchmarks/bench_doorway.py --measure``; figures in docs/features.md).
FITTED_DOOR_WIDTH = (0.9, 1.3)
#: realism ``doors``: depth (m) of a door's jambs along the passage, wall included: door
#: frames, reveals of thick walls, cupboards beside the door. Real doorway scans show side
#: walls deeper than the bare ``WALL`` of the simulated doors before
#: (``benchmarks/bench_doorway.py --measure``; figures in docs/features.md).
REAL_JAMB_DEPTH = (0.15, 0.55)
#: realism ``geometry``: corridor widths (m), the Intel and FR52 labelled maps' p10-p90.
FITTED_CORRIDOR_WIDTH = (1.3, 3.2)
#: realism ``geometry``: width (m) of the hall style's main corridor. The FR101 labelled map's
#: corridors are 1.4 / 5.5 / 9.5 m wide (p10 / median / p90) where it opens into wide areas
#: its labels call corridor; this range runs from the pooled median to the pooled p90 of the
#: three labelled maps (``benchmarks/measure_maps.py``, docs/simulator.md). It was 2.6-4.0 m.
WIDE_CORRIDOR_WIDTH = (2.6, 7.5)
REAL_WINDOW_P = 0.5  #: the same with the realism part ``glass`` (real offices have many)
REAL_LEAF_DEG = 85.0  #: door leaves up to this far from perpendicular (realism ``doors``)
DOORWAY_DEPTH = 0.5  #: doorway region reaches this far from the opening on either side (m)
ROBOT_RADIUS = 0.25  #: the planner keeps this clearance from obstacles (m)
NAV_RES = 0.1  #: planning grid resolution (m)
_LAYOUT_ATTEMPTS = 8
AREA_PER_VISIT = 120.0  #: a corridor or hall is visited once per this many m^2 at scale 1
#: realism ``corridor_corners``: probability that a free end of the main corridor (one no
#: other corridor starts at) turns a corner into a further corridor, and that corridor's
#: length (m, times the building size). Real office corridors face a wall or a corner
#: within 2.5 m in 36-37 % of their labelled scans, the two-corridor plans' in 14-38 %
#: (median 22 %; ``benchmarks/bench_corners.py``, docs/simulator.md "Corridor corners").
CORNER_P = 0.75
CORNER_LENGTH = (6.0, 14.0)
CANONICAL_ORDER = ("corridor", "room", "doorway", "hall")


@dataclass
class _Spine:
    origin: np.ndarray
    d: np.ndarray  # unit direction
    length: float
    width: float

    @property
    def n(self) -> np.ndarray:
        return np.array([-self.d[1], self.d[0]])

    def pt(self, u: float, v: float) -> tuple[float, float]:
        p = self.origin + u * self.d + v * self.n
        return float(p[0]), float(p[1])

    def quad(self, u0: float, u1: float, v0: float, v1: float) -> Polygon:
        return Polygon([self.pt(u0, v0), self.pt(u1, v0), self.pt(u1, v1), self.pt(u0, v1)])

    def polygon(self) -> Polygon:
        return self.quad(0.0, self.length, -self.width / 2, self.width / 2)


@dataclass
class _Room:
    name: str
    kind: RoomKind
    polygon: Polygon
    spine: _Spine
    side: int
    u0: float
    u1: float
    depth0: float
    depth1: float
    door_u: float = math.nan
    door_w: float = 0.0
    furniture: list[Polygon] = field(default_factory=list)
    _shrunk: dict[float, Polygon] = field(default_factory=dict)

    def shrunk(self, d: float) -> Polygon:
        """The room polygon shrunk by ``d`` m (cached: furniture placement asks many times)."""
        if d not in self._shrunk:
            self._shrunk[d] = self.polygon.buffer(-d)
        return self._shrunk[d]


@dataclass
class _Plan:
    spines: list[_Spine] = field(default_factory=list)
    rooms: list[_Room] = field(default_factory=list)
    hall: Polygon | None = None
    connectors: list[tuple[Polygon, str]] = field(default_factory=list)  # gap, label
    doorways: list[Polygon] = field(default_factory=list)
    keepout: list[Polygon] = field(default_factory=list)
    solid: list[Polygon] = field(default_factory=list)  # casts as boxes, blocks the robot
    legs: list[tuple[float, float, float]] = field(default_factory=list)  # casts as circles only
    blocks: list[Polygon] = field(default_factory=list)  # blocks the robot only (table tops)
    circles: list[tuple[float, float, float]] = field(default_factory=list)  # casts and blocks
    furnished: list[_Room] = field(default_factory=list)  # furnished areas besides the rooms


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(lo_hi[0], lo_hi[1]))


# ----------------------------------------------------------------------------- layouts
def _layout(name: str, rng: np.random.Generator, size: float) -> tuple[list[_Spine], dict]:
    """Corridor spines of a layout, plus where a hall goes (if any)."""
    ex, ey = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    extra: dict = {}
    if name == "compact":
        la, wa = _u(rng, (20.0, 26.0)) * size, _u(rng, (1.8, 2.3))
        a = _Spine(np.array([0.0, 0.0]), ex, la, wa)
        ub = _u(rng, (0.35, 0.65)) * la
        b = _Spine(
            np.array([ub, wa / 2 - 0.01]), ey, _u(rng, (12.0, 15.0)) * size, _u(rng, (1.5, 2.0))
        )
        return [a, b], extra
    if name == "long":
        la, wa = _u(rng, (48.0, 56.0)) * size, _u(rng, (1.8, 2.4))
        a = _Spine(np.array([0.0, 0.0]), ex, la, wa)
        wb = _u(rng, (1.5, 2.0))
        b = _Spine(np.array([la - wb / 2, -wa / 2 + 0.01]), -ey, _u(rng, (5.0, 8.0)), wb)
        return [a, b], extra
    if name == "hall":
        la, wa = _u(rng, (34.0, 40.0)) * size, _u(rng, (2.6, 4.0))
        a = _Spine(np.array([0.0, 0.0]), ex, la, wa)
        ub = _u(rng, (0.15, 0.3)) * la
        b = _Spine(
            np.array([ub, -wa / 2 + 0.01]), -ey, _u(rng, (10.0, 14.0)) * size, _u(rng, (1.8, 2.2))
        )
        extra["hall"] = {
            "u": _u(rng, (0.5, 0.7)) * la,
            "width": _u(rng, (11.0, 14.0)),
            "depth": _u(rng, (9.0, 12.0)),
            "opening": _u(rng, (4.0, 7.0)),
        }
        return [a, b], extra
    if name == "cold":
        la, wa = _u(rng, (32.0, 38.0)) * size, _u(rng, (1.8, 2.4))
        a = _Spine(np.array([0.0, 0.0]), ex, la, wa)
        wb = _u(rng, (1.8, 2.2))
        b = _Spine(np.array([la - wb / 2, wa / 2 - 0.01]), ey, _u(rng, (12.0, 16.0)) * size, wb)
        return [a, b], extra
    raise SimError(f"unknown corridor layout {name!r}")


def _add_corners(
    spines: list[_Spine], layout: str, rng: np.random.Generator, size: float,
    width: tuple[float, float],
) -> None:  # fmt: skip
    """Realism ``corridor_corners``: at each free end of the main corridor ``spines[0]`` (no
    other corridor starts within 3 m of it) a corridor that turns the corner, with
    probability :data:`CORNER_P`: flush with the end, towards a random side (away from the
    hall in the ``hall`` layout, whose hall lies on the main corridor's left), ``width`` wide
    and :data:`CORNER_LENGTH` long. Appended to ``spines``; the widths must be final (the
    corner is placed by them)."""
    a = spines[0]
    free = [
        u_end
        for u_end in (0.0, a.length)
        if not any(abs(float(np.dot(sp.origin - a.origin, a.d)) - u_end) < 3.0 for sp in spines[1:])
    ]
    for u_end in free:
        if rng.random() >= CORNER_P:
            continue
        wc = _u(rng, width)
        side = -1.0 if layout == "hall" or rng.random() < 0.5 else 1.0
        u = wc / 2 if u_end == 0.0 else a.length - wc / 2
        origin = a.origin + u * a.d + side * (a.width / 2 - 0.01) * a.n
        spines.append(_Spine(origin, side * a.n, _u(rng, CORNER_LENGTH) * size, wc))


# ----------------------------------------------------------------------------- rooms
def _free_of(poly: Polygon, taken: list[Polygon], margin: float) -> bool:
    grown = poly.buffer(margin, join_style="mitre")
    return not any(grown.intersects(t) for t in taken)


def _add_hall(
    plan: _Plan, spine: _Spine, spec: dict, rng: np.random.Generator, kind: RoomKind | None
) -> None:
    e = spine.width / 2 + WALL
    u0 = spec["u"] - spec["width"] / 2
    u1 = spec["u"] + spec["width"] / 2
    d = spec["depth"]
    cut = _u(rng, (2.0, 4.0))  # a diagonal wall across one back corner
    pts = [spine.pt(u0, e), spine.pt(u1, e), spine.pt(u1, e + d - cut), spine.pt(u1 - cut, e + d)]
    pts.append(spine.pt(u0, e + d))
    hall = Polygon(pts)
    plan.hall = hall
    ou = _u(rng, (u0 + spec["opening"] / 2 + 0.5, u1 - spec["opening"] / 2 - 0.5))
    gap = spine.quad(
        ou - spec["opening"] / 2, ou + spec["opening"] / 2, spine.width / 2 - 0.01, e + 0.01
    )
    plan.connectors.append((gap, "hall"))
    # pillars on a loose grid; tables, benches, shelves... from the style's hall kind
    for fx in (0.3, 0.7):
        for fy in (0.35, 0.7):
            if rng.random() < 0.6:
                c = spine.pt(u0 + fx * spec["width"], e + fy * d)
                plan.circles.append((c[0], c[1], _u(rng, (0.15, 0.3))))
    plan.keepout.append(gap.buffer(1.5))
    if kind is not None:
        plan.furnished.append(
            _Room("hall", kind, hall, spine, 1, u0, u1, d - cut, d - cut, ou, spec["opening"])
        )


def _place_rooms(
    plan: _Plan, style: BuildingStyle, rng: np.random.Generator, taken: list[Polygon]
) -> None:
    kinds = [k for k, _ in style.kinds]
    w = np.array([wt for _, wt in style.kinds], dtype=np.float64)
    w /= w.sum()
    required = [style.required[i] for i in rng.permutation(len(style.required))]
    k = 0
    for si, spine in enumerate(plan.spines):
        for side in (1, -1):
            e = spine.width / 2 + WALL
            u = WALL + (0.0 if si == 0 else _u(rng, (0.0, 1.0)))
            while u < spine.length - 2.0:
                kind = required.pop(0) if required else kinds[int(rng.choice(len(kinds), p=w))]
                width = _u(rng, kind.width)
                u1 = min(u + width, spine.length)
                if u1 - u < kind.width[0] * 0.8:
                    if kind in style.required:
                        required.insert(0, kind)
                    break
                d0 = _u(rng, kind.depth)
                d1 = d0 + (_u(rng, (-1.2, 1.2)) if rng.random() < kind.skew else 0.0)
                room = None
                for shrink in (1.0, 0.8, 0.65):
                    a, b = d0 * shrink, max(d1 * shrink, 2.0)
                    poly = Polygon(
                        [
                            spine.pt(u, side * e),
                            spine.pt(u1, side * e),
                            spine.pt(u1, side * (e + b)),
                            spine.pt(u, side * (e + a)),
                        ]
                    )
                    if not poly.is_valid:
                        poly = poly.buffer(0)
                    if min(a, b) >= 2.0 and _free_of(poly, taken, WALL * 0.9):
                        room = _Room(f"room-{k}", kind, poly, spine, side, u, u1, a, b)
                        break
                if room is None:
                    if kind in style.required:
                        required.insert(0, kind)
                    u += 1.0
                    continue
                taken.append(room.polygon)
                plan.rooms.append(room)
                k += 1
                u = u1 + WALL
    if required:
        raise SimError(
            f"building style {style.name!r}: no space for the room kinds "
            f"{[r.name for r in required]}; use a larger size"
        )


def _add_door(
    plan: _Plan,
    room: _Room,
    style: BuildingStyle,
    rng: np.random.Generator,
    max_leaf_deg: float = 25.0,
    door_width: tuple[float, float] | None = None,
    jamb_rng: np.random.Generator | None = None,
) -> None:
    sp, s = room.spine, room.side
    e = sp.width / 2 + WALL
    inner = room.u1 - room.u0
    if room.kind.open_front:
        wd = max(inner - 0.6, min(1.5, inner - 0.2))
        c = 0.5 * (room.u0 + room.u1)
    else:
        wd = min(_u(rng, door_width or room.kind.door), inner - 0.6)
        c = _u(rng, (room.u0 + 0.3 + wd / 2, room.u1 - 0.3 - wd / 2))
    room.door_u, room.door_w = c, wd
    v_in, v_out = s * (sp.width / 2 - 0.01), s * (e + 0.01)
    gap = sp.quad(c - wd / 2, c + wd / 2, min(v_in, v_out), max(v_in, v_out))
    plan.connectors.append((gap, room.kind.label))
    k0, k1 = sorted((s * (sp.width / 2 - 1.0), s * (e + 1.1)))
    plan.keepout.append(sp.quad(c - wd / 2 - 0.3, c + wd / 2 + 0.3, k0, k1))
    if style.doorway_label and not room.kind.open_front:
        a, b = s * (sp.width / 2 - DOORWAY_DEPTH), s * (e + DOORWAY_DEPTH)
        plan.doorways.append(sp.quad(c - wd / 2, c + wd / 2, min(a, b), max(a, b)))
    extra = 0.0  # how far the jambs reach into the room beyond the wall (m)
    if jamb_rng is not None and not room.kind.open_front:
        # deep jambs: a block on each side of the opening, from the wall's room face into
        # the room (the frame and reveal of a real door); a stream of its own, so the rest
        # of the plan draws what it drew before
        extra = _u(jamb_rng, REAL_JAMB_DEPTH) - WALL
        if extra > 0.01:
            for side in (-1.0, 1.0):
                edge, width = c + side * wd / 2, _u(jamb_rng, (0.1, 0.3))
                u0, u1 = sorted((edge, edge + side * width))
                v0, v1 = sorted((s * e, s * (e + extra)))
                jamb = sp.quad(u0, u1, v0, v1)
                plan.solid.append(jamb)
                room.furniture.append(jamb)
        else:
            extra = 0.0
    if not room.kind.open_front and rng.random() < DOOR_LEAF_P:
        # the open door leaf: hinged at one edge of the opening (at the jamb's room end),
        # swung into the room, about perpendicular to the wall and never into the opening
        side = 1.0 if rng.random() < 0.5 else -1.0
        hinge = np.array(sp.pt(c + side * wd / 2, s * (e + extra + 0.02)))
        phi = math.radians(_u(rng, (0.0, max_leaf_deg)))
        into = s * sp.n * math.cos(phi) + side * sp.d * math.sin(phi)
        mid = hinge + into * (wd / 2) + side * sp.d * 0.03
        leaf = _rect(
            float(mid[0]), float(mid[1]), 0.04, wd, math.atan2(into[1], into[0]) - math.pi / 2
        )
        plan.solid.append(leaf)
        room.furniture.append(leaf)


def _add_internal_doors(plan: _Plan, style: BuildingStyle, rng: np.random.Generator) -> None:
    """Wall openings between neighbouring rooms on the same corridor side."""
    for r1, r2 in zip(plan.rooms, plan.rooms[1:], strict=False):
        if r1.spine is not r2.spine or r1.side != r2.side or abs(r2.u0 - r1.u1 - WALL) > 1e-6:
            continue
        if rng.random() > 0.2 or r1.kind.open_front or r2.kind.open_front:
            continue
        sp, s = r1.spine, r1.side
        e = sp.width / 2 + WALL
        depth = min(r1.depth0, r1.depth1, r2.depth0, r2.depth1)
        wd = _u(rng, (0.8, 1.0))
        if depth < wd + 2.5:
            continue
        b = _u(rng, (1.5 + wd / 2, depth - 0.3 - wd / 2))
        v0, v1 = s * (e + b - wd / 2), s * (e + b + wd / 2)
        lo, hi = min(v0, v1), max(v0, v1)
        plan.connectors.append((sp.quad(r1.u1 - 0.01, r2.u0 + 0.01, lo, hi), r1.kind.label))
        plan.keepout.append(sp.quad(r1.u1 - 1.0, r2.u0 + 1.0, lo - 0.3, hi + 0.3))
        if style.doorway_label:
            plan.doorways.append(sp.quad(r1.u1 - DOORWAY_DEPTH, r2.u0 + DOORWAY_DEPTH, lo, hi))


# ----------------------------------------------------------------------------- furniture
def _rect(cx: float, cy: float, w: float, h: float, angle: float) -> Polygon:
    r = box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
    return affinity.rotate(r, angle, origin=(cx, cy), use_radians=True)


def _legs(poly: Polygon, r: float = 0.025) -> list[tuple[float, float, float]]:
    inset = poly.buffer(-0.05, join_style="mitre")
    pts = list(inset.exterior.coords)[:-1] if not inset.is_empty else []
    return [(float(x), float(y), r) for x, y in pts]


def _wall_frame(room: _Room, rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray]:
    """A point on a random wall of the room, the wall direction (rad) and the inward normal."""
    sp, s = room.spine, room.side
    e = sp.width / 2 + WALL
    depth = min(room.depth0, room.depth1)
    choice = rng.integers(4)
    if choice == 0:  # side wall at u0
        p = np.array(sp.pt(room.u0, s * (e + _u(rng, (0.5, depth - 0.5)))))
        inward = sp.d
    elif choice == 1:  # side wall at u1
        p = np.array(sp.pt(room.u1, s * (e + _u(rng, (0.5, depth - 0.5)))))
        inward = -sp.d
    elif choice == 2:  # back wall (the nearer end when it is slanted)
        p = np.array(sp.pt(_u(rng, (room.u0 + 0.5, room.u1 - 0.5)), s * (e + depth)))
        inward = -s * sp.n
    else:  # corridor wall
        p = np.array(sp.pt(_u(rng, (room.u0 + 0.5, room.u1 - 0.5)), s * e))
        inward = s * sp.n
    along = math.atan2(inward[0], -inward[1])
    return p, along, inward


def _try_piece(
    plan: _Plan, room: _Room, item: str, rng: np.random.Generator, door_pt: tuple[float, float]
) -> bool:
    """Place one piece of furniture; False when no valid spot was found."""
    solid: list[Polygon] = []
    block: list[Polygon] = []
    legs: list[tuple[float, float, float]] = []
    circles: list[tuple[float, float, float]] = []
    against = {
        "desk": ((1.2, 1.8), (0.6, 0.8)),
        "shelf": ((0.8, 2.0), (0.3, 0.45)),
        "cabinet": ((0.4, 1.0), (0.4, 0.6)),
        "counter": ((1.5, 3.2), (0.6, 0.65)),
        "printer": ((0.5, 0.9), (0.5, 0.7)),
        "stalls": ((1.8, 3.0), (1.3, 1.5)),
    }
    if item in against:
        wr, dr = against[item]
        p, ang, inward = _wall_frame(room, rng)
        w, dp = _u(rng, wr), _u(rng, dr)
        c = p + inward * (dp / 2 + 0.03)
        fp = _rect(float(c[0]), float(c[1]), w, dp, ang)
        if item == "desk":
            block.append(fp)
            legs.extend(_legs(fp))
        elif item == "stalls":
            block.append(fp)
            # partitions every ~0.9 m, perpendicular to the wall, plus the front row of doors
            n = max(int(w / 0.9), 1)
            t = np.array([math.cos(ang), math.sin(ang)])
            for k in range(n + 1):
                q = p + t * (-w / 2 + k * w / n) + inward * (dp / 2 + 0.03)
                solid.append(_rect(float(q[0]), float(q[1]), 0.05, dp, ang))
        else:
            solid.append(fp)
    elif item in ("table", "machine"):
        b = room.shrunk(1.0)
        if b.is_empty:
            return False
        x0, y0, x1, y1 = b.bounds
        cx, cy = _u(rng, (x0, x1)), _u(rng, (y0, y1))
        ang = math.atan2(room.spine.d[1], room.spine.d[0]) + float(rng.normal(0.0, 0.25))
        if item == "table":
            fp = _rect(cx, cy, _u(rng, (1.2, 2.4)), _u(rng, (0.8, 1.2)), ang)
            block.append(fp)
            legs.extend(_legs(fp, 0.03))
        else:
            fp = _rect(cx, cy, _u(rng, (0.6, 1.5)), _u(rng, (0.6, 1.2)), ang)
            solid.append(fp)
    elif item in ("chair", "bin", "robot"):
        r = {"chair": (0.06, 0.1), "bin": (0.12, 0.18), "robot": (0.2, 0.3)}[item]
        b = room.shrunk(0.35)
        if b.is_empty:
            return False
        x0, y0, x1, y1 = b.bounds
        cx, cy = _u(rng, (x0, x1)), _u(rng, (y0, y1))
        circles.append((cx, cy, _u(rng, r)))
        fp = Point(cx, cy).buffer(circles[-1][2] + (0.25 if item == "chair" else 0.0))
    else:
        raise SimError(f"unknown furniture item {item!r}")

    foot = shapely.unary_union([*solid, *block, fp])
    if not room.shrunk(0.01).contains(foot):
        return False
    if any(foot.intersects(k) for k in plan.keepout):
        return False
    if any(shapely.dwithin(foot, f, 0.1) for f in room.furniture):
        return False
    # the room must stay reachable: the free part (robot-sized) around the door stays large
    nav0 = room.shrunk(ROBOT_RADIUS)
    blocked = shapely.unary_union([*room.furniture, foot]).buffer(ROBOT_RADIUS)
    nav = nav0.difference(blocked)
    parts = list(getattr(nav, "geoms", [nav]))
    best = max(parts, key=lambda g: g.area) if parts else None
    if best is None or best.area < 0.45 * nav0.area or best.distance(Point(door_pt)) > 0.6:
        return False
    room.furniture.append(foot)  # type: ignore[arg-type]  # a union of polygons
    plan.solid.extend(solid)
    plan.blocks.extend(block)
    plan.legs.extend(legs)
    plan.circles.extend(circles)
    return True


def _furnish(plan: _Plan, rng: np.random.Generator) -> None:
    for room in [*plan.rooms, *plan.furnished]:
        sp, s = room.spine, room.side
        door_pt = sp.pt(room.door_u, s * (sp.width / 2 + WALL + 0.4))
        for spec in room.kind.furniture:
            n = int(rng.integers(spec.count[0], spec.count[1] + 1))
            for _ in range(n):
                for _attempt in range(12):
                    if _try_piece(plan, room, spec.item, rng, door_pt):
                        break


def _corridor_clutter(plan: _Plan, rng: np.random.Generator) -> None:
    """Cabinets, bins and radiators along the corridor walls, away from doors."""
    for sp in plan.spines:
        n = int(rng.poisson(sp.length / 8.0))
        for _ in range(n):
            u = _u(rng, (1.0, sp.length - 1.0))
            side = 1 if rng.random() < 0.5 else -1
            if sp.width < 1.9:
                continue
            if rng.random() < 0.5:
                dp, w = _u(rng, (0.3, 0.45)), _u(rng, (0.5, 1.2))
                v = side * (sp.width / 2 - 0.02 - dp / 2)
                c = sp.pt(u, v)
                fp = _rect(c[0], c[1], w, dp, math.atan2(sp.d[1], sp.d[0]))
                if any(fp.buffer(0.3).intersects(k) for k in plan.keepout):
                    continue
                plan.solid.append(fp)
            else:
                r = _u(rng, (0.12, 0.2))
                c = sp.pt(u, side * (sp.width / 2 - 0.05 - r))
                if any(Point(c).buffer(r + 0.3).intersects(k) for k in plan.keepout):
                    continue
                plan.circles.append((c[0], c[1], r))


# ----------------------------------------------------------------------------- assembly
def _segments_of(geom) -> list[tuple[float, float, float, float]]:
    out: list[tuple[float, float, float, float]] = []
    polys = list(getattr(geom, "geoms", [geom]))
    for p in polys:
        if p.is_empty:
            continue
        for ring in [p.exterior, *p.interiors]:
            c = np.asarray(ring.coords)
            for a, b in itertools.pairwise(c):
                if np.hypot(*(b - a)) > 1e-9:
                    out.append((float(a[0]), float(a[1]), float(b[0]), float(b[1])))
    return out


def _windows(
    outline: list[tuple[float, float, float, float]],
    rng: np.random.Generator,
    p_window: float = WINDOW_P,
) -> tuple[list[tuple[float, float, float, float]], int]:
    """The building outline as the laser sees it: some long outer walls get a window (glass
    the beams pass through, so they read max range as in real logs), 1-2.5 m wide."""
    out: list[tuple[float, float, float, float]] = []
    n = 0
    for x0, y0, x1, y1 in outline:
        length = math.hypot(x1 - x0, y1 - y0)
        if length < 3.0 or rng.random() >= p_window:
            out.append((x0, y0, x1, y1))
            continue
        w = _u(rng, (1.0, min(2.5, length - 1.5)))
        a = _u(rng, (0.75, length - 0.75 - w)) / length
        b = a + w / length
        out.append((x0, y0, x0 + a * (x1 - x0), y0 + a * (y1 - y0)))
        out.append((x0 + b * (x1 - x0), y0 + b * (y1 - y0), x1, y1))
        n += 1
    return out, n


def _circle_outline(c: tuple[float, float, float], n: int = 10) -> list[list[float]]:
    t = np.linspace(0, 2 * np.pi, n + 1)
    x = c[0] + c[2] * np.cos(t)
    y = c[1] + c[2] * np.sin(t)
    return [[x[i], y[i], x[i + 1], y[i + 1]] for i in range(n)]


def generate_building(
    style: str | BuildingStyle,
    *,
    seed: int = 0,
    size: float = 1.0,
    name: str | None = None,
    doors: bool = True,
    glass: bool = True,
    geometry: bool = True,
    open_halls: bool = False,
    corners: bool = False,
) -> PolygonWorld:
    """Generate a building of ``style``, deterministically from ``seed``.

    Parameters
    ----------
    style : str or BuildingStyle
        A style name of :data:`~placelab.sim.rooms.STYLES` (or an alias) or a style.
    seed : int, default=0
        Random seed of the floor plan.
    size : float, default=1.0
        Scale of the corridor lengths (1 = the default, FR-like proportions).
    name : str or None, default=None
        Building name recorded in ``meta``.
    doors : bool, default=True
        Door leaves at any angle up to flat against the wall (``REAL_LEAF_DEG``) and
        jambs ``REAL_JAMB_DEPTH`` deep along the passage; False: leaves within 25 deg of
        perpendicular and bare ``WALL``-thick jambs (the clean simulator).
    glass : bool, default=True
        Windows in ``REAL_WINDOW_P`` of the long outer walls; False: ``WINDOW_P``.
    geometry : bool, default=True
        Corridor widths from ``FITTED_CORRIDOR_WIDTH`` (the hall style's main corridor
        from ``WIDE_CORRIDOR_WIDTH``) and door widths from ``FITTED_DOOR_WIDTH``, measured
        on the real labelled maps; False: the style's own ranges.
    open_halls : bool, default=False
        The hall keeps its pillars but gets none of the style's hall furniture (realism
        ``open_halls``); False: furnished from the style's ``hall_kind``.
    corners : bool, default=False
        Corridors that turn the corner at the main corridor's free ends (realism
        ``corridor_corners``, :data:`CORNER_P`); False: the layout's corridors only.
    """
    st = get_style(style) if isinstance(style, str) else style
    if not (0.5 <= size <= 4.0):
        raise SimError(f"building size must be in [0.5, 4], got {size!r}")
    rng = np.random.default_rng([int(seed), 7919])
    for attempt in range(_LAYOUT_ATTEMPTS):
        # a layout too small for the style's required room kinds is drawn again (from the
        # same random stream, so the result stays a function of the seed)
        plan = _Plan()
        plan.spines, extra = _layout(st.layout, rng, size)
        if geometry:
            main = plan.spines[0]
            # the hall style's main corridor is as wide as FR101's; the others as Intel's, FR52's
            wide = WIDE_CORRIDOR_WIDTH if st.layout == "hall" else FITTED_CORRIDOR_WIDTH
            w_old, main.width = main.width, _u(rng, wide)
            for sp in plan.spines[1:]:  # branches start at the main corridor's edge
                sp.origin = sp.origin + sp.d * (main.width - w_old) / 2
            for sp in plan.spines[1:]:
                sp.width = _u(rng, FITTED_CORRIDOR_WIDTH)
        if corners:  # its own stream: the layout's draws above stay those without it
            _add_corners(
                plan.spines, st.layout, np.random.default_rng([int(seed), 7919, 43, attempt]),
                size, FITTED_CORRIDOR_WIDTH if geometry else (1.5, 2.2),
            )  # fmt: skip
        taken: list[Polygon] = [sp.polygon() for sp in plan.spines]
        if "hall" in extra:
            _add_hall(
                plan, plan.spines[0], extra["hall"], rng, None if open_halls else st.hall_kind
            )
            assert plan.hall is not None
            taken.append(plan.hall)
        try:
            _place_rooms(plan, st, rng, taken)
            break
        except SimError:
            if attempt == _LAYOUT_ATTEMPTS - 1:
                raise
    jamb_rng = np.random.default_rng([int(seed), 7919, 25]) if doors else None
    for room in plan.rooms:
        _add_door(
            plan,
            room,
            st,
            rng,
            REAL_LEAF_DEG if doors else 25.0,
            FITTED_DOOR_WIDTH if geometry else None,
            jamb_rng,
        )
    _add_internal_doors(plan, st, rng)
    _furnish(plan, rng)
    _corridor_clutter(plan, rng)

    corridors = shapely.unary_union([sp.polygon() for sp in plan.spines])
    parts = [corridors, *(r.polygon for r in plan.rooms), *(g for g, _ in plan.connectors)]
    if plan.hall is not None:
        parts.append(plan.hall)
    interior = shapely.unary_union(parts)
    if interior.geom_type != "Polygon":
        raise SimError(f"building {st.name!r} seed {seed}: interior is not connected")
    solid = shapely.unary_union(plan.solid) if plan.solid else Polygon()
    blocks = shapely.unary_union(plan.blocks) if plan.blocks else Polygon()
    free_space = interior.difference(solid).difference(blocks)
    outline = _segments_of(shapely.Polygon(interior.exterior))  # type: ignore[attr-defined]
    inner_rings = _segments_of(interior)[len(outline) :]
    outline_cast, n_windows = _windows(outline, rng, REAL_WINDOW_P if glass else WINDOW_P)
    walls_all = np.array(outline + inner_rings + _segments_of(solid), dtype=np.float64)
    segments = np.array(outline_cast + inner_rings + _segments_of(solid), dtype=np.float64).reshape(
        -1, 4
    )
    all_circles = plan.legs + plan.circles
    circles = np.array(all_circles, dtype=np.float64).reshape(-1, 3)
    blocking = np.array(plan.circles, dtype=np.float64).reshape(-1, 3)

    # regions: later entries win (doorways last)
    regions = [
        Region(f"corridor-{i}", "corridor", sp.polygon()) for i, sp in enumerate(plan.spines)
    ]
    if plan.hall is not None:
        regions.append(Region("hall", st.hall_label, plan.hall))
    regions += [Region(r.name, r.kind.label, r.polygon) for r in plan.rooms]
    regions += [Region(f"gap-{i}", lab, g) for i, (g, lab) in enumerate(plan.connectors)]
    if st.doorway_label:
        regions += [
            Region(f"doorway-{i}", st.doorway_label, d) for i, d in enumerate(plan.doorways)
        ]
    labels_present = {r.label for r in regions}
    order = [c for c in CANONICAL_ORDER if c in labels_present]
    order += sorted(labels_present - set(order))

    nav_free, origin = rasterise_free(free_space, blocking, interior.bounds, NAV_RES)
    nav = make_navgrid(nav_free, origin, NAV_RES)
    places = _places(nav, plan, regions)
    walls = walls_all.tolist() + [
        s for c in plan.circles if c[2] >= 0.1 for s in _circle_outline(c)
    ]
    meta = {
        "building": name or f"{st.name}-{seed}",
        "style": st.name,
        "seed": int(seed),
        "size": float(size),
        "n_rooms": len(plan.rooms),
        "n_windows": n_windows,
        "area_m2": round(float(interior.area), 1),
        "bounds": [round(float(b), 3) for b in interior.bounds],
        "walls": walls,
    }
    return PolygonWorld(
        segments=segments,
        circles=circles,
        free_space=free_space,
        regions=regions,
        class_names=tuple(order),
        nav=nav,
        places=places,
        meta=meta,
    )


def _places(nav: NavGrid, plan: _Plan, regions: list[Region]) -> list[Place]:
    """Places the planner visits: rooms, the hall, and stretches of corridor."""
    rows, cols = np.nonzero(nav.clearance >= ROBOT_RADIUS + 0.15)
    xy = nav.centre_of(np.column_stack([rows, cols]))
    out: list[Place] = []
    for reg in regions:
        if reg.name.startswith(("gap-", "doorway-")):
            continue
        inside = shapely.contains_xy(reg.polygon, xy[:, 0], xy[:, 1])
        if not inside.any():
            continue
        big = reg.name.startswith(("corridor", "hall"))
        weight = float(reg.polygon.area) / AREA_PER_VISIT if big else 1.0
        cells = np.column_stack([rows[inside], cols[inside]])
        hall = reg.name == "hall"
        out.append(
            Place(reg.name, reg.label, cells, weight, area=big, waypoints=5.0 if hall else None)
        )
    return out
