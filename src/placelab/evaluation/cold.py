"""COLD-Saarbruecken data: scans ray-cast from the real maps along the real sequences.

The COLD laser scans are not available here, but the GraphSPN annotations
(``../shared/datasets-raw/cold-graphspn-annotations``) ship, for every COLD-Saarbruecken
sequence, the real trajectory (``cold-topomaps/Saarbrucken/<seq>/nodes.dat``: node poses with
the Unix time of the robot's visit) and, per sequence family, the real SLAM map
(``cold-groundtruth/Saarbrucken/groundtruth/seqN/map.png`` + ``map.yaml``) with the real room
polygons (``labels.json``). :func:`build_cold` drives the robot along each sequence's nodes in
time order (straight lines, one scan every ``spacing`` m), casts the scans in that family's
map with the obstacles of the sequence's :class:`ColdCondition` drawn in, and labels every
scan from the room polygon its pose lies in, mapped to the nine classes
(:data:`placelab.io.NINE_CLASSES`). Doorway polygons and poses outside every polygon give
unlabeled scans, counted in ``meta["unlabeled"]``.

:func:`load_cold` is the experiments' data source ``cold``: simulated as above from the
annotations under the data root, or -- when the root holds COLD sequence folders laid out as
COLD ships them (``seq1_cloudy1/`` with ``data.bag`` and a label file) -- the real scans read
by :func:`placelab.io.read_cold`. Either way the buildings are the four sequence families
(``seq1`` .. ``seq4``) and the run ids the COLD sequence names (``seq1_cloudy1``, ...).
"""

from __future__ import annotations

import zlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import GENERIC_OPTIONS, DataSpec, default_data_root
from placelab.scan import ScanSet

ANNOTATIONS = "cold-graphspn-annotations"
TOPOMAPS = f"{ANNOTATIONS}/cold-topomaps/Saarbrucken"
GROUNDTRUTH = f"{ANNOTATIONS}/cold-groundtruth/Saarbrucken/groundtruth"
#: Cell side (m) of the casting grid: the 0.02 m SLAM maps pooled 2 x 2 (a cell is blocked
#: when any of its pixels is occupied or unknown, so 1-pixel walls stay closed to beams).
GRID_RES = 0.04
#: Distance between scans along a path (m). COLD's laser ran at 10 Hz at ~0.3 m/s (a scan
#: every ~0.03 m); every 0.15 m keeps one in five, enough for 2-3 times the scans per room
#: of the node graph and an evaluation of all 32 sequences in ~2 minutes on 2 cores.
DEFAULT_SPACING = 0.15


@dataclass(frozen=True)
class ColdCondition:
    """What changes for a laser between the days and times of COLD (illumination itself
    does not): people, door states and movable furniture.

    Attributes
    ----------
    name : str
        ``cloudy``, ``night`` or ``sunny``.
    people_per_100m2 : float
        People standing or walking in the free space (re-placed every ``people_period`` s
        of the sequence), per 100 m^2 of free floor.
    people_period : float, default=4.0
        Time (s) after which the people have moved on.
    door_closed : float, default=0.2
        Probability that a doorway the robot does not pass through is closed.
    furniture_per_100m2 : float, default=4.0
        Movable obstacles (chairs, boxes, trolleys) per 100 m^2, placed anew for every
        sequence (so they are shifted between sequences).
    furniture_radius : tuple of float, default=(0.15, 0.35)
        ``(min, max)`` radius of one (m).
    """

    name: str
    people_per_100m2: float
    people_period: float = 4.0
    door_closed: float = 0.2
    furniture_per_100m2: float = 4.0
    furniture_radius: tuple[float, float] = (0.15, 0.35)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


#: The conditions: many people by day (sunny days busier than cloudy ones), few at night,
#: more doors closed at night, chairs and boxes shifted between every two sequences.
CONDITIONS: dict[str, ColdCondition] = {
    "cloudy": ColdCondition("cloudy", people_per_100m2=1.5, door_closed=0.2),
    "sunny": ColdCondition("sunny", people_per_100m2=2.5, door_closed=0.15),
    "night": ColdCondition("night", people_per_100m2=0.2, door_closed=0.5, furniture_per_100m2=3.0),
}
#: Laser of the COLD robots' SICK scanner: 180 degrees at 1 degree (the ``sick-180`` preset).
COLD_LASER = "sick-180"
PERSON_RADIUS = 0.22  #: m
ROBOT_CLEARANCE = 0.6  #: furniture and people keep this distance (m) from the robot's path


@dataclass
class _Family:
    """One sequence family's map: blocked grid, label grid and doorway polygons."""

    name: str
    blocked: NDArray[np.bool_]
    origin: tuple[float, float]
    label_codes: NDArray[np.int64]
    label_names: tuple[str, ...]
    doors: list[NDArray[np.float64]]


def _load_family(root: Path, family: str) -> _Family:
    import yaml

    from placelab.io import (
        COLD_NINE,
        OccupancyMap,
        label_map_from_polygons,
        read_label_polygons,
        read_occupancy_map,
    )

    gt = root / GROUNDTRUTH / family
    for name in ("map.yaml", "map.png", "labels.json"):
        if not (gt / name).is_file():
            raise EvaluationError(f"data source 'cold': expected the file {gt / name}, absent")
    doc = yaml.safe_load((gt / "map.yaml").read_text(encoding="utf-8"))
    # map.yaml names map.pgm, which the snapshot lacks; map.png is the same map
    occ = read_occupancy_map(
        gt / "map.png",
        resolution=float(doc["resolution"]),
        origin=tuple(float(v) for v in doc["origin"]),  # type: ignore[arg-type]
        negate=bool(doc.get("negate", 0)),
        occupied_thresh=float(doc.get("occupied_thresh", 0.65)),
        free_thresh=float(doc.get("free_thresh", 0.196)),
    )
    f = max(round(GRID_RES / occ.resolution), 1)
    h, w = occ.shape
    hh, ww = -(-h // f), -(-w // f)
    pad = np.ones((hh * f, ww * f), dtype=bool)
    pad[:h, :w] = ~occ.free
    blocked: NDArray[np.bool_] = np.asarray(pad.reshape(hh, f, ww, f).any(axis=(1, 3)))
    res = occ.resolution * f
    # crop to the mapped building (+1 m): most of the 100 m x 100 m canvas is unknown
    rows, cols = np.nonzero(~blocked)
    m = round(1.0 / res)
    r0, c0 = max(rows.min() - m, 0), max(cols.min() - m, 0)
    blocked = blocked[r0 : rows.max() + m + 1, c0 : cols.max() + m + 1]
    origin = (occ.origin[0] + c0 * res, occ.origin[1] + r0 * res, 0.0)
    coarse = OccupancyMap(
        occupied=blocked, free=~blocked, resolution=res, origin=origin, source=occ.source
    )
    regions = read_label_polygons(gt / "labels.json")
    classes = {lab: ("doorway" if lab == "DW" else COLD_NINE.get(lab)) for lab, _ in regions}
    labels = label_map_from_polygons(regions, classes, like=coarse, source=str(gt / "labels.json"))
    doors = [v for lab, v in regions if lab == "DW"]
    return _Family(family, blocked, origin[:2], labels.codes, labels.class_names, doors)


def _cells(xy: NDArray[np.float64], fam: _Family) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    h, w = fam.blocked.shape
    c = np.clip(((xy[:, 0] - fam.origin[0]) / GRID_RES).astype(np.int64), 0, w - 1)
    r = np.clip(((xy[:, 1] - fam.origin[1]) / GRID_RES).astype(np.int64), 0, h - 1)
    return r, c


def sequence_poses(
    xy: NDArray[np.float64], times: NDArray[np.float64], spacing: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Poses ``(M, 3)`` every ``spacing`` m along the nodes ``xy (K, 2)`` in time order, with
    times ``(M,)`` interpolated between the node times; heading = direction of travel."""
    if spacing <= 0:
        raise EvaluationError(f"spacing must be > 0 m, got {spacing!r}")
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(s[-1] / spacing) + 1, 2)
    q = np.linspace(0.0, s[-1], n)
    x = np.interp(q, s, xy[:, 0])
    y = np.interp(q, s, xy[:, 1])
    t = np.interp(q, s, times)
    # heading from the path 1 m ahead and behind, so single nodes do not jerk it
    k = max(round(1.0 / spacing), 1)
    ia, ib = np.clip(np.arange(n) + k, 0, n - 1), np.clip(np.arange(n) - k, 0, n - 1)
    th = np.arctan2(y[ia] - y[ib], x[ia] - x[ib])
    return np.column_stack([x, y, th]), t


def _seed(name: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(name.encode())])


def _condition_grid(
    fam: _Family,
    poses: NDArray[np.float64],
    cond: ColdCondition,
    rng: np.random.Generator,
) -> tuple[NDArray[np.bool_], dict[str, int], NDArray[np.float64]]:
    """The family's grid with the sequence's closed doors and furniture drawn in; returns
    ``(blocked, counts, distance of each cell to the path (m))``."""
    blocked = fam.blocked.copy()
    path = np.zeros_like(blocked)
    r, c = _cells(poses[:, :2], fam)
    path[r, c] = True
    # distance to the path on a 4x coarser grid (fast), read back per cell
    f = 4
    h, w = blocked.shape
    hh, ww = -(-h // f), -(-w // f)
    pp = np.zeros((hh * f, ww * f), dtype=bool)
    pp[:h, :w] = path
    coarse = np.asarray(pp.reshape(hh, f, ww, f).any(axis=(1, 3)))
    dist_c = ndimage.distance_transform_edt(~coarse) * GRID_RES * f
    dist = np.repeat(np.repeat(dist_c, f, axis=0), f, axis=1)[:h, :w]
    closed = 0
    for door in fam.doors:
        dr, dc = _cells(door, fam)
        r0, r1, c0, c1 = dr.min(), dr.max() + 1, dc.min(), dc.max() + 1
        if dist[r0:r1, c0:c1].min() < ROBOT_CLEARANCE or rng.random() >= cond.door_closed:
            continue
        blocked[r0:r1, c0:c1] = True  # a closed door fills its doorway
        closed += 1
    free = ~blocked & (dist > ROBOT_CLEARANCE)
    area = float((~fam.blocked).sum()) * GRID_RES**2
    n_f = int(rng.poisson(cond.furniture_per_100m2 * area / 100.0))
    cand = np.flatnonzero(free)
    placed = 0
    if cand.size and n_f:
        yy, xx = np.mgrid[-10:11, -10:11] * GRID_RES
        for cell in rng.choice(cand, size=min(n_f, cand.size), replace=False):
            rad = rng.uniform(*cond.furniture_radius)
            rr, cc = divmod(int(cell), w)
            sq = rng.random() < 0.5  # boxes and cabinets square, chairs and bins round
            disk = (np.maximum(abs(yy), abs(xx)) if sq else np.hypot(yy, xx)) <= rad
            r0, c0 = rr - 10, cc - 10
            if r0 < 0 or c0 < 0 or r0 + 21 > h or c0 + 21 > w:
                continue
            win = blocked[r0 : r0 + 21, c0 : c0 + 21]
            win |= disk & (dist[r0 : r0 + 21, c0 : c0 + 21] > ROBOT_CLEARANCE)
            placed += 1
    return blocked, {"doors_closed": closed, "furniture": placed}, dist


def _people(
    fam: _Family,
    blocked: NDArray[np.bool_],
    dist: NDArray[np.float64],
    poses: NDArray[np.float64],
    times: NDArray[np.float64],
    cond: ColdCondition,
    rng: np.random.Generator,
) -> NDArray[np.float64] | None:
    """Per-scan people ``(M, P, 3)`` (x, y, radius; radius 0 = absent): standing or walking
    people near the robot's path, re-placed every ``people_period`` s."""
    area = float((~fam.blocked).sum()) * GRID_RES**2
    n_p = round(cond.people_per_100m2 * area / 100.0)
    if n_p == 0:
        return None
    ok = ~blocked & (dist > 0.3) & (dist < 4.0)
    cand = np.flatnonzero(ok)
    if cand.size == 0:
        return None
    w = blocked.shape[1]
    epoch = np.floor((times - times[0]) / cond.people_period).astype(np.int64)
    out = np.zeros((len(poses), n_p, 3))
    for e in np.unique(epoch):
        sel = epoch == e
        cells = rng.choice(cand, size=n_p)
        rr, cc = np.divmod(cells, w)
        x = fam.origin[0] + (cc + 0.5) * GRID_RES
        y = fam.origin[1] + (rr + 0.5) * GRID_RES
        out[sel, :, 0], out[sel, :, 1] = x, y
        near = np.hypot(poses[sel, None, 0] - x, poses[sel, None, 1] - y) < ROBOT_CLEARANCE
        out[sel, :, 2] = np.where(near, 0.0, PERSON_RADIUS)
    return out


def build_cold(
    root: str | Path,
    *,
    spacing: float = DEFAULT_SPACING,
    seed: int = 0,
    laser: str | None = None,
    families: tuple[str, ...] = ("seq1", "seq2", "seq3", "seq4"),
    conditions: dict[str, ColdCondition] | None = None,
    max_sequences: int | None = None,
) -> dict[str, ScanSet]:
    """The COLD-Saarbruecken sequences ray-cast from the real maps (see the module doc).

    Parameters
    ----------
    root : str or Path
        The ``datasets-raw`` folder (holding ``cold-graphspn-annotations/``).
    spacing : float, default=DEFAULT_SPACING
        Distance between scans along the path (m), see :data:`DEFAULT_SPACING`.
    seed : int, default=0
        Seed of the people, doors and furniture (and the laser noise).
    laser : str or None
        A :data:`placelab.sim.LASER_PRESETS` name (default ``sick-180``).
    families : tuple of str, default=("seq1", "seq2", "seq3", "seq4")
        Which families (``seq1`` A-standard, ``seq2`` A-extended, ``seq3`` B-standard,
        ``seq4`` B-extended).
    conditions : dict of str to ColdCondition or None
        The condition model (default :data:`CONDITIONS`).
    max_sequences : int or None
        Keep at most this many sequences per condition (None = all).

    Returns
    -------
    dict of str to ScanSet
        ``{family: ScanSet}``; runs are the COLD sequence names, in name order; classes the
        nine classes present. ``meta`` holds ``portion``, ``path``, ``sequences`` (per
        sequence: condition, scans, unlabeled counts, doors closed, furniture, agreement of
        the polygon labels with the node labels of ``nodes.dat``) and ``walls``.
    """
    from placelab.io import (
        NINE_CLASSES,
        SAARBRUECKEN_FAMILIES,
        parse_sequence_name,
        read_cold_nodes,
    )
    from placelab.sim import grid_world, laser_preset

    root = Path(root)
    topo = root / TOPOMAPS
    if not topo.is_dir():
        raise EvaluationError(
            f"data source 'cold': the folder {topo} does not exist; pass the datasets-raw "
            f"folder that holds {ANNOTATIONS}/ with --data"
        )
    conds = conditions or CONDITIONS
    las = laser_preset(laser or COLD_LASER)
    angles = las.layout.angles
    out: dict[str, ScanSet] = {}
    for family in families:
        if family not in SAARBRUECKEN_FAMILIES:
            raise EvaluationError(
                f"data.options.families: {family!r}; expected some of {list(SAARBRUECKEN_FAMILIES)}"
            )
        fam = _load_family(root, family)
        seqs = sorted(
            (
                s
                for d in topo.iterdir()
                if (s := parse_sequence_name(d.name)) and s.family == family
            ),
            key=lambda s: (s.condition, s.index or 0),
        )
        if max_sequences is not None:
            seqs = [s for s in seqs if (s.index or 1) <= max_sequences]
        parts: list[ScanSet] = []
        info: dict[str, Any] = {}
        for seq in seqs:
            cond = conds.get(seq.condition)
            if cond is None:
                raise EvaluationError(f"{seq.name}: no condition model for {seq.condition!r}")
            nodes = read_cold_nodes(topo / seq.name / "nodes.dat")
            poses, times = sequence_poses(nodes.xy, nodes.times, spacing)
            rng = _seed(seq.name, seed)
            blocked, counts, dist = _condition_grid(fam, poses, cond, rng)
            # a pose the straight line put into a wall goes to the nearest free cell
            r, c = _cells(poses[:, :2], fam)
            inside = blocked[r, c]
            if inside.any():
                _d, (ir, ic) = ndimage.distance_transform_edt(blocked, return_indices=True)
                poses[inside, 0] = fam.origin[0] + (ic[r[inside], c[inside]] + 0.5) * GRID_RES
                poses[inside, 1] = fam.origin[1] + (ir[r[inside], c[inside]] + 0.5) * GRID_RES
            people = _people(fam, blocked, dist, poses, times, cond, rng)
            occ = _occupancy(blocked, fam)
            world = grid_world(occ, _labels(fam, occ), unknown_is_occupied=True)
            exact = world.cast(poses, angles, max_range=las.max_range, dynamic=people)
            ranges = las.apply_noise(exact, rng)
            r, c = _cells(poses[:, :2], fam)
            codes = fam.label_codes[r, c]
            names = np.array([*fam.label_names, ""], dtype=object)[codes]
            n_door = int((names == "doorway").sum())
            n_out = int((names == "").sum())
            names = np.where(names == "doorway", "", names).astype(str)
            agree = _node_agreement(nodes, poses, names)
            info[seq.name] = {
                "condition": seq.condition,
                "scans": len(poses),
                "unlabeled": {"doorway": n_door, "outside polygons": n_out},
                "poses_moved_off_walls": int(inside.sum()),
                **counts,
                "people": 0 if people is None else int(people.shape[1]),
                "node_label_agreement": agree,
            }
            present = [c for c in NINE_CLASSES if c in set(names.tolist())]
            part = ScanSet(
                ranges,
                las.layout,
                range_min=las.range_min,
                range_max=las.max_range,
                timestamps=times,
                poses=poses,
                labels=np.array([present.index(n) if n else -1 for n in names], dtype=np.int64),
                class_names=present,
                runs=np.full(len(poses), seq.name),
            )
            parts.append(part)
        if not parts:
            raise EvaluationError(f"data source 'cold': no sequences of {family} under {topo}")
        merged = _concat_nine(parts)
        portion, path = SAARBRUECKEN_FAMILIES[family]
        merged.meta.update(
            {
                "portion": portion,
                "path": path,
                "generator": "placelab.evaluation.cold",
                "spacing": spacing,
                "seed": int(seed),
                "laser": las.to_dict(),
                "conditions": {k: v.to_dict() for k, v in conds.items()},
                "sequences": info,
            }
        )
        merged.info = replace(merged.info, building=family, walls=())  # no map of COLD
        out[family] = merged
    return out


def _occupancy(blocked: NDArray[np.bool_], fam: _Family) -> Any:
    from placelab.io import OccupancyMap

    return OccupancyMap(
        occupied=blocked, free=~blocked, resolution=GRID_RES, origin=(*fam.origin, 0.0)
    )


def _labels(fam: _Family, occ: Any) -> Any:
    from placelab.io import LabelMap

    return LabelMap(fam.label_codes, fam.label_names, GRID_RES, occ.origin)


def _node_agreement(nodes: Any, poses: NDArray[np.float64], names: NDArray[Any]) -> float | None:
    """Share of the nodes (nine-class codes only) whose nearest scan has the node's class."""
    from placelab.io import COLD_NINE

    want = np.array([COLD_NINE.get(c) or "" for c in nodes.codes], dtype=object)
    keep = want != ""
    if not keep.any():
        return None
    d = np.hypot(
        nodes.xy[keep, None, 0] - poses[None, :, 0], nodes.xy[keep, None, 1] - poses[None, :, 1]
    )
    got = names[d.argmin(axis=1)]
    return float(np.mean(got == want[keep]))


def _concat_nine(parts: list[ScanSet]) -> ScanSet:
    """Concatenate sequences and put the classes in the nine-class order."""
    from placelab.io import NINE_CLASSES

    s = parts[0] if len(parts) == 1 else ScanSet.concat(parts)
    names = [c for c in NINE_CLASSES if c in s.class_names]
    return s.with_labels(s.label_names, class_names=names)


def is_cold_root(root: Path) -> bool:
    """True when ``root`` holds COLD sequence folders (``seq1_cloudy1/`` ...) with a bag."""
    from placelab.io import describe_cold_folder

    return any(i.bag is not None for i in describe_cold_folder(root))


def read_cold_root(root: Path) -> dict[str, ScanSet]:
    """Real COLD sequences under ``root`` (as COLD ships them), nine classes, by family."""
    from placelab.io import SAARBRUECKEN_FAMILIES, describe_cold_folder, read_cold

    groups: dict[str, list[ScanSet]] = {}
    for info in describe_cold_folder(root):
        if info.bag is None:
            continue
        s = read_cold(info.bag, label_file=info.label_file, classes="nine", run=info.sequence.name)
        groups.setdefault(info.sequence.family, []).append(s)
    out: dict[str, ScanSet] = {}
    for fam, parts in sorted(groups.items()):
        merged = _concat_nine(parts)
        portion, path = SAARBRUECKEN_FAMILIES.get(fam, (None, None))
        merged.meta.update({"portion": portion, "path": path})
        merged.info = replace(merged.info, building=fam, source=str(root))
        out[fam] = merged
    return out


def load_cold(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """Data source ``cold``: real COLD sequences when ``root`` holds them, else the
    sequences ray-cast by :func:`build_cold` from the annotations under ``root`` (default
    ``../shared/datasets-raw``). Options: ``spacing`` (m, divided by ``scale``),
    ``families``, ``max_sequences``."""
    root = Path(spec.root) if spec.root else default_data_root()
    if not root.is_dir():
        raise EvaluationError(f"data source 'cold': the folder {root} does not exist (--data)")
    if is_cold_root(root):
        return read_cold_root(root)
    opts = {k: v for k, v in spec.options.items() if k not in GENERIC_OPTIONS}
    unknown = set(opts) - {"spacing", "families", "max_sequences"}
    if unknown:
        raise EvaluationError(
            f"data.options: {sorted(unknown)} not options of source 'cold'; expected "
            "spacing, families, max_sequences"
        )
    spacing = float(opts.get("spacing", DEFAULT_SPACING)) / max(spec.scale, 1e-6)
    fams = tuple(opts.get("families", ("seq1", "seq2", "seq3", "seq4")))
    ms = opts.get("max_sequences")
    return build_cold(
        root,
        spacing=spacing,
        seed=seed,
        laser=spec.laser,
        families=fams,
        max_sequences=None if ms is None else int(ms),
    )


__all__ = [
    "CONDITIONS",
    "ColdCondition",
    "build_cold",
    "load_cold",
    "sequence_poses",
]
