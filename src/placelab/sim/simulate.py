"""Simulated scan sets: a world, runs through it, a laser -> :class:`~placelab.scan.ScanSet`.

``simulate_building`` (procedural floor plans), ``simulate_map`` (real occupancy + label maps)
and ``simulate_suite`` (named sets of buildings, e.g. ``fr-synthetic``) all return the same scan
container as the file readers, with a label, pose and timestamp per scan and one run id
``"<building>/run-<k>"`` per run (run 0 = training run, run 1 = test run).
:func:`simulate_scans` is the one entry for all three (what ``placelab simulate`` calls), with
:func:`laser_from` and :func:`realism_from` building the sensor and the domain randomisation
from plain options.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.scan import ScanSet
from placelab.sim.buildings import CANONICAL_ORDER, generate_building
from placelab.sim.errors import SimError
from placelab.sim.laser import LaserConfig, laser_preset
from placelab.sim.mapworld import (
    FURNISHED_SPECKS,
    LabelGridLike,
    OccupancyGridLike,
    grid_world,
    map_specks,
)
from placelab.sim.raycast import build_index, cast_world
from placelab.sim.realism import (
    Realism,
    as_realism,
    clutter,
    keyframes,
    robot_motion,
    sensor_model,
    walking_legs,
)
from placelab.sim.rooms import get_style
from placelab.sim.trajectory import DriveConfig, NearPath, drive
from placelab.sim.world import World

#: Named suites: building name -> (style, building seed offset).
#: Floor plans per style that ``placelab simulate`` draws for a suite (its ``--plans``
#: default): models trained on three plans of each style varied less with the simulation
#: seed and scored higher on every labelled real log than on the suite's own three
#: buildings (docs/simulator.md, "Default suite"). The library's ``simulate_suite`` keeps
#: ``plans=1``: the named suites are the experiments' fixed buildings.
DEFAULT_PLANS = 3

#: Tours per run through a labelled map when no ``scale`` is given (:func:`simulate_map`,
#: ``placelab simulate --map``). One tour of a real map (a random share of its rooms and the
#: open areas) is 1,000-3,000 scans on the labelled real buildings, a few dozen of them in
#: doorways: too few for the learned models, which then called most real rooms corridor and
#: swung by up to 19 F-bar points with the seed. Chosen over seeds 0-4 on the development
#: logs' own maps (docs/simulator.md, "Map runs"); suites and buildings keep one tour.
MAP_TOURS = 8.0

#: Smallest share of a near path's positions (:class:`NearPath`) that must lie near the map's
#: free space: a log in its own map's frame has nearly all of them there (the robot drove
#: there), one in another frame few.
NEAR_MIN_SHARE = 0.5

#: Seed distance between the floor plans of one style (:func:`simulate_suite` ``plans``):
#: far above the suite seeds' stride of 1000, so no plan repeats another seed's building.
PLAN_SEED_STRIDE = 1_000_003

SUITES: dict[str, dict[str, tuple[str, int]]] = {
    "fr-synthetic": {
        "synth-fr52": ("compact", 52),
        "synth-fr79": ("long", 79),
        "synth-fr101": ("hall", 101),
    },
    "cold-synthetic": {
        "synth-cold-a": ("cold", 1),
        "synth-cold-b": ("cold", 2),
    },
}


def _laser(laser: LaserConfig | str | None) -> LaserConfig:
    if laser is None:
        return LaserConfig()
    if isinstance(laser, str):
        return laser_preset(laser)
    if not isinstance(laser, LaserConfig):
        raise SimError(
            f"laser: expected a LaserConfig or a preset name, got {type(laser).__name__}"
        )
    return laser


def _people(
    poses: NDArray[np.float64], world: World, laser: LaserConfig, rng: np.random.Generator
) -> NDArray[np.float64] | None:
    """Per-scan circles ``(M, P, 3)`` of people walking the robot's own route.

    Each person follows the run's path ahead of or behind the robot, in either direction, at
    a sideways offset; a person is left out of a scan when it would stand in an obstacle or
    within 0.6 m of the robot.
    """
    if laser.n_people == 0:
        return None
    m = len(poses)
    out = np.zeros((m, laser.n_people, 3))
    idx = np.arange(m)
    for k in range(laser.n_people):
        offset = int(rng.integers(15, 150)) * (1 if rng.random() < 0.5 else -1)
        direction = 1 if rng.random() < 0.6 else -1
        j = (direction * idx + offset) % m
        lateral = rng.uniform(-0.5, 0.5)
        th = poses[j, 2] + math.pi / 2
        xy = poses[j, :2] + lateral * np.column_stack([np.cos(th), np.sin(th)])
        ok = world.is_free(xy) & (world.nav.clearance_at(xy) > laser.person_radius)
        ok &= np.hypot(*(xy - poses[:, :2]).T) > 0.6
        out[:, k, :2] = xy
        out[:, k, 2] = np.where(ok, laser.person_radius, 0.0)
    return out


def _tour_stretches(poses: NDArray[np.float64], scale: float) -> list[slice]:
    """The run cut into ``ceil(scale)`` stretches of equal path length (one per tour of
    :func:`~placelab.sim.drive`; the whole run when ``scale <= 1``)."""
    n = max(math.ceil(scale - 1e-9), 1)
    if n == 1 or len(poses) < 2 * n:
        return [slice(0, len(poses))]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))])
    cuts = np.searchsorted(s, s[-1] * np.arange(1, n) / n)
    edges = [0, *cuts.tolist(), len(poses)]
    return [slice(a, b) for a, b in itertools.pairwise(edges) if b > a]


def scan_world(
    world: World,
    *,
    name: str,
    seed: int,
    n_runs: int = 2,
    laser: LaserConfig | str | None = None,
    scale: float = 1.0,
    drive_config: DriveConfig | None = None,
    meta: Mapping[str, Any] | None = None,
    realism: Realism | None = None,
    near: NearPath | None = None,
) -> ScanSet:
    """Drive ``n_runs`` runs through ``world`` and scan along them.

    Parameters
    ----------
    world : World
        The world (procedural or from a map).
    name : str
        Building name; run ids are ``"<name>/run-<k>"``.
    seed : int
        Random seed of the routes and the sensor noise.
    n_runs : int, default=2
        Number of runs (>= 1).
    laser : LaserConfig or str or None, default=None
        A :class:`LaserConfig`, a preset name, or None (the 360-degree default).
    scale : float, default=1.0
        Run length factor (number of place visits); the clutter is drawn once per tour,
        ``ceil(scale)`` stretches of equal path length.
    drive_config : DriveConfig or None, default=None
        Speed, scan period and clearances of the runs (None: :class:`DriveConfig()`).
    meta : mapping or None, default=None
        Entries added to the scans' ``meta`` (over the world's own).
    realism : Realism or None, default=None
        Domain randomisation (None: :class:`Realism` with every part on;
        ``Realism.none()``: the clean simulator).
    near : NearPath or None, default=None
        Keep every waypoint near a real robot's path (:func:`drive`).
    """
    if int(n_runs) != n_runs or n_runs < 1:
        raise SimError(f"n_runs must be a positive integer, got {n_runs!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise SimError(f"scale must be > 0, got {scale!r}")
    las = _laser(laser)
    real = as_realism(realism)
    angles = las.layout.angles
    ranges, poses, times, runs, codes = [], [], [], [], []
    t0 = 0.0
    for k in range(int(n_runs)):
        p, t = drive(world, seed=[int(seed), k, 1], scale=scale, config=drive_config, near=near)
        rng = np.random.default_rng([int(seed), k, 2])
        # the domain randomisation draws from its own stream, so Realism.none() keeps the
        # clean simulator's numbers bit for bit
        rrng = np.random.default_rng([int(seed), k, 3])
        if real.motion:
            p, t = robot_motion(p, world, real, rrng)
        if real.keyframes:
            keep = keyframes(p, real, rrng)
            p, t = p[keep], t[keep]
        dyn = _people(p, world, las, rng)
        if real.people:
            legs = walking_legs(p, world, real, rrng)
            if legs is not None:
                dyn = legs if dyn is None else np.concatenate([dyn, legs], axis=1)
        exact = world.cast(p, angles, max_range=las.max_range, dynamic=dyn)
        if real.clutter:
            # one arrangement of the clutter per tour's length of path: clutter must clear
            # every pose it is drawn for, so one draw for a run of many tours would keep only
            # what no tour passes and empty the building as the run grows
            for part in _tour_stretches(p, scale):
                segs, circ = clutter(p[part], world, real, rrng)
                if len(segs) or len(circ):
                    idx = build_index(segs, circ, cell=0.5, allow_empty=True)
                    exact[part] = np.minimum(
                        exact[part], cast_world(idx, p[part], angles, max_range=las.max_range)
                    )
        ranges.append(sensor_model(exact, las, real, rng))
        poses.append(p)
        times.append(t + t0)
        t0 += float(t[-1]) + 60.0  # a minute between runs
        runs.append(np.full(len(p), f"{name}/run-{k}"))
        codes.append(world.label_codes(p[:, :2]))
    lab = np.concatenate(codes)
    present = sorted(set(lab[lab >= 0].tolist()))
    names = [world.class_names[i] for i in present]
    # class order: canonical FR order first, then the rest as the world lists them
    order = [c for c in CANONICAL_ORDER if c in names] + [
        c for c in names if c not in CANONICAL_ORDER
    ]
    lut = np.full(len(world.class_names) + 1, -1, dtype=np.int64)
    for i in present:
        lut[i] = order.index(world.class_names[i])
    m = dict(world.meta)
    m.update(meta or {})
    m.update(
        {
            "seed": int(seed),
            "generator": "placelab.sim",
            "laser": las.to_dict(),
            "scale": float(scale),
            "n_runs": int(n_runs),
            "realism": real.to_dict(),
        }
    )
    scans = ScanSet(
        np.concatenate(ranges),
        las.layout,
        range_min=las.range_min,
        range_max=las.max_range,
        timestamps=np.concatenate(times),
        poses=np.concatenate(poses),
        labels=lut[lab],
        class_names=order,
        runs=np.concatenate(runs),
        meta=m,
    )
    scans.info = replace(scans.info, building=name)
    return scans


def simulate_building(
    style: str = "compact",
    *,
    seed: int = 0,
    n_runs: int = 2,
    laser: LaserConfig | str | None = None,
    scale: float = 1.0,
    size: float = 1.0,
    name: str | None = None,
    realism: Realism | None = None,
) -> ScanSet:
    """Scans of ``n_runs`` runs through a procedural building.

    Parameters
    ----------
    style : str, default='compact'
        ``compact`` (FR52-like), ``long`` (FR79-like), ``hall`` (FR101-like), ``cold``
        (COLD-like, nine classes), or the aliases ``fr52``, ``fr79``, ``fr101``.
    seed : int, default=0
        Seed of the floor plan, the routes and the noise.
    n_runs : int, default=2
        Runs (run 0 = training, run 1 = test).
    laser : LaserConfig or str or None, default=None
        Laser config or preset name (default: 360 beams, 1 deg, 30 m).
    scale : float, default=1.0
        Run length factor (1: one tour through the building per run).
    size : float, default=1.0
        Floor plan size factor (corridor lengths).
    name : str or None, default=None
        Building name (default ``"<style>-<seed>"``).
    realism : Realism or None, default=None
        Domain randomisation (None: every part on; see :class:`Realism`).
    """
    st = get_style(style)
    real = as_realism(realism)
    world = generate_building(
        st,
        seed=seed,
        size=size,
        name=name,
        doors=real.doors,
        glass=real.glass,
        geometry=real.geometry,
        open_halls=real.open_halls,
        corners=real.corridor_corners,
    )
    bname = name or f"{st.name}-{seed}"
    return scan_world(
        world,
        name=bname,
        seed=seed,
        n_runs=n_runs,
        laser=laser,
        scale=scale,
        meta={"style": st.name},
        realism=real,
    )


def simulate_suite(
    name: str = "fr-synthetic",
    *,
    scale: float = 1.0,
    seed: int = 0,
    n_runs: int = 2,
    laser: LaserConfig | str | None = None,
    realism: Realism | None = None,
    plans: int = 1,
) -> dict[str, ScanSet]:
    """The buildings of a named suite (see :data:`SUITES`): building name -> its scans.

    ``realism``: domain randomisation of every building (None: every part on). ``plans``
    floor plans of every style of the suite, each driven ``scale / plans``: the same number
    of scans over more buildings (a model learns the styles, not three drawn plans).

    Parameters
    ----------
    name : str, default='fr-synthetic'
        A suite of :data:`SUITES`.
    scale : float, default=1.0
        Run length factor of every building.
    seed : int, default=0
        Seed of the suite (each building's seed derives from it).
    n_runs : int, default=2
        Runs per building.
    laser : LaserConfig or str or None, default=None
        Laser config or preset name (default: 360 beams, 1 deg, 30 m).
    realism : Realism or None, default=None
        Domain randomisation of every building (None: every part on).
    plans : int, default=1
        Floor plans per style (>= 1); plan 1 is the suite's own building (its name and seed),
        plan k > 1 is named ``<name>-<k>`` with a seed of its own.

    Returns
    -------
    dict of str to ScanSet
        Building name -> its scans (the plans of a style together).
    """
    if name not in SUITES:
        raise SimError(f"unknown suite {name!r}; expected one of {sorted(SUITES)}")
    if isinstance(plans, bool) or not isinstance(plans, int) or plans < 1:
        raise SimError(f"plans must be an integer >= 1, got {plans!r}")
    out: dict[str, ScanSet] = {}
    for bname, (style, offset) in SUITES[name].items():
        for k in range(plans):
            key = bname if k == 0 else f"{bname}-{k + 1}"
            out[key] = simulate_building(
                style,
                # plan 1 keeps the suite's seed: plans=1 is the suite as it always was
                seed=int(seed) * 1000 + offset + PLAN_SEED_STRIDE * k,
                n_runs=n_runs,
                laser=laser,
                scale=scale / plans,
                name=key,
                realism=realism,
            )
            out[key].meta["suite"] = name
    return out


def simulate_map(
    occupancy: OccupancyGridLike,
    labels: LabelGridLike,
    *,
    seed: int = 0,
    n_runs: int = 2,
    laser: LaserConfig | str | None = None,
    scale: float | None = None,
    name: str | None = None,
    realism: Realism | None = None,
    furnished: bool | None = None,
    near: NearPath | None = None,
) -> ScanSet:
    """Scans of runs through a real occupancy map with a label grid of the same cells.

    The simulator reads no files; read them with :mod:`placelab.io` and pass the records::

        from placelab.io import read_label_map, read_occupancy_map
        occ = read_occupancy_map("Fr52_original.png", resolution=0.05)
        lab = read_label_map("training_Fr52.png", {77: "room", 115: "corridor",
                             179: "doorway"}, like=occ)
        scans = simulate_map(occ, lab, laser="freiburg-front")

    Parameters
    ----------
    occupancy : OccupancyGridLike
        The occupancy grid (io's ``OccupancyMap``, or :class:`OccupancyGrid` from
        arrays); unknown cells block beams and the robot.
    labels : LabelGridLike
        Per-cell classes on the same grid (io's ``LabelMap``, e.g. from a label image
        or rasterised labelled polygons, or :class:`LabelGrid`).
    seed : int, default=0
        Seed of the routes and the noise.
    n_runs : int, default=2
        Runs (run 0 = training, run 1 = test).
    laser : LaserConfig or str or None, default=None
        Laser config or preset name (default: 360 beams, 1 deg, 30 m).
    scale : float or None, default=None
        Run length factor: tours through the map per run (None: :data:`MAP_TOURS`).
    name : str or None, default=None
        Building name (default: the stem of ``occupancy.source``).
    realism : Realism or None, default=None
        Domain randomisation (None: every part on; the parts that change a floor
        plan, ``doors`` and ``glass``, do nothing in a given map).
    furnished : bool or None, default=None
        Whether the map's occupied cells already hold the furniture (a map built from laser
        scans). A furnished map gets no simulated clutter on top, whatever ``realism``
        says; a bare floor plan gets it as ``realism`` says. None: :func:`map_is_furnished`
        decides (True for a map speckled with small occupied pieces, as SLAM and
        ``placelab mapbuild`` build them from a real robot's scans; False for a plan drawn or
        cleaned by hand). Why: clutter drawn into a map that has its furniture already fills
        its rooms twice over (docs/simulator.md, "Map runs"). The scans' ``meta["furnished"]``
        says what was used, ``meta["map_specks"]`` the map's :func:`map_specks`.
    near : NearPath or None, default=None
        The path a real robot took through this map (its poses in the map's frame): every
        waypoint of the runs lies within ``near.radius`` of it, so that the simulated scans
        come from where a robot of this building drives, not from the free space its laser
        only saw (docs/simulator.md, "Map runs"). None: anywhere drivable. The scans'
        ``meta["near_path"]`` names its source, ``meta["near_m"]`` the radius.

    Raises
    ------
    SimError
        With ``near``, when fewer than :data:`NEAR_MIN_SHARE` of its positions lie within
        its radius of the map's free space (a log in another frame than the map's).
    """
    world = grid_world(occupancy, labels)
    if near is not None:
        share = near.share_on_free(world.nav)
        if share < NEAR_MIN_SHARE:
            raise SimError(
                f"near path{' ' + near.source if near.source else ''}: {100 * share:.0f} % of "
                f"its {len(near.xy)} positions lie within {near.radius:g} m of the map's free "
                f"space, expected at least {100 * NEAR_MIN_SHARE:.0f} %: is the log in the map's "
                f"frame (a map built from it is)?"
            )
    src = str(occupancy.source or "map")
    bname = name or Path(src).stem
    specks = map_specks(occupancy)
    furn = specks >= FURNISHED_SPECKS if furnished is None else bool(furnished)
    real = as_realism(realism)
    if furn and real.clutter:
        real = replace(real, clutter=False)
    return scan_world(
        world,
        name=bname,
        seed=seed,
        n_runs=n_runs,
        laser=laser,
        scale=MAP_TOURS if scale is None else scale,
        meta={
            "style": "map",
            "map": src,
            "label_image": str(labels.source),
            "furnished": furn,
            "map_specks": specks,
            **({} if near is None else {"near_path": near.source, "near_m": near.radius}),
        },
        realism=real,
        near=near,
    )


#: Where the domain randomisation of a simulation starts, by name.
REALISM_BASES: dict[str, Callable[[], Realism]] = {
    "default": Realism,
    "none": Realism.none,
    "all": Realism.all,
}


def realism_from(base: str = "default", without: Sequence[str] = ()) -> Realism:
    """The :class:`Realism` of a base (:data:`REALISM_BASES`) with some parts switched off.

    Parameters
    ----------
    base : str
        ``"default"`` (every part but keyframes, open_halls and corridor_corners), ``"none"``
        (the clean simulator) or ``"all"``.
    without : sequence of str
        Parts of :data:`placelab.sim.realism.PARTS` to switch off.

    Raises
    ------
    SimError
        An unknown base or part, or parts to switch off from ``"none"``.
    """
    if base not in REALISM_BASES:
        raise SimError(f"realism {base!r}; expected one of {', '.join(REALISM_BASES)}")
    if not without:
        return REALISM_BASES[base]()
    if base == "none":
        raise SimError(
            f"realism 'none' has every part off already; expected no parts to switch off, got "
            f"{list(without)}"
        )
    return REALISM_BASES[base]().without(*without)


def laser_from(
    preset: str = "default",
    *,
    angle_min: float | None = None,
    increment: float | None = None,
    n_beams: int | None = None,
    fov: float | None = None,
    max_range: float | None = None,
    noise_std: float | None = None,
    n_people: int | None = None,
    p_invalid: float | None = None,
) -> LaserConfig:
    """A laser preset (:func:`laser_preset`) with some settings changed; ``None`` keeps the
    preset's.

    Parameters
    ----------
    preset : str
        Name of a preset of :data:`placelab.sim.LASER_PRESETS`.
    angle_min, increment : float or None
        Angle of beam 0 and the beam step (degrees).
    n_beams : int or None
        Beams per scan.
    fov : float or None
        Field of view (degrees): beams spread evenly from ``-fov / 2``; not with
        ``angle_min`` / ``increment``.
    max_range : float or None
        Largest range (m).
    noise_std : float or None
        Range noise, constant part (m).
    n_people : int or None
        Moving people.
    p_invalid : float or None
        Probability of a random invalid return per beam.

    Raises
    ------
    SimError
        ``fov`` with ``angle_min`` or ``increment``, an unknown preset, or settings the laser
        refuses.
    """
    las = laser_preset(preset)
    changes: dict[str, float | int] = {}
    if fov is not None:
        if angle_min is not None or increment is not None:
            raise SimError("laser: fov cannot be combined with angle_min/increment")
        keep = {
            k: v
            for k, v in las.to_dict().items()
            if k not in ("angle_min", "angle_increment", "n_beams")
        }
        las = LaserConfig.from_fov(fov, las.n_beams if n_beams is None else n_beams, **keep)
    else:
        if angle_min is not None:
            changes["angle_min"] = math.radians(angle_min)
        if increment is not None:
            changes["angle_increment"] = math.radians(increment)
        if n_beams is not None:
            changes["n_beams"] = n_beams
    for name, value in (("max_range", max_range), ("noise_std", noise_std),
                        ("n_people", n_people), ("p_invalid", p_invalid)):  # fmt: skip
        if value is not None:
            changes[name] = value
    return las.with_(**changes) if changes else las


def simulate_scans(
    *,
    suite: str | None = None,
    building: str | None = None,
    occupancy: OccupancyGridLike | None = None,
    labels: LabelGridLike | None = None,
    seed: int = 0,
    n_runs: int = 2,
    laser: LaserConfig | str | None = None,
    scale: float | None = None,
    size: float = 1.0,
    realism: Realism | None = None,
    plans: int = 1,
    furnished: bool | None = None,
    near: NearPath | None = None,
) -> dict[str, ScanSet]:
    """Simulated scans of a suite, one procedural building or a labelled map, by building.

    Give at most one of ``suite``, ``building`` and ``occupancy`` (none: the ``fr-synthetic``
    suite).

    Parameters
    ----------
    suite : str or None
        A named suite of :data:`SUITES` (:func:`simulate_suite`).
    building : str or None
        A style or alias of :func:`simulate_building`.
    occupancy, labels : grid records or None
        A map and its label grid on the same cells (:func:`simulate_map`); both or neither.
    seed, n_runs, laser, realism
        As in :func:`simulate_building`.
    scale : float or None
        Run length factor (None: 1 for a suite or a building, :data:`MAP_TOURS` for a map).
    size : float
        Floor plan size factor; ``building`` only (suites and maps have fixed sizes).
    plans : int
        Floor plans per style of the suite (:func:`simulate_suite`); suites only.
    furnished : bool or None
        Whether the map already holds its furniture (:func:`simulate_map`); maps only.
    near : NearPath or None
        A real robot's path through the map to keep the runs near (:func:`simulate_map`);
        maps only.

    Returns
    -------
    dict of str to ScanSet
        Building name (``info.building``) -> its scans, in the suite's order.

    Raises
    ------
    SimError
        More than one source, ``labels`` without ``occupancy`` (or the reverse), ``size`` other
        than 1 without ``building``, ``furnished`` or ``near`` without a map, or what the
        simulator refuses.
    """
    if sum(x is not None for x in (suite, building, occupancy)) > 1:
        raise SimError("give one of suite, building or occupancy (a map)")
    if (occupancy is None) != (labels is None):
        raise SimError("a map needs both occupancy and labels (a label grid of its cells)")
    if size != 1.0 and building is None:
        raise SimError(f"size={size:g} goes with building (suites and maps have fixed sizes)")
    if plans != 1 and (building is not None or occupancy is not None):
        raise SimError(f"plans={plans!r} goes with a suite (a building or a map is one plan)")
    if furnished is not None and occupancy is None:
        raise SimError(
            f"furnished={furnished!r} goes with a map; a suite or a building is a bare plan"
        )
    if near is not None and occupancy is None:
        raise SimError("near= goes with a map: a suite or a building has no real robot's path")
    if occupancy is not None and labels is not None:  # None: the map's own MAP_TOURS
        s = simulate_map(
            occupancy, labels, seed=seed, n_runs=n_runs, laser=laser, scale=scale,
            realism=realism, furnished=furnished, near=near,
        )  # fmt: skip
        return {str(s.info.building): s}
    tours = 1.0 if scale is None else scale
    if building is not None:
        s = simulate_building(
            building, seed=seed, n_runs=n_runs, laser=laser, scale=tours, size=size,
            realism=realism,
        )  # fmt: skip
    else:
        return simulate_suite(
            suite or "fr-synthetic", scale=tours, seed=seed, n_runs=n_runs, laser=laser,
            realism=realism, plans=plans,
        )  # fmt: skip
    return {str(s.info.building): s}
