"""Trajectories: routes through a world's places, planned on its free-space grid.

A run visits a random selection of places (rooms, the hall, stretches of corridor) in a
random, roughly nearest-first order, with one or more waypoints inside each. Consecutive
waypoints are joined by A* on the planning grid (8-connected; cells closer than
``min_clearance`` to an obstacle are forbidden and cells near obstacles cost more, so the
robot keeps to the middle of corridors and door openings). The grid path is smoothed, the
heading follows the direction of travel (smoothed), and the robot moves at a speed that drifts
between ``speed`` bounds; a scan is taken every ``scan_period`` seconds, i.e. every 0.1-0.25 m
of travel at the default speeds.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d

from placelab.sim.errors import SimError
from placelab.sim.world import NavGrid, Place, World


@dataclass(frozen=True)
class DriveConfig:
    """How the robot drives.

    Parameters
    ----------
    speed : tuple[float, float], default=(0.3, 0.8)
        (min, max) speed (m/s); the speed drifts smoothly between them.
    scan_period : float, default=0.3
        Time between scans (s).
    min_clearance : float, default=0.25
        Smallest distance to an obstacle the planner accepts (m).
    visit_fraction : float, default=0.65
        Fraction of the rooms visited per run at scale 1.
    waypoints : float, default=5.0
        Mean number of waypoints inside a visited room.
    """

    speed: tuple[float, float] = (0.3, 0.8)
    scan_period: float = 0.3
    min_clearance: float = 0.25
    visit_fraction: float = 0.65
    waypoints: float = 5.0


#: Metres from a real robot's poses within which :class:`NearPath` keeps a run's waypoints:
#: about a robot's width either side of its path, chosen before any run was scored.
NEAR_PATH_M = 1.0


@dataclass(frozen=True, eq=False)
class NearPath:
    """Where a run's waypoints may lie: within ``radius`` of the poses a real robot took.

    A map built from a log also holds what its laser only saw: free space through windows and
    the rooms it only looked into. Runs through such a map drive there as readily as along the
    corridors the robot used, so a share of the simulated scans come from where the robot never
    went (up to 40 % of them on the labelled logs' own maps; docs/simulator.md, "Map runs").
    With a ``NearPath`` every waypoint lies near the real path; the path between two
    waypoints is still planned through the whole map.

    Parameters
    ----------
    xy : ndarray of shape (N, 2)
        The real robot's positions (m), in the world's frame (a map built from the same log
        is in it).
    radius : float, default=NEAR_PATH_M
        How far from them a waypoint may lie (m, > 0).
    source : str, default=""
        Where the poses came from (a log's path), for messages.
    """

    xy: NDArray[np.float64]
    radius: float = NEAR_PATH_M
    source: str = ""

    def __post_init__(self) -> None:
        xy = np.asarray(self.xy, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) == 0:
            raise SimError(f"near path: expected positions of shape (N, 2), N >= 1, got {xy.shape}")
        if not np.isfinite(xy).all():
            raise SimError(f"near path: {int((~np.isfinite(xy)).any(axis=1).sum())} position(s) "
                           f"are not finite")  # fmt: skip
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise SimError(f"near path: radius must be > 0 m, got {self.radius!r}")
        object.__setattr__(self, "xy", xy)

    def _cells(
        self, nav: NavGrid
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """Row and column of each position on ``nav``, and whether it lies on the grid."""
        h, w = nav.free.shape
        col = np.floor((self.xy[:, 0] - nav.origin[0]) / nav.resolution).astype(np.int64)
        row = np.floor((self.xy[:, 1] - nav.origin[1]) / nav.resolution).astype(np.int64)
        return row, col, (row >= 0) & (row < h) & (col >= 0) & (col < w)

    def mask(self, nav: NavGrid) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``nav`` within :attr:`radius` of a cell that holds a position,
        centre to centre (positions outside the grid mark nothing)."""
        from scipy import ndimage

        row, col, inside = self._cells(nav)
        if not inside.any():
            return np.zeros(nav.free.shape, dtype=bool)
        away = np.ones(nav.free.shape, dtype=bool)
        away[row[inside], col[inside]] = False
        return np.asarray(ndimage.distance_transform_edt(away) * nav.resolution <= self.radius)

    def share_on_free(self, nav: NavGrid) -> float:
        """Fraction of the positions within :attr:`radius` of a free cell of ``nav``: near 1 for
        a log in its own map's frame, low when the frames differ."""
        from scipy import ndimage

        row, col, inside = self._cells(nav)
        dist = ndimage.distance_transform_edt(~np.asarray(nav.free, dtype=bool)) * nav.resolution
        near = np.zeros(len(self.xy), dtype=bool)
        near[inside] = dist[row[inside], col[inside]] <= self.radius
        return float(near.mean())


@nb.njit(cache=True)
def _astar(cost, sr, sc, gr, gc):  # pragma: no cover - numba
    h, w = cost.shape
    g = np.full(h * w, np.inf)
    parent = np.full(h * w, -1, dtype=np.int64)
    closed = np.zeros(h * w, dtype=np.bool_)
    start = sr * w + sc
    goal = gr * w + gc
    g[start] = 0.0
    heap = [(0.0, start)]
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    dl = np.array(
        [math.sqrt(2.0), 1.0, math.sqrt(2.0), 1.0, 1.0, math.sqrt(2.0), 1.0, math.sqrt(2.0)]
    )
    while len(heap) > 0:
        _, cur = heapq.heappop(heap)
        if closed[cur]:
            continue
        if cur == goal:
            break
        closed[cur] = True
        r = cur // w
        c = cur % w
        for k in range(8):
            nr = r + dr[k]
            nc = c + dc[k]
            if nr < 0 or nc < 0 or nr >= h or nc >= w:
                continue
            cn = cost[nr, nc]
            if not np.isfinite(cn):
                continue
            nid = nr * w + nc
            if closed[nid]:
                continue
            ng = g[cur] + dl[k] * 0.5 * (cost[r, c] + cn)
            if ng < g[nid]:
                g[nid] = ng
                parent[nid] = cur
                dy = abs(nr - gr)
                dx = abs(nc - gc)
                hh = max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy)
                heapq.heappush(heap, (ng + hh, nid))
    if not np.isfinite(g[goal]):
        return np.zeros((0, 2), dtype=np.int64)
    n = 0
    cur = goal
    while cur != -1:
        n += 1
        cur = parent[cur]
    out = np.empty((n, 2), dtype=np.int64)
    cur = goal
    for i in range(n - 1, -1, -1):
        out[i, 0] = cur // w
        out[i, 1] = cur % w
        cur = parent[cur]
    return out


def cost_grid(nav: NavGrid, min_clearance: float) -> NDArray[np.float64]:
    """Per-cell travel cost: inf closer than ``min_clearance`` to obstacles, higher near them."""
    c = nav.clearance
    cost = 1.0 + 4.0 * np.clip(1.0 - c / 1.2, 0.0, 1.0) ** 2
    cost[c < min_clearance] = np.inf
    return cost


def plan_path(
    nav: NavGrid, cost: NDArray[np.float64], a: NDArray[np.int64], b: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Grid cells ``(K, 2)`` (row, col) of the cheapest path from cell ``a`` to cell ``b``."""
    path = _astar(cost, int(a[0]), int(a[1]), int(b[0]), int(b[1]))
    if len(path) == 0:
        raise SimError(f"trajectory: no path from cell {tuple(a)} to cell {tuple(b)}")
    return path


def _drivable(cost: NDArray[np.float64], places: list[Place]) -> NDArray[np.bool_]:
    """The cells the robot can reach: of the 8-connected areas of finite ``cost`` (the planner's
    moves), the one that holds the most cells of ``places``.

    Not the area around some cell of the largest place: in a map built from a log, unseen
    cells and furniture specks cut small pockets out of the free space, and a large corridor
    has cells in many of them; starting in one confined every run to a pocket of a few
    decimetres (the FR101 log's own map: 78 scans a run)."""
    from scipy import ndimage

    lab, n = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3)))
    in_place = np.zeros(cost.shape, dtype=bool)
    for p in places:
        in_place[p.cells[:, 0], p.cells[:, 1]] = True
    counts = np.bincount(lab[in_place], minlength=n + 1)
    counts[0] = 0  # blocked cells
    return np.asarray(lab == int(np.argmax(counts)), dtype=bool)


def _pick_rooms(rooms: list[Place], k: int, rng: np.random.Generator) -> list[Place]:
    """``k`` distinct rooms, at least one of every class first (so no class goes missing)."""
    if not rooms:
        return []
    order = [int(i) for i in rng.permutation(len(rooms))]
    first: dict[str, int] = {}
    for i in order:
        first.setdefault(rooms[i].label, i)
    picked = list(first.values())
    picked += [i for i in order if i not in picked][: max(k - len(picked), 0)]
    return [rooms[i] for i in picked]


def _tour(
    world: World, visits: list[Place], rng: np.random.Generator, after: Place | None
) -> list[Place]:
    """``visits`` in a nearest-first order with noise, from a random start (or from ``after``),
    so that every run and round visits the places in its own order."""
    if not visits:
        return []
    centres = np.array([world.nav.centre_of(p.cells).mean(axis=0) for p in visits])
    if after is None:
        order = [int(rng.integers(len(visits)))]
    else:
        c0 = world.nav.centre_of(after.cells).mean(axis=0)
        d0 = np.hypot(*(centres - c0).T) * rng.uniform(0.5, 1.5, len(visits))
        order = [int(np.argmin(d0))]
    left = set(range(len(visits))) - set(order)
    while left:
        cur = centres[order[-1]]
        cand = np.array(sorted(left))
        d = np.hypot(*(centres[cand] - cur).T) * rng.uniform(0.5, 1.5, len(cand))
        nxt = int(cand[int(np.argmin(d))])
        order.append(nxt)
        left.remove(nxt)
    return [visits[i] for i in order]


def _route(
    world: World, rng: np.random.Generator, cfg: DriveConfig, scale: float, cost: NDArray,
    near: NearPath | None = None,
) -> list[NDArray[np.int64]]:
    """Waypoint cells of one run, in visiting order (with ``near``, only cells near its
    path)."""
    ok = np.isfinite(cost)
    places = [p for p in world.places if ok[p.cells[:, 0], p.cells[:, 1]].any()]
    if not places:
        raise SimError("trajectory: no place with enough clearance to drive to")
    # keep only what is reachable in the main drivable area
    reach = _drivable(cost, places)
    if near is not None:
        reach &= near.mask(world.nav)
        if not reach.any():
            raise SimError(
                f"trajectory: no drivable cell lies within {near.radius:g} m of the "
                f"{len(near.xy)} poses of {near.source or 'the near path'}; are they in the "
                f"map's frame?"
            )
    places = [p for p in places if reach[p.cells[:, 0], p.cells[:, 1]].any()]
    rooms = [p for p in places if not p.area]
    big = [p for p in places if p.area]
    # one round = one tour over a random selection of rooms plus the open areas; a larger
    # scale drives more rounds (the last one partial), each in its own order
    visits: list[Place] = []
    rounds = max(math.ceil(scale - 1e-9), 1)
    for r in range(rounds):
        part = min(scale - r, 1.0)
        k = min(max(1, round(part * cfg.visit_fraction * len(rooms))), len(rooms))
        tour = _pick_rooms(rooms, k, rng)
        for p in big:  # corridors and the hall: visited in proportion to their size
            tour += [p] * max(1, round(part * p.weight * rng.uniform(0.6, 1.2)))
        visits += _tour(world, tour, rng, visits[-1] if visits else None)
    wps: list[NDArray[np.int64]] = []
    for p in visits:
        good = p.cells[ok[p.cells[:, 0], p.cells[:, 1]] & reach[p.cells[:, 0], p.cells[:, 1]]]
        mean = p.waypoints if p.waypoints is not None else (1.0 if p.area else cfg.waypoints)
        n = 1 + int(rng.poisson(max(mean - 1.0, 0.0)))
        for _ in range(n):
            # of three random spots, the one farthest from the last waypoint: the robot
            # crosses the room instead of circling near the door
            cand = good[rng.integers(len(good), size=3)]
            if wps:
                far = np.hypot(*(cand - wps[-1]).T)
                wps.append(cand[int(np.argmax(far))])
            else:
                wps.append(cand[0])
    return wps


def drive(
    world: World,
    *,
    seed: int | tuple[int, ...] | list[int],
    scale: float = 1.0,
    config: DriveConfig | None = None,
    near: NearPath | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One run through ``world``: poses ``(M, 3)`` (x, y, theta; m, m, rad) and timestamps
    ``(M,)`` (s, from 0).

    ``scale`` multiplies the number of visits (so the run length grows about linearly).

    Parameters
    ----------
    world : World
        The world to drive through.
    seed : int or sequence of int
        Seed of the route (the places visited and the path between them).
    scale : float, default=1.0
        Multiplies the number of visits (so the run length grows about linearly).
    config : DriveConfig or None, default=None
        Speed, scan period and clearances (None: :class:`DriveConfig()`).
    near : NearPath or None, default=None
        Keep every waypoint near a real robot's path (None: anywhere drivable).

    Returns
    -------
    poses : NDArray[np.float64]
        ``(M, 3)`` poses ``(x, y, theta)`` (m, m, rad).
    times : NDArray[np.float64]
        ``(M,)`` timestamps (s, from 0).
    """
    cfg = config or DriveConfig()
    rng = np.random.default_rng(seed)
    nav = world.nav
    cost = cost_grid(nav, cfg.min_clearance)
    wps = _route(world, rng, cfg, scale, cost, near)
    pieces = [plan_path(nav, cost, a, b) for a, b in itertools.pairwise(wps)]
    cells = np.concatenate(pieces) if pieces else np.asarray(wps[:1])
    raw = nav.centre_of(cells)
    keep = np.ones(len(raw), dtype=bool)
    keep[1:] = np.any(raw[1:] != raw[:-1], axis=1)
    raw = raw[keep]
    # smooth corners, but never into low clearance
    sm = gaussian_filter1d(raw, sigma=3.0, axis=0, mode="nearest")
    bad = nav.clearance_at(sm) < cfg.min_clearance - 0.05
    sm[bad] = raw[bad]
    seg = np.hypot(*np.diff(sm, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 1.0:
        raise SimError(f"trajectory: the route is only {s[-1]:.2f} m long")
    # speed: a smooth random walk between the bounds, one value per ~2 m of path
    n_knots = max(int(s[-1] / 2.0), 2)
    knots = rng.uniform(cfg.speed[0], cfg.speed[1], n_knots)
    speed_at = lambda q: np.interp(q, np.linspace(0, s[-1], n_knots), knots)  # noqa: E731
    samples = [0.0]
    t = [0.0]
    while True:
        ds = float(speed_at(samples[-1])) * cfg.scan_period
        if samples[-1] + ds > s[-1]:
            break
        samples.append(samples[-1] + ds)
        t.append(t[-1] + cfg.scan_period)
    q = np.asarray(samples)
    x = np.interp(q, s, sm[:, 0])
    y = np.interp(q, s, sm[:, 1])
    heading = np.unwrap(np.arctan2(np.gradient(y), np.gradient(x)))
    heading = gaussian_filter1d(heading, sigma=2.0, mode="nearest")
    heading = (heading + np.pi) % (2 * np.pi) - np.pi
    poses = np.column_stack([x, y, heading])
    return poses, np.asarray(t)
