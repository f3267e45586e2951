"""Domain randomisation: what makes simulated scans look like a real robot's.

:class:`Realism` is a set of switches (one per part, for ablations) and their parameters.
``Realism()`` (every part on but ``keyframes``, ``open_halls`` and ``corridor_corners``) is
the default of :func:`~placelab.sim.simulate_suite`, :func:`~placelab.sim.simulate_building`
and :func:`~placelab.sim.simulate_map`; ``Realism.all()`` switches on every part;
``Realism.none()`` gives the clean simulator of before, bit for bit; ``Realism().without("people",
"clutter")`` switches parts off.

Parts, in the order they act on a run:

* ``geometry`` (procedural buildings): corridor widths measured on the real labelled maps
  (``benchmarks/measure_maps.py``) and door openings measured on real door passes
  (``benchmarks/bench_doorway.py --measure``) instead of the hand-set ones;
* ``corridor_corners`` (off by default; procedural buildings): a corridor that turns the
  corner at a free end of the main corridor (probability ``CORNER_P`` per end), so that the
  robot drives up to corridor corners and faces their walls more often, as in real offices
  (measured in docs/simulator.md, "Corridor corners");
* ``motion``: turns on the spot (a quarter to a full turn at 0.6 rad/s) and pauses (1-4 s,
  the pose jittering by a few mm) where the robot enters a new place and now and then on the
  way, as a driven robot does;
* ``keyframes`` (off by default): runs logged as most real logs are, keeping a scan about
  every metre or 20-30 degrees of turn (the Radish "corrected" logs; the spacing of each real
  log is in docs/simulator.md); per run either every scan or such keyframes. Off by default
  because it halves the training scans without narrowing the domain gap, and lost accuracy
  on the Intel labels (measured in docs/lab-notes.md, "Sim-to-real: domain gap");
* ``people``: persons walking the robot's route ahead of or behind it, each seen as two legs
  (circles of 5-7 cm radius, 10-30 cm apart, swinging with the stride);
* ``clutter``: per run, office things the floor plan does not have, placed where the robot's
  path leaves room for them: along the walls cabinets, shelves, boxes, radiators (boxes), bins
  and plants (circles); in open space tables and desks (four legs), chairs (a five-leg star
  base), stools; in procedural buildings doors the run does not pass may be closed;
* ``doors`` (procedural buildings): door leaves at any angle from perpendicular to flat
  against the wall instead of near perpendicular, and door jambs as deep as real ones
  (0.15-0.55 m along the passage) instead of the bare wall;
* ``glass`` (procedural buildings): windows in half of the long outer walls instead of a quarter;
* ``open_halls`` (off by default): a hall as open as the real logs' open areas (the
  label-free open view of ``benchmarks/bench_open_view.py``): the hall keeps its pillars but
  no furniture of its own, and ``clutter`` puts nothing in its open space (along its walls
  still). Off by default because a real building's open areas that its labels call corridor
  are then answered hall (measured in docs/simulator.md, "Open halls");
* ``mixed_pixels``: at a depth edge (neighbouring exact ranges more than ``edge_jump`` apart)
  the far beam returns, with probability ``p_mixed``, a range between the two surfaces;
* ``noise``: range noise ``sigma = s0 + sigma_rel * r`` with ``s0`` drawn per run from
  ``sigma0`` (4-12 mm + 0.2 %, fitted to the real logs) in place of the laser's own Gaussian,
  and spurious short returns (dust, reflections);
* ``dropouts``: no return (max range) from far surfaces (probability rising from 0 at
  ``far_start`` to ``p_far`` at ``far_end`` m), at grazing incidence (beyond
  ``grazing_deg`` from the surface normal, probability ``p_grazing``) and in patches of a few
  neighbouring beams (dark or shiny things, glass), in place of the laser's isolated invalid
  returns;
* ``quantise``: ranges rounded to a resolution drawn per run from ``quanta`` (real logs store
  1 mm, 1 cm or 5 cm steps, so neighbouring readings are often equal; simulated ones
  otherwise never are).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from placelab.sim.errors import SimError
from placelab.sim.laser import LaserConfig
from placelab.sim.world import PolygonWorld, World

#: The switchable parts, in the order they act (see the module docstring).
PARTS = (
    "geometry",
    "corridor_corners",
    "motion",
    "keyframes",
    "people",
    "clutter",
    "doors",
    "glass",
    "open_halls",
    "mixed_pixels",
    "noise",
    "dropouts",
    "quantise",
)


@dataclass(frozen=True)
class Realism:
    """Switches and parameters of the domain randomisation (see the module docstring).

    Parameters
    ----------
    geometry, motion, keyframes, people, clutter, doors : bool
        Switches of those parts of :data:`PARTS` (on but ``keyframes`` by default).
    glass, mixed_pixels, noise, dropouts, quantise : bool
        Switches of the other parts (on by default).
    corridor_corners : bool, default=False
        The part ``corridor_corners``: procedural buildings get corridors that turn the
        corner at the main corridor's free ends.
    open_halls : bool, default=False
        The part ``open_halls``: no furniture in a procedural building's hall but its
        pillars, and no ``clutter`` in the open space of any cell labelled ``hall``.
    quanta, quanta_p : tuple of float, default=(0.01,), (1.0,)
        Range resolutions of ``quantise`` (m) and their probabilities; each run draws one.
        Default 1 cm, the resolution most real logs store; a mixture scores worse against
        each single log (both in docs/simulator.md), so pass e.g. ``quanta=(0.05,)`` for a
        5 cm logger.
    clutter_per_m2 : float, default=0.2
        Clutter objects per m^2 of free floor (before rejection near the path).
    p_closed_door : float, default=0.3
        Probability that a door no pose of the run comes near is closed.
    people_per_100m2 : float, default=0.4
        Mean walking persons per 100 m^2 of free floor (Poisson per run).
    turns_per_place : float, default=0.3
        Probability of a turn on the spot where the robot enters a place.
    corridor_turns_per_m : float, default=0.0
        ``motion``: turns on the spot in corridors, per metre of corridor driven (Poisson per
        run): towards one side by 60-120 degrees and back, so the robot faces a corridor wall
        a metre or two away, as real robots do at junctions and doors. Off by default (0:
        the same scans as without it); why, in docs/simulator.md.
    keyframe_p_all, keyframe_dist, keyframe_turn_deg : float, (float, float), float
        ``keyframes``: with probability ``keyframe_p_all`` a run keeps every scan, else a
        scan is kept once the robot has moved a distance drawn per run from
        ``keyframe_dist`` (m) or turned ``keyframe_turn_deg`` since the last kept one.
    pauses_per_100m : float, default=4.0
        Pauses per 100 m of path.
    edge_jump, p_mixed : float, default=0.3, 0.3
        Depth edge size (m) and mixed-pixel probability at an edge.
    sigma0, sigma_rel : (float, float), float
        Range noise: constant part (m), drawn per run from the range ``sigma0``, and
        relative part. Fitted to the second differences of neighbouring readings on smooth
        surfaces of the real logs (see docs/simulator.md).
    p_spurious : float, default=0.002
        Probability of a spurious short return per beam.
    far_start, far_end, p_far : float, default=20.0, 50.0, 0.5
        Far-range dropout ramp (m, m, probability at ``far_end``).
    grazing_deg, p_grazing : float, default=80.0, 0.1
        Incidence angle (deg from the normal) beyond which a beam may get no return, and
        that probability.
    patches_per_scan, patch_beams : float, default=0.5, 4.0
        No-return patches (dark or shiny surfaces, glass) per scan (Poisson) and their
        mean length in beams (geometric); they replace the laser's isolated random invalid
        returns (``p_invalid``). Set from the runs of max-range readings of real logs
        (docs/simulator.md).
    """

    geometry: bool = True
    corridor_corners: bool = False
    motion: bool = True
    keyframes: bool = False
    people: bool = True
    clutter: bool = True
    doors: bool = True
    glass: bool = True
    open_halls: bool = False
    mixed_pixels: bool = True
    noise: bool = True
    dropouts: bool = True
    quantise: bool = True
    quanta: tuple[float, ...] = (0.01,)
    quanta_p: tuple[float, ...] = (1.0,)
    clutter_per_m2: float = 0.2
    p_closed_door: float = 0.3
    people_per_100m2: float = 0.4
    turns_per_place: float = 0.3
    corridor_turns_per_m: float = 0.0
    keyframe_p_all: float = 0.3
    keyframe_dist: tuple[float, float] = (0.3, 1.0)
    keyframe_turn_deg: float = 25.0
    pauses_per_100m: float = 4.0
    edge_jump: float = 0.3
    p_mixed: float = 0.3
    sigma0: tuple[float, float] = (0.004, 0.012)
    sigma_rel: float = 0.002
    p_spurious: float = 0.002
    far_start: float = 20.0
    far_end: float = 50.0
    p_far: float = 0.5
    grazing_deg: float = 80.0
    p_grazing: float = 0.1
    patches_per_scan: float = 0.5
    patch_beams: float = 4.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in PARTS:
                if not isinstance(v, bool):
                    raise SimError(f"realism.{f.name}: expected True or False, got {v!r}")
                continue
            vals = v if isinstance(v, tuple) else (v,)
            if not vals or not all(
                isinstance(x, int | float) and math.isfinite(x) and x >= 0 for x in vals
            ):
                raise SimError(f"realism.{f.name}: expected finite numbers >= 0, got {v!r}")
        if (
            len(self.quanta) != len(self.quanta_p)
            or min(self.quanta) <= 0
            or not math.isclose(sum(self.quanta_p), 1.0)
        ):
            raise SimError(
                f"realism: expected quanta > 0 with one probability each summing to 1, got "
                f"quanta={self.quanta!r}, quanta_p={self.quanta_p!r}"
            )
        for name in ("sigma0", "keyframe_dist"):
            lo_hi = getattr(self, name)
            if len(lo_hi) != 2 or lo_hi[0] > lo_hi[1]:
                raise SimError(f"realism.{name}: expected a range (lo, hi), got {lo_hi!r}")
        probs: tuple[str, ...] = ("p_closed_door", "turns_per_place", "keyframe_p_all")
        probs += ("p_mixed", "p_spurious", "p_far", "p_grazing")
        for name in probs:
            if getattr(self, name) > 1:
                v = getattr(self, name)
                raise SimError(f"realism.{name}: expected a probability, got {v!r}")
        if self.far_end <= self.far_start:
            raise SimError(
                f"realism: expected far_end > far_start, got far_start={self.far_start!r}, "
                f"far_end={self.far_end!r}"
            )

    @classmethod
    def all(cls) -> Realism:
        """Every part on (the default has ``keyframes`` off)."""
        on: dict[str, Any] = dict.fromkeys(PARTS, True)
        return cls(**on)

    @classmethod
    def none(cls) -> Realism:
        """Every part off: the clean simulator (walls, the floor plan's furniture, the laser's
        Gaussian noise)."""
        off: dict[str, Any] = dict.fromkeys(PARTS, False)
        return cls(**off)

    def without(self, *parts: str) -> Realism:
        """A copy with the named parts (of :data:`PARTS`) switched off."""
        bad = [p for p in parts if p not in PARTS]
        if bad:
            raise SimError(f"realism: unknown part(s) {bad}; expected some of {list(PARTS)}")
        off: dict[str, Any] = dict.fromkeys(parts, False)
        return replace(self, **off)

    def only(self, *parts: str) -> Realism:
        """A copy with only the named parts switched on."""
        self.without(*parts)  # validates the names
        switches: dict[str, Any] = {**dict.fromkeys(PARTS, False), **dict.fromkeys(parts, True)}
        return replace(self, **switches)

    @property
    def enabled(self) -> tuple[str, ...]:
        return tuple(p for p in PARTS if getattr(self, p))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def as_realism(realism: Realism | None) -> Realism:
    """``None`` -> the default (every part on); a :class:`Realism` as it is."""
    if realism is None:
        return Realism()
    if not isinstance(realism, Realism):
        raise SimError(f"realism: expected a Realism or None, got {type(realism).__name__}")
    return realism


# ----------------------------------------------------------------------------- motion
_TURN_RATE = 0.6  # rad/s on the spot
_SCAN_PERIOD = 0.3  # s, as DriveConfig


def robot_motion(
    poses: NDArray[np.float64], world: World, cfg: Realism, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Turns on the spot and pauses inserted into a run ``(M, 3)``; new poses and times (s)."""
    codes = world.label_codes(poses[:, :2])
    entering = np.flatnonzero(codes[1:] != codes[:-1]) + 1
    # not in doorways: a robot turns once through the door, not in it
    doorway = [k for k, c in enumerate(world.class_names) if c == "doorway"]
    entering = entering[~np.isin(codes[entering], doorway)]
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    length = float(step.sum())
    turns = entering[rng.random(len(entering)) < cfg.turns_per_place]
    n_pause = int(rng.poisson(cfg.pauses_per_100m * length / 100.0))
    pauses = rng.integers(0, len(poses), size=n_pause)
    inserts: dict[int, list[NDArray[np.float64]]] = {}
    if cfg.corridor_turns_per_m > 0:  # no draw at 0: the runs stay as they were
        for i, angle in _corridor_turns(poses, codes, world.class_names, cfg, rng):
            inserts.setdefault(i, []).append(_turn_block(poses[i], angle))
    for i in turns.tolist():
        angle = rng.uniform(0.5 * math.pi, 2.0 * math.pi) * (1 if rng.random() < 0.5 else -1)
        inserts.setdefault(i, []).append(_turn_block(poses[i], angle))
    for i in pauses.tolist():
        n = int(rng.integers(3, 14))
        block = np.repeat(poses[i : i + 1], n, axis=0)
        block[:, :2] += rng.normal(0.0, 0.003, size=(n, 2))
        block[:, 2] += rng.normal(0.0, 0.003, size=n)
        inserts.setdefault(i, []).append(block)
    if not inserts:
        return poses, np.arange(len(poses), dtype=np.float64) * _SCAN_PERIOD
    parts: list[NDArray[np.float64]] = []
    base: list[NDArray[np.float64]] = []  # the same without the pause jitter
    last = 0
    for i in sorted(inserts):
        parts.append(poses[last : i + 1])
        base.append(poses[last : i + 1])
        for block in inserts[i]:
            parts.append(block)
            base.append(np.repeat(poses[i : i + 1], len(block), axis=0))
        last = i + 1
    parts.append(poses[last:])
    base.append(poses[last:])
    out, ref = np.concatenate(parts), np.concatenate(base)
    # the jitter must not leave free space: keep the planned position where it would
    bad = ~world.is_free(out[:, :2])
    out[bad, :2] = ref[bad, :2]
    out[:, 2] = (out[:, 2] + math.pi) % (2 * math.pi) - math.pi
    return out, np.arange(len(out), dtype=np.float64) * _SCAN_PERIOD


def _corridor_turns(
    poses: NDArray[np.float64],
    codes: NDArray[np.int64],
    class_names: tuple[str, ...] | list[str],
    cfg: Realism,
    rng: np.random.Generator,
) -> list[tuple[int, float]]:
    """``(pose index, angle)`` of the turns on the spot of ``corridor_turns_per_m``: Poisson
    in the metres driven in corridors, at poses drawn among the corridor poses, each towards a
    random side by 60-120 degrees."""
    corridor = [k for k, c in enumerate(class_names) if c == "corridor"]
    inside = np.flatnonzero(np.isin(codes, corridor))
    if inside.size == 0:
        return []
    step = np.r_[0.0, np.hypot(*np.diff(poses[:, :2], axis=0).T)]
    n = min(int(rng.poisson(cfg.corridor_turns_per_m * float(step[inside].sum()))), inside.size)
    at = np.sort(rng.choice(inside, size=n, replace=False))
    angles = rng.uniform(math.radians(60.0), math.radians(120.0), size=n)
    sides = np.where(rng.random(n) < 0.5, 1.0, -1.0)
    return [(int(i), float(a * sd)) for i, a, sd in zip(at, angles, sides, strict=True)]


def _turn_block(pose: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Poses (K, 3) of a turn on the spot by ``angle`` (rad) at 0.6 rad/s, and back, so the
    robot leaves on its way."""
    n = max(int(abs(angle) / (_TURN_RATE * _SCAN_PERIOD)), 1)
    th = pose[2] + angle * np.arange(1, n + 1) / n
    th = np.concatenate([th, th[::-1][1:], [pose[2]]])
    block = np.repeat(pose[None, :], len(th), axis=0)
    block[:, 2] = th
    return block


def keyframes(
    poses: NDArray[np.float64], cfg: Realism, rng: np.random.Generator
) -> NDArray[np.int64]:
    """Indices of the scans a run keeps (see ``keyframes`` in the module docstring)."""
    if rng.random() < cfg.keyframe_p_all:
        return np.arange(len(poses))
    dist = rng.uniform(*cfg.keyframe_dist)
    turn = math.radians(cfg.keyframe_turn_deg)
    keep = [0]
    travelled = 0.0
    for i in range(1, len(poses)):
        travelled += float(np.hypot(*(poses[i, :2] - poses[i - 1, :2])))
        dth = abs(math.remainder(float(poses[i, 2] - poses[keep[-1], 2]), 2 * math.pi))
        if travelled >= dist or dth >= turn:
            keep.append(i)
            travelled = 0.0
    return np.asarray(keep, dtype=np.int64)


# ----------------------------------------------------------------------------- people
def walking_legs(
    poses: NDArray[np.float64], world: World, cfg: Realism, rng: np.random.Generator
) -> NDArray[np.float64] | None:
    """Per-scan leg circles ``(M, 2P, 3)`` of persons walking the run's route (None: nobody).

    A person walks along the robot's own path (ahead or behind, either direction, at a
    sideways offset), which keeps them in free space at little cost; each is two legs whose
    stride phase advances with the scan. A person is left out of a scan where a leg would lie
    in an obstacle or within 0.5 m of the robot.
    """
    free_m2 = float(world.nav.free.sum()) * world.nav.resolution**2
    n = int(rng.poisson(cfg.people_per_100m2 * free_m2 / 100.0))
    if n == 0:
        return None
    m = len(poses)
    out = np.zeros((m, 2 * n, 3))
    idx = np.arange(m)
    for k in range(n):
        offset = int(rng.integers(10, max(m // 2, 11))) * (1 if rng.random() < 0.5 else -1)
        direction = 1 if rng.random() < 0.6 else -1
        j = (direction * idx + offset) % m
        lateral = rng.uniform(-0.6, 0.6)
        th = poses[j, 2]
        fwd = np.column_stack([np.cos(th), np.sin(th)])
        side = np.column_stack([-np.sin(th), np.cos(th)])
        centre = poses[j, :2] + lateral * side
        half = rng.uniform(0.05, 0.15)  # half the distance between the legs
        radius = rng.uniform(0.05, 0.07)
        phase = rng.uniform(0, 2 * math.pi) + idx * rng.uniform(1.5, 2.5)
        swing = 0.2 * np.sin(phase)[:, None] * fwd
        for leg, sgn in enumerate((1.0, -1.0)):
            xy = centre + sgn * half * side + sgn * swing
            ok = world.is_free(xy) & (world.nav.clearance_at(xy) > radius)
            ok &= np.hypot(*(xy - poses[:, :2]).T) > 0.5
            out[:, 2 * k + leg, :2] = xy
            out[:, 2 * k + leg, 2] = np.where(ok, radius, 0.0)
    return out


# ----------------------------------------------------------------------------- clutter
def _box_segments(cx: float, cy: float, w: float, d: float, ang: float) -> list[list[float]]:
    c, s = math.cos(ang), math.sin(ang)
    pts = [(-w / 2, -d / 2), (w / 2, -d / 2), (w / 2, d / 2), (-w / 2, d / 2)]
    xy = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in pts]
    return [[*xy[i], *xy[(i + 1) % 4]] for i in range(4)]


def clutter(
    poses: NDArray[np.float64], world: World, cfg: Realism, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Static clutter of one run: ``(K, 4)`` segments and ``(C, 3)`` circles (m).

    Objects are drawn at random free planning cells (near a wall for the wall kinds, in open
    space for tables and chairs) and kept where every part stays at least 0.3 m from every
    pose of the run and out of doorways, so the run's path stays valid.
    """
    nav = world.nav
    free_m2 = float(nav.free.sum()) * nav.resolution**2
    n = int(rng.poisson(cfg.clutter_per_m2 * free_m2))
    segs: list[list[float]] = []
    circles: list[list[float]] = []
    tree = cKDTree(poses[:, :2])
    doorway = [k for k, c in enumerate(world.class_names) if c == "doorway"]
    # open_halls: a hall's open space stays clear (its walls still get the wall kinds)
    hall = [k for k, c in enumerate(world.class_names) if c == "hall"] if cfg.open_halls else []
    grad = np.gradient(nav.clearance)
    gy, gx = np.asarray(grad[0]), np.asarray(grad[1])
    near = np.argwhere(nav.free & (nav.clearance > 0.15) & (nav.clearance < 0.6))
    open_ = np.argwhere(nav.free & (nav.clearance >= 0.6))

    def fits(parts_xy: NDArray[np.float64], reach: float) -> bool:
        if not world.is_free(parts_xy).all():
            return False
        if doorway and np.isin(world.label_codes(parts_xy), doorway).any():
            return False
        d, _ = tree.query(parts_xy)
        return bool(np.min(d) > reach + 0.3)

    for _ in range(n):
        wall_kind = rng.random() < 0.6
        pool = near if wall_kind else open_
        if len(pool) == 0:
            continue
        cell = pool[rng.integers(len(pool))]
        cx, cy = nav.centre_of(cell[None])[0]
        r0, c0 = int(cell[0]), int(cell[1])
        normal = math.atan2(gy[r0, c0], gx[r0, c0])  # away from the nearest wall
        if wall_kind:
            kind = rng.choice(["box", "circle"], p=[0.65, 0.35])
            clear = float(nav.clearance[r0, c0])
            if kind == "box":
                d = rng.uniform(0.08, 0.5)
                w = rng.uniform(0.3, 1.5)
                # push it back against the wall: its back face about on the wall
                shift = clear - d / 2 - 0.03
                bx, by = cx - shift * math.cos(normal), cy - shift * math.sin(normal)
                sg = _box_segments(bx, by, w, d, normal + math.pi / 2)
                pts = np.asarray(sg)[:, :2]
                centre_pt = np.array([[bx, by]])
                if fits(np.vstack([pts, centre_pt]), 0.0):
                    segs.extend(sg)
            else:
                r = rng.uniform(0.1, 0.3)
                shift = max(clear - r - 0.03, 0.0)
                px, py = cx - shift * math.cos(normal), cy - shift * math.sin(normal)
                if fits(np.array([[px, py]]), r):
                    circles.append([px, py, r])
        else:
            kind = rng.choice(["table", "chair", "stool"], p=[0.4, 0.45, 0.15])
            if hall and np.isin(world.label_codes(np.array([[cx, cy]])), hall).any():
                continue
            ang = rng.uniform(0, math.pi)
            if kind == "table":
                w, d = rng.uniform(0.6, 1.6), rng.uniform(0.5, 0.9)
                legs = np.asarray(_box_segments(cx, cy, w, d, ang))[:, :2]
                rad = 0.025
            elif kind == "chair":
                t = ang + np.arange(5) * 2 * math.pi / 5
                legs = np.column_stack([cx + 0.28 * np.cos(t), cy + 0.28 * np.sin(t)])
                rad = 0.02
            else:
                t = ang + np.arange(4) * math.pi / 2
                legs = np.column_stack([cx + 0.18 * np.cos(t), cy + 0.18 * np.sin(t)])
                rad = 0.015
            if fits(np.vstack([legs, [[cx, cy]]]), rad):
                circles.extend([[x, y, rad] for x, y in legs])
    if cfg.p_closed_door > 0 and isinstance(world, PolygonWorld):
        for reg in world.regions:
            if not reg.name.startswith("gap-"):
                continue
            c = reg.polygon.centroid
            if tree.query([c.x, c.y])[0] < 1.5 or rng.random() >= cfg.p_closed_door:
                continue
            xy = np.asarray(reg.polygon.exterior.coords)
            segs.extend([[*a, *b] for a, b in itertools.pairwise(xy)])
    return (
        np.asarray(segs, dtype=np.float64).reshape(-1, 4),
        np.asarray(circles, dtype=np.float64).reshape(-1, 3),
    )


# ----------------------------------------------------------------------------- sensor
def sensor_model(
    exact: NDArray[np.float64],
    laser: LaserConfig,
    cfg: Realism,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Readings ``(M, N)`` from exact ranges (``inf`` = no hit), with the enabled sensor parts
    around the laser's own noise model (:meth:`LaserConfig.apply_noise`)."""
    with np.errstate(invalid="ignore"):  # inf - inf where neither beam hits
        return _sensor(np.array(exact, dtype=np.float64), laser, cfg, rng)


def _sensor(
    r: NDArray[np.float64], laser: LaserConfig, cfg: Realism, rng: np.random.Generator
) -> NDArray[np.float64]:
    if cfg.mixed_pixels and r.shape[1] > 1:
        a, b = r[:, :-1], r[:, 1:]
        both = np.isfinite(a) & np.isfinite(b)
        edge = both & (np.abs(a - b) > cfg.edge_jump)
        edge &= rng.random(edge.shape) < cfg.p_mixed
        near, far = np.minimum(a, b), np.maximum(a, b)
        mix = near + rng.random(edge.shape) * (far - near)
        # the farther beam of the pair takes the mixed range
        far_is_b = b > a
        rb = np.where(edge & far_is_b, mix, b)
        ra = np.where(edge & ~far_is_b, mix, a)
        r[:, :-1] = np.where(edge & ~far_is_b, ra, r[:, :-1])
        r[:, 1:] = np.where(edge & far_is_b, rb, r[:, 1:])
    if cfg.dropouts:
        fin = np.isfinite(r)
        ramp = np.clip((r - cfg.far_start) / (cfg.far_end - cfg.far_start), 0.0, 1.0)
        drop = fin & (rng.random(r.shape) < cfg.p_far * np.where(fin, ramp, 0.0))
        if r.shape[1] > 2:
            # incidence from the neighbours' end points: the beam against the local surface
            ang = laser.layout.angles
            xy = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)
            tang = np.zeros_like(xy)
            tang[:, 1:-1] = xy[:, 2:] - xy[:, :-2]
            with np.errstate(invalid="ignore"):
                tn = np.linalg.norm(tang, axis=-1)
                ray = np.stack([np.cos(ang), np.sin(ang)], axis=-1)[None]
                cos_t = np.abs((tang * ray).sum(-1)) / np.where(tn > 0, tn, np.nan)
            # sin(incidence from normal) = |cos(beam, tangent)|
            graze = np.nan_to_num(cos_t, nan=0.0) > math.sin(math.radians(cfg.grazing_deg))
            graze &= np.isfinite(r) & (tn < 1.0)  # a surface, not a depth edge
            drop |= graze & (rng.random(r.shape) < cfg.p_grazing)
        m, nb = r.shape
        n_patch = rng.poisson(cfg.patches_per_scan, size=m)
        rows = np.repeat(np.arange(m), n_patch)
        starts = rng.integers(0, nb, size=len(rows))
        lengths = rng.geometric(1.0 / max(cfg.patch_beams, 1.0), size=len(rows))
        for i, a, n in zip(rows.tolist(), starts.tolist(), lengths.tolist(), strict=True):
            drop[i, a : a + n] = True
        r[drop] = np.inf
        laser = laser.with_(p_invalid=0.0)
    if cfg.noise:
        # a SICK LMS's statistical error (~5 mm at short range, growing with the range)
        # replaces the laser's Gaussian noise; plus spurious short returns
        fin = np.isfinite(r)
        sigma = rng.uniform(*cfg.sigma0) + cfg.sigma_rel * np.where(fin, r, 0.0)
        r = np.where(fin, r + rng.standard_normal(r.shape) * sigma, r)
        spur = fin & (rng.random(r.shape) < cfg.p_spurious)
        r = np.where(spur, rng.uniform(0.05, 1.0, r.shape) * np.where(fin, r, 0.0), r)
        laser = laser.with_(noise_std=0.0, noise_rel=0.0)
    r = laser.apply_noise(r, rng)
    if cfg.quantise:
        fin = np.isfinite(r) & (r < laser.max_range)
        q = float(rng.choice(np.asarray(cfg.quanta), p=np.asarray(cfg.quanta_p)))
        r = np.where(fin, np.round(r / q) * q, r)
    return r
