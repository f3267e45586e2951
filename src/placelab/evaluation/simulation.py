"""Simulating labelled scan sets and writing them, as ``placelab simulate`` promises: a suite,
one building or runs through a labelled map read from files, the classes chosen, one scan-set
file (and optionally a PNG) per building.

:func:`simulate_sets` takes a :class:`SimulateRequest` (what the command line says, typed) and
returns a :class:`SimulateResult`; the command only parses its options and prints the result.
It sits here, not in ``placelab.sim``, because it reads map files and writes scan sets
(``sim`` depends on ``scan`` only).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from placelab.io import (
    ClassChoice,
    InputError,
    MapSource,
    NoteLog,
    choose_classes,
    read_map_source,
    read_scans,
    write_scanset,
)
from placelab.scan import ScanSet
from placelab.sim import (
    NEAR_PATH_M,
    LabelGridLike,
    LaserConfig,
    NearPath,
    OccupancyGridLike,
    Realism,
    laser_from,
    plot_building,
    simulate_scans,
)


@dataclass(frozen=True)
class SimulateRequest:
    """What to simulate and where to write it (the options of ``placelab simulate``, typed).
    At most one of ``suite``, ``building`` and ``map`` (none: the default suite).

    Attributes
    ----------
    output : Path
        The folder written to (created): one ``<building>.npz`` per building.
    suite : str or None, default=None
        A named suite (:data:`placelab.sim.SUITES`).
    building : str or None, default=None
        One procedural building (a style or fr52, fr79, fr101).
    map : MapSource or None, default=None
        A labelled map to simulate runs through.
    seed : int, default=0
        Random seed (floor plans, routes, noise).
    n_runs : int, default=2
        Runs per building.
    laser : LaserConfig or None, default=None
        The simulated laser (None: the default preset).
    scale : float or None, default=None
        Run length factor (tours through the building per run; None: 1, or
        :data:`placelab.sim.MAP_TOURS` for a map).
    size : float, default=1.0
        Floor plan size factor (``building`` only).
    realism : Realism or None, default=None
        Domain randomisation (None: the simulator's default).
    plans : int, default=1
        Floor plans per style of a suite.
    classes : ClassChoice, default=ClassChoice()
        The classes the sets keep (renamed, merged, kept), chosen per building.
    plot : bool, default=False
        Also write a PNG per building.
    furnished : bool or None, default=None
        Whether the map already holds its furniture, so no clutter is simulated on top
        (``map`` only; None: decided from the map, :func:`placelab.sim.map_is_furnished`).
    near : Path or None, default=None
        A log of a real robot in the map's frame (``map`` only; a map ``placelab mapbuild``
        built from that log is in it): the runs' waypoints stay within ``near_m`` of its poses
        (:class:`placelab.sim.NearPath`). Read with the readers' default options.
    near_m : float, default=NEAR_PATH_M
        How far from those poses a waypoint may lie (m).
    """

    output: Path
    suite: str | None = None
    building: str | None = None
    map: MapSource | None = None
    seed: int = 0
    n_runs: int = 2
    laser: LaserConfig | None = None
    scale: float | None = None
    size: float = 1.0
    realism: Realism | None = None
    plans: int = 1
    classes: ClassChoice = field(default_factory=ClassChoice)
    plot: bool = False
    furnished: bool | None = None
    near: Path | None = None
    near_m: float = NEAR_PATH_M


def read_near_path(path: Path, radius: float = NEAR_PATH_M) -> tuple[NearPath, int]:
    """The positions of a log's scans as a :class:`placelab.sim.NearPath`, and how many of its
    scans had no finite pose (left out of it).

    Raises
    ------
    placelab.io.InputError
        A log that cannot be read, or one without poses (its ``option`` is ``--near``).
    """
    scans = read_scans(path)
    if scans.poses is None or not scans.has_poses:
        raise InputError(
            "the log has no poses; --near needs a log with poses in the map's frame (a "
            "corrected CARMEN log, a bag with odometry or tf)",
            path=path, option="--near",
        )  # fmt: skip
    xy = np.asarray(scans.poses, dtype=np.float64)[:, :2]
    ok = np.isfinite(xy).all(axis=1)
    return NearPath(xy[ok], radius=radius, source=str(path)), int((~ok).sum())


@dataclass(frozen=True)
class SimulateResult:
    """What :func:`simulate_sets` simulated and wrote.

    Attributes
    ----------
    sets : Mapping[str, ScanSet]
        The scans of each building, by name, the classes chosen.
    files : tuple of Path
        The scan-set files written, one per building, in the order of ``sets``.
    plots : tuple of Path
        The PNGs written (``plot``), one per building.
    n_class_dropped : Mapping[str, int]
        Labelled scans of each building that became unlabelled by the class choice.
    seconds : float
        Wall time of reading the map and simulating (s), not of writing.
    notes : tuple of str
        The notes of the run, in order (class-choice counts, files written): what the
        command prints on stderr.
    summary : str
        One line: the scans in all, their beam layout and the time.
    """

    sets: Mapping[str, ScanSet]
    files: tuple[Path, ...]
    plots: tuple[Path, ...]
    n_class_dropped: Mapping[str, int]
    seconds: float
    notes: tuple[str, ...]
    summary: str


def simulate_sets(
    request: SimulateRequest, *, notify: Callable[[str], None] | None = None
) -> SimulateResult:
    """Simulate the buildings (or the map's runs), choose the classes, write one scan-set
    file (and PNG) per building and say what was written.

    Parameters
    ----------
    request : SimulateRequest
        What to simulate and where to write it.
    notify : callable or None, default=None
        Called with each note as it happens; the notes are in the result too.

    Returns
    -------
    SimulateResult
        The sets, the files written and the notes.

    Raises
    ------
    placelab.io.InputError
        A map file that cannot be read, or a class chosen that a building does not have (its
        ``option`` names ``--classes`` or ``--map-class``).
    placelab.sim.SimError
        Options the simulator refuses (an unknown suite or building, ...).
    """
    log = NoteLog(notify)
    say = log.say

    t0 = time.perf_counter()
    occ: OccupancyGridLike | None = None
    lab: LabelGridLike | None = None
    if request.map is not None:
        occ, lab = read_map_source(request.map)
    near, no_pose = (None, 0) if request.near is None else read_near_path(
        request.near, request.near_m
    )  # fmt: skip
    laser = request.laser or laser_from()
    sets = simulate_scans(
        suite=request.suite, building=request.building, occupancy=occ, labels=lab,
        seed=request.seed, n_runs=request.n_runs, laser=laser, scale=request.scale,
        size=request.size, realism=request.realism, plans=request.plans,
        furnished=request.furnished, near=near,
    )  # fmt: skip
    elapsed = time.perf_counter() - t0
    if near is not None:
        say(
            f"{request.near}: runs keep their waypoints within {near.radius:g} m of its "
            f"{len(near.xy)} poses" + (f" ({no_pose} scan(s) without a pose left out)"
                                      if no_pose else "")
        )  # fmt: skip
    if occ is not None:
        (meta,) = [s.meta for s in sets.values()]  # a map is one building
        specks = (
            f"{meta['map_specks']:.0f} specks (occupied pieces under 0.5 m^2) per 100 m^2 of "
            f"free floor"
        )
        if meta["furnished"]:
            why = "--furnished" if request.furnished else (
                f"{specks}, taken as built from a robot's laser scans"
            )  # fmt: skip
            say(
                f"{occ.source}: {why}: its cells hold the furniture, so no clutter is simulated "
                f"on top (--bare adds it)"
            )
        elif request.furnished is None and bool((~(occ.occupied | occ.free)).any()):
            # unknown cells but few specks: a cleaned or simulated mapping, or a real one whose
            # coarse cells merged its specks into the walls; say which way it was taken
            say(
                f"{occ.source}: {specks}, taken as a plan without furniture: clutter is "
                f"simulated in it (--furnished if its cells hold a real robot's scans of the "
                f"furniture)"
            )
    dropped: dict[str, int] = {}
    if not request.classes.is_all:
        for name in list(sets):
            (sets[name],), dropped[name] = choose_classes([sets[name]], request.classes)
            if dropped[name]:
                say(
                    f"{name}: --classes: {dropped[name]} labelled scan(s) of other classes are "
                    f"unlabelled now"
                )
    request.output.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    plots: list[Path] = []
    for name, s in sets.items():
        stem = name.replace("/", "_")
        files.append(write_scanset(s, request.output / f"{stem}.npz"))
        say(f"wrote {files[-1]}")
        if request.plot:
            plots.append(plot_building(s, request.output / f"{stem}.png"))
            say(f"wrote {plots[-1]}")
    total = sum(len(s) for s in sets.values())
    return SimulateResult(
        sets=sets, files=tuple(files), plots=tuple(plots), n_class_dropped=dropped,
        seconds=elapsed, notes=tuple(log.lines),
        summary=f"{total} scans ({laser.layout.describe()}) in {elapsed:.1f} s",
    )  # fmt: skip
