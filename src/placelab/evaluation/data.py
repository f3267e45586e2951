"""Loading the data of an experiment: ``{building name: ScanSet}`` for each data source.

Every loader returns scan sets whose runs are the drives of the robot; the protocols pick the
training and test runs from them by position (``run_names[0]`` = training run, ``[1]`` = test).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from placelab.evaluation.cold import load_cold
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import (
    DATA_SOURCES,
    GENERIC_OPTIONS,
    DataSpec,
    RealLogEntry,
    default_data_root,
)
from placelab.evaluation.results import LayoutSummary
from placelab.scan import FrameSet, ScanSet

if TYPE_CHECKING:
    from placelab.sim import Realism

#: Files of the real material, relative to ``datasets-raw``.
_VRF = "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"
#: building -> (occupancy image, label image) of the labelled maps (source ``fr-maps``):
#: Freiburg FR52 and FR101 (the default) and the Intel Research Lab (the map of the real
#: Intel log, for the own-map path of ``sim2real``).
FR_MAPS = {
    "fr52": (f"{_VRF}/original_maps/Fr52_original.png", f"{_VRF}/training_maps/training_Fr52.png"),
    "fr101": (
        f"{_VRF}/original_maps/Fr101_original.png",
        f"{_VRF}/training_maps/training_Fr101.png",
    ),
    "intel": (
        f"{_VRF}/original_maps/lab_intel_original.png",
        f"{_VRF}/training_maps/training_intel.png",
    ),
}
#: The maps ``fr-maps`` simulates unless ``options.buildings`` names others.
FR_MAPS_DEFAULT = ("fr52", "fr101")
#: Pixel values of the label images (SOURCE.md): 77 room, 115 hallway, 179 doorway.
FR_MAP_VALUES: dict[int, str | None] = {0: None, 77: "room", 115: "corridor", 179: "doorway"}
FR_MAP_RESOLUTION = 0.05
#: Maps of another resolution than :data:`FR_MAP_RESOLUTION` (m/pixel, SOURCE.md).
FR_MAP_RESOLUTIONS = {"intel": 0.0438}
INTEL_LOG = "radish-carmen-corrected/intel-corrected.log.gz"
INTEL_LABELS = "intel-place-labels/intel-labels.csv"


def _root(spec: DataSpec) -> Path:
    root = Path(spec.root) if spec.root else default_data_root()
    if not root.is_dir():
        raise EvaluationError(
            f"data source {spec.source!r}: the real data folder {root} does not exist; "
            f"pass its path with --data (the folder that holds ipa-freiburg-labeled-maps/, "
            f"radish-carmen-corrected/, intel-place-labels/)"
        )
    return root


def _need(root: Path, rel: str, source: str) -> Path:
    p = root / rel
    if not p.is_file():
        raise EvaluationError(
            f"data source {source!r}: expected the file {p}, which is absent "
            f"(is {root} the datasets-raw folder?)"
        )
    return p


def _realism(spec: DataSpec) -> Realism | None:
    return None if spec.realism is None else spec.realism.build()


def resolve_laser(name: str | None) -> Any:
    """The simulator laser of a data section: ``None``, a preset name, or
    ``PRESET@ANGLE_MIN,INCREMENT,N_BEAMS`` (radians): the preset with another beam layout (what
    ``train_data.laser = "match"`` makes for a real log no preset matches exactly)."""
    if name is None or "@" not in name:
        return name
    from placelab.sim import laser_preset

    preset, _, layout = name.partition("@")
    try:
        a, inc, n = layout.split(",")
        return laser_preset(preset).with_(
            angle_min=float(a), angle_increment=float(inc), n_beams=int(n)
        )
    except ValueError as exc:
        raise EvaluationError(
            f"laser {name!r}: expected PRESET@ANGLE_MIN,INCREMENT,N_BEAMS (radians): {exc}"
        ) from exc


def load_fr_synthetic(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """The simulator's suite (two runs per building)."""
    from placelab.sim import simulate_suite

    return dict(
        simulate_suite(
            spec.suite,
            scale=spec.scale,
            seed=seed,
            n_runs=2,
            laser=resolve_laser(spec.laser),
            realism=_realism(spec),
        )
    )


def building_name(scans: ScanSet, fallback: str) -> str:
    """The building a scan set belongs to: its ``meta["building"]`` (simulated sets, loaders
    that know it), else ``fallback`` (e.g. the file stem).

    Parameters
    ----------
    scans : ScanSet
        The scan set.
    fallback : str
        The name when the set does not know its building.
    """
    return scans.info.building or fallback


def group_buildings(items: Iterable[tuple[ScanSet, str]]) -> dict[str, ScanSet]:
    """``{building: ScanSet}`` from ``(scans, fallback name)`` pairs: sets of the same building
    (:func:`building_name`) are concatenated in the order given (their runs stay apart).

    Parameters
    ----------
    items : iterable of (ScanSet, str)
        Scan sets with the name to use when a set does not know its building.
    """
    groups: dict[str, list[ScanSet]] = {}
    for scans, fallback in items:
        groups.setdefault(building_name(scans, fallback), []).append(scans)
    return {b: (v[0] if len(v) == 1 else ScanSet.concat(v)) for b, v in groups.items()}


def load_scansets(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """Scan-set files; grouped by ``meta["building"]`` (else the file stem)."""
    from placelab.io import read_scans

    files: list[Path] = []
    for p in spec.paths:
        path = Path(p)
        if path.is_dir():
            found = sorted(path.glob("*.npz"))
            if not found:
                raise EvaluationError(f"{path}: folder without .npz scan-set files")
            files += found
        else:
            files.append(path)
    return group_buildings((read_scans(f), f.stem) for f in files)


def load_fr_maps(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """Scans ray-cast from human-labelled maps (two runs each): by default Freiburg FR52 and
    FR101, ``options.buildings`` picks among :data:`FR_MAPS` (``intel`` too)."""
    from placelab.io import read_label_map, read_occupancy_map
    from placelab.sim import simulate_map

    root = _root(spec)
    opts = {k: v for k, v in spec.options.items() if k not in GENERIC_OPTIONS}
    buildings = spec.options.get("buildings", list(FR_MAPS_DEFAULT))
    out: dict[str, ScanSet] = {}
    for k, b in enumerate(buildings):
        if b not in FR_MAPS:
            raise EvaluationError(
                f"data.options.buildings: {b!r}; expected some of {list(FR_MAPS)}"
            )
        occ, lab = (_need(root, rel, "fr-maps") for rel in FR_MAPS[b])
        grid = read_occupancy_map(occ, resolution=FR_MAP_RESOLUTIONS.get(b, FR_MAP_RESOLUTION))
        # a few stray pixel values (anti-aliasing) in the FR101 label image
        labels = read_label_map(lab, FR_MAP_VALUES, like=grid, unknown="unlabeled")
        out[b] = simulate_map(
            grid,
            labels,
            seed=seed * 1000 + k,
            n_runs=2,
            scale=spec.scale,
            laser=spec.laser,
            name=b,
            realism=_realism(spec),
            **opts,
        )
    return out


def load_intel_real(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """The real Intel lab log with the per-scan labels of ``intel-place-labels`` (one run).

    Label ``unknown`` becomes unlabeled. The label file must have one row per laser scan of
    the log (an error names both counts otherwise).
    """
    from placelab.io import apply_label_csv, read_scans

    root = _root(spec)
    log = _need(root, INTEL_LOG, "intel-real")
    lab_path = _need(root, INTEL_LABELS, "intel-real")
    scans = read_scans(log, format="carmen")
    with lab_path.open(encoding="utf-8") as fh:
        n_rows = sum(1 for line in fh if line.strip()) - 1  # minus the header
    if n_rows != len(scans):
        raise EvaluationError(
            f"{lab_path}: {n_rows} labelled scans, but {log} has {len(scans)} laser scans; "
            f"expected one label per scan"
        )
    s = apply_label_csv(scans, lab_path, mapping={"unknown": None})
    s = s.with_runs(np.full(len(s), "intel/run-0"))
    s.info = replace(s.info, building="intel")
    return {"intel": s}


def default_labels_root() -> Path:
    """Where ``own_labels`` of a ``real-logs`` entry are looked up unless
    ``options.labels_root`` (``evaluate --real-labels DIR``) says: placelab's own label CSVs,
    ``benchmarks/real-labels`` of the source tree (else of the working directory)."""
    for base in (Path(__file__).resolve().parents[3], Path.cwd()):
        cand = base / "benchmarks" / "real-labels"
        if cand.is_dir():
            return cand
    return Path.cwd() / "benchmarks" / "real-labels"


def load_real_logs(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """Labelled real logs, one building per entry of ``options.logs``, each one run.

    An entry is ``{name, log, labels | own_labels, sensor, format?}``: ``log`` and
    ``labels`` are paths relative to the real data folder (``--data``), ``own_labels`` a path
    relative to the folder of placelab's own label CSVs (``options.labels_root``, default
    :func:`default_labels_root`); ``sensor`` is the simulator laser preset of the log's beam
    layout (what a ``train_data.laser = "match"`` variant simulates for this log). Label
    ``unknown`` becomes unlabeled; the label file must have one row per scan.
    """
    from placelab.io import apply_label_csv, read_scans

    logs = spec.options.get("logs")
    if not isinstance(logs, list) or not logs:
        raise EvaluationError("data.options.logs: source 'real-logs' needs a list of log entries")
    root = _root(spec)
    own_root = Path(spec.options.get("labels_root") or default_labels_root())
    out: dict[str, ScanSet] = {}
    for i, entry in enumerate(logs):
        where = f"data.options.logs[{i}]"
        e = RealLogEntry.from_mapping(entry, where)
        name = e.name
        log = _need(root, e.log, "real-logs")
        if e.labels is not None:
            lab_path = _need(root, e.labels, "real-logs")
        else:
            lab_path = own_root / str(e.own_labels)
            if not lab_path.is_file():
                raise EvaluationError(
                    f"{where}: label file {lab_path} is absent; give the folder of placelab's "
                    f"own label CSVs with --real-labels DIR (benchmarks/real-labels of the "
                    f"source tree)"
                )
        scans = read_scans(log, format=e.format)
        with lab_path.open(encoding="utf-8") as fh:
            n_rows = sum(1 for line in fh if line.strip()) - 1  # minus the header
        if n_rows != len(scans):
            raise EvaluationError(
                f"{lab_path}: {n_rows} labelled scans, but {log} has {len(scans)} laser scans; "
                f"expected one label per scan"
            )
        s = apply_label_csv(scans, lab_path, mapping={"unknown": None})
        s = s.with_runs(np.full(len(s), f"{name}/run-0"))
        s.info = replace(s.info, building=name, sensor=e.sensor)
        out[name] = s
    return out


#: ``options`` of the ``rgbd-sim`` source and their defaults (``simulate_rgbd`` arguments).
RGBD_SIM_OPTIONS: dict[str, Any] = {
    "n_buildings": 3, "n_runs": 2, "frames_per_run": 120, "size": [320, 240],
}  # fmt: skip


def load_rgbd_sim(spec: DataSpec, seed: int) -> dict[str, FrameSet]:
    """``{building: FrameSet}`` of the Kinect-like renderer (:func:`placelab.sim.
    simulate_rgbd`; ``scale`` multiplies the frames per run, at least 2)."""
    from placelab.sim import simulate_rgbd

    opts = {k: v for k, v in spec.options.items() if k not in GENERIC_OPTIONS}
    bad = sorted(set(opts) - set(RGBD_SIM_OPTIONS))
    if bad:
        raise EvaluationError(
            f"data.options: unknown option(s) {bad} of source 'rgbd-sim'; expected some of "
            f"{sorted(RGBD_SIM_OPTIONS)}"
        )
    o = {**RGBD_SIM_OPTIONS, **opts}
    size = [int(v) for v in o["size"]]
    n = [int(o[k]) for k in ("n_buildings", "n_runs", "frames_per_run")]
    if len(size) != 2 or min(size) < 8 or min(n) < 1:
        raise EvaluationError(
            f"data.options: {o}; expected n_buildings, n_runs, frames_per_run >= 1 and size = "
            f"[width, height] of at least 8 pixels"
        )
    return dict(
        simulate_rgbd(
            n[0], seed=seed, n_runs=n[1], frames_per_run=max(2, round(n[2] * spec.scale)),
            size=(size[0], size[1]),
        )
    )  # fmt: skip


#: The loader of each data source (:data:`placelab.evaluation.experiment.DATA_SOURCES`);
#: ``rgbd-sim`` gives frame sets, which only the RGB-D protocols take.
LOADERS: dict[str, Callable[[DataSpec, int], dict[str, Any]]] = {
    "fr-synthetic": load_fr_synthetic,
    "scansets": load_scansets,
    "fr-maps": load_fr_maps,
    "intel-real": load_intel_real,
    "real-logs": load_real_logs,
    "cold": load_cold,
    "rgbd-sim": load_rgbd_sim,
}


def load_data(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    """``{building: ScanSet}`` for a data section (the default data loader of the runner)."""
    data = LOADERS[spec.source](spec, seed)
    if not data:
        raise EvaluationError(f"data source {spec.source!r} gave no scans")
    keep = spec.options.get("buildings")
    if keep is not None and spec.source != "fr-maps":
        missing = [b for b in keep if b not in data]
        if missing:
            raise EvaluationError(
                f"data.options.buildings: {missing} not in the data; it has {list(data)}"
            )
        data = {b: data[b] for b in keep}
    class_map = spec.options.get("class_map")
    if class_map:
        if not isinstance(class_map, dict):
            raise EvaluationError(f"data.options.class_map: expected a table, got {class_map!r}")
        # "" in the TOML = unlabeled (TOML has no null)
        mapping = {str(k): (str(v) or None) for k, v in class_map.items()}
        data = {b: _remap(s, mapping) for b, s in data.items()}
    return data


def _remap(s: ScanSet, mapping: dict[str, str | None]) -> ScanSet:
    meta = dict(s.meta)
    out = s.map_classes(mapping)
    out.meta.update(meta)
    return out


def is_fixed(spec: DataSpec) -> bool:
    """True when the data does not depend on the seed (real logs, files)."""
    return DATA_SOURCES[spec.source].fixed


def layout_summary(s: ScanSet) -> LayoutSummary:
    """A short description of a scan set: scans, beams, field of view, range, classes per run.

    Parameters
    ----------
    s : ScanSet
        The scans of one building.
    """
    return LayoutSummary(
        scans=len(s),
        beams=s.layout.n_beams,
        fov_deg=round(math.degrees(s.layout.fov), 3),
        range_max=s.range_max,
        class_counts=s.class_counts(),
    )
