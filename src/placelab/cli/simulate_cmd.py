"""``placelab simulate``: labelled scans from procedural buildings or a labelled map."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import typer
import yaml
from rich.table import Table

from placelab.cli._common import err, out
from placelab.io import (
    label_map_from_polygons,
    parse_label_values,
    read_label_map,
    read_label_polygons,
    read_label_values,
    read_occupancy_map,
    write_scanset,
)
from placelab.scan import ScanSet
from placelab.sim import (
    LASER_PRESETS,
    STYLES,
    SUITES,
    LaserConfig,
    SimError,
    laser_preset,
    simulate_building,
    simulate_map,
    simulate_suite,
)


def _values(spec: str, *, polygons: bool) -> dict[Any, str | None]:
    """``--values``: a YAML/JSON file, or inline ``77=room,115=corridor,179=doorway``.

    For labelled polygons (``polygons``) the keys are polygon labels (``CR=corridor,...``).
    """
    if "=" in spec and not Path(spec).is_file():
        pairs = {}
        for part in spec.split(","):
            k, sep, v = part.partition("=")
            if not sep or not k.strip() or not v.strip():
                raise SimError(f"--values: {part!r} is not VALUE=CLASS (e.g. 77=room)")
            pairs[k.strip()] = v.strip()
        return dict(pairs) if polygons else parse_label_values(pairs, source="--values")
    if polygons:
        path = Path(spec)
        if not path.is_file():
            raise SimError(f"--values: no such file {spec!r} (expected LABEL: class lines)")
        doc = yaml.safe_load(path.read_text())
        if not isinstance(doc, dict) or not doc:
            raise SimError(f"--values {spec}: expected a mapping of polygon label -> class")
        return {str(k): (None if v is None else str(v)) for k, v in doc.items()}
    return read_label_values(spec)


def _origin(spec: str | None) -> tuple[float, float, float] | None:
    if spec is None:
        return None
    try:
        parts = [float(v) for v in spec.split(",")]
    except ValueError:
        raise SimError(f"--origin: expected X,Y (m), got {spec!r}") from None
    if len(parts) not in (2, 3):
        raise SimError(f"--origin: expected X,Y (m), got {spec!r}")
    return (parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0)


def _laser(
    preset: str,
    angle_min: float | None,
    increment: float | None,
    beams: int | None,
    fov: float | None,
    max_range: float | None,
    noise: float | None,
    people: int | None,
    p_invalid: float | None,
) -> LaserConfig:
    las = laser_preset(preset)
    changes: dict[str, float | int] = {}
    if fov is not None:
        if angle_min is not None or increment is not None:
            raise SimError("--fov cannot be combined with --angle-min/--increment")
        n = beams if beams is not None else las.n_beams
        las = LaserConfig.from_fov(
            fov,
            n,
            **{
                k: v
                for k, v in las.to_dict().items()
                if k not in ("angle_min", "angle_increment", "n_beams")
            },
        )
    else:
        if angle_min is not None:
            changes["angle_min"] = math.radians(angle_min)
        if increment is not None:
            changes["angle_increment"] = math.radians(increment)
        if beams is not None:
            changes["n_beams"] = beams
    if max_range is not None:
        changes["max_range"] = max_range
    if noise is not None:
        changes["noise_std"] = noise
    if people is not None:
        changes["n_people"] = people
    if p_invalid is not None:
        changes["p_invalid"] = p_invalid
    return las.with_(**changes) if changes else las


def _tables(sets: dict[str, ScanSet]) -> list[Table]:
    """One table per building: a row per class, a column per run (narrow enough for 80
    columns even with the nine COLD classes)."""
    tables = []
    for name, s in sets.items():
        counts = s.class_counts()
        t = Table(title=f"{name}: scans per class and run")
        t.add_column("class")
        for run in counts:
            t.add_column(run.removeprefix(f"{name}/"), justify="right")
        for c in s.class_names:
            t.add_row(c, *(str(counts[run].get(c, 0)) for run in counts))
        t.add_row("[bold]all[/bold]", *(str(sum(counts[run].values())) for run in counts))
        tables.append(t)
    return tables


def simulate(
    output: Path = typer.Option(..., "--out", "-o", help="Output folder (one .npz per building)."),
    suite: str | None = typer.Option(
        None, "--suite", help=f"Named suite: {', '.join(SUITES)} (default fr-synthetic)."
    ),
    building: str | None = typer.Option(
        None,
        "--building",
        help=f"One procedural building of a style: {', '.join(STYLES)}, fr52, fr79, fr101.",
    ),
    map_path: Path | None = typer.Option(
        None, "--map", help="Occupancy map: ROS map YAML, or an image (with --resolution)."
    ),
    labels: Path | None = typer.Option(
        None, "--labels", help="Label image of the map's size, or labelled polygons (.json/.yaml)."
    ),
    values: str | None = typer.Option(
        None,
        "--values",
        help="Label value -> class: YAML/JSON file or inline 77=room,115=corridor,179=doorway.",
    ),
    resolution: float | None = typer.Option(None, "--resolution", help="Map m/pixel (image maps)."),
    origin: str | None = typer.Option(
        None, "--origin", help="Map origin X,Y (m) of the lower-left pixel (image maps)."
    ),
    unknown_labels: str = typer.Option(
        "error", "--unknown-labels", help="Label values not in --values: error or unlabeled."
    ),
    seed: int = typer.Option(0, "--seed", help="Random seed (floor plans, routes, noise)."),
    scale: float = typer.Option(1.0, "--scale", help="Run length factor (10: FR-sized runs)."),
    size: float = typer.Option(1.0, "--size", help="Floor plan size factor (--building only)."),
    runs: int = typer.Option(2, "--runs", help="Runs per building (run 0 train, run 1 test)."),
    laser: str = typer.Option(
        "default", "--laser", help=f"Laser preset: {', '.join(LASER_PRESETS)}."
    ),
    angle_min: float | None = typer.Option(None, "--angle-min", help="Angle of beam 0 (deg)."),
    increment: float | None = typer.Option(None, "--increment", help="Beam step (deg)."),
    beams: int | None = typer.Option(None, "--beams", help="Beams per scan."),
    fov: float | None = typer.Option(
        None, "--fov", help="Field of view (deg): beams spread evenly from -FOV/2."
    ),
    max_range: float | None = typer.Option(None, "--max-range", help="Max range (m)."),
    noise: float | None = typer.Option(None, "--noise", help="Range noise std (m)."),
    people: int | None = typer.Option(None, "--people", help="Moving people (dynamic clutter)."),
    p_invalid: float | None = typer.Option(
        None, "--p-invalid", help="Probability of a random invalid return per beam."
    ),
    plot: bool = typer.Option(False, "--plot", help="Also write a PNG per building."),
) -> None:
    """Simulate labelled laser scans: a suite, one building, or runs through a labelled map."""
    chosen = [x is not None for x in (suite, building, map_path)]
    if sum(chosen) > 1:
        raise SimError("give one of --suite, --building or --map")
    if (labels is not None or values is not None) and map_path is None:
        raise SimError("--labels and --values go with --map")
    if size != 1.0 and building is None:
        raise SimError(f"--size {size:g} goes with --building (suites and maps have fixed sizes)")
    las = _laser(laser, angle_min, increment, beams, fov, max_range, noise, people, p_invalid)
    t0 = time.perf_counter()
    if map_path is not None:
        if labels is None or values is None:
            raise SimError("--map needs --labels (label image) and --values (value -> class)")
        if unknown_labels not in ("error", "unlabeled"):
            raise SimError(f"--unknown-labels: expected error or unlabeled, got {unknown_labels!r}")
        polygons = labels.suffix.lower() in (".json", ".yaml", ".yml")
        vals = _values(values, polygons=polygons)
        occ = read_occupancy_map(map_path, resolution=resolution, origin=_origin(origin))
        if polygons:  # labelled polygons (COLD labels.json) rasterised on the map's grid
            classes = {str(k): v for k, v in vals.items()}
            regions = read_label_polygons(labels)
            lab = label_map_from_polygons(regions, classes, like=occ, source=str(labels))
        else:
            lab = read_label_map(labels, vals, like=occ, unknown=unknown_labels)
        s = simulate_map(occ, lab, seed=seed, n_runs=runs, laser=las, scale=scale)
        sets = {str(s.meta["building"]): s}
    elif building is not None:
        s = simulate_building(building, seed=seed, n_runs=runs, laser=las, scale=scale, size=size)
        sets = {str(s.meta["building"]): s}
    else:
        sets = simulate_suite(
            suite or "fr-synthetic", scale=scale, seed=seed, n_runs=runs, laser=las
        )
    elapsed = time.perf_counter() - t0
    output.mkdir(parents=True, exist_ok=True)
    for name, s in sets.items():
        path = write_scanset(s, output / f"{name.replace('/', '_')}.npz")
        err.print(f"wrote {path}")
        if plot:
            from placelab.sim.plot import plot_building

            png = plot_building(s, output / f"{name.replace('/', '_')}.png")
            err.print(f"wrote {png}")
    for table in _tables(sets):
        out.print(table)
    total = sum(len(s) for s in sets.values())
    err.print(f"{total} scans ({las.layout.describe()}) in {elapsed:.1f} s")
