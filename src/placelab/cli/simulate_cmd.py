"""``placelab simulate``: labelled scans from procedural buildings or a labelled map."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import typer
from rich.table import Table

from placelab.cli._choices import LaserPreset, UnknownLabels, sensor_lines
from placelab.cli._common import _check_output, err, label_values_option, note, out, usage_errors
from placelab.cli._inputs import ClassesOpt, MapClassOpt, class_choice
from placelab.evaluation import SimulateRequest, simulate_sets
from placelab.io import LabelFileKind, MapSource, label_file_kind
from placelab.scan import ScanSet
from placelab.sim import (
    DEFAULT_PLANS,
    MAP_TOURS,
    NEAR_PATH_M,
    REALISM_BASES,
    REALISM_PARTS,
    STYLES,
    SUITES,
    SimError,
    laser_from,
    realism_from,
)


def _origin(spec: str | None) -> tuple[float, float, float] | None:
    if spec is None:
        return None
    try:
        parts = [float(v) for v in spec.split(",")]
    except ValueError:
        raise typer.BadParameter(f"--origin: expected X,Y (m), got {spec!r}") from None
    if len(parts) not in (2, 3):
        raise typer.BadParameter(f"--origin: expected X,Y (m), got {spec!r}")
    return (parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0)


def _map_source(
    map_path: Path,
    labels: Path | None,
    values: str | None,
    resolution: float | None,
    origin: str | None,
    unknown_labels: UnknownLabels,
) -> MapSource:
    """``--map``, ``--labels``, ``--values``, ``--resolution``, ``--origin`` and
    ``--unknown-labels`` as the request's map record."""
    if labels is None or values is None:
        raise typer.BadParameter("--map needs --labels (label image) and --values (value -> class)")
    polygons = label_file_kind(labels) is LabelFileKind.POLYGONS
    return MapSource(
        map_path, labels, label_values_option(values, polygons=polygons),
        resolution=resolution, origin=_origin(origin),
        unknown="error" if unknown_labels is UnknownLabels.error else "unlabeled",
    )  # fmt: skip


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


EPILOG = (
    "Presets of --sensor: "
    + "  |  ".join(sensor_lines())
    + ".  Example: placelab simulate --building fr52 --sensor intel --scale 0.3 -o sim/"
    + ".  Ablation: placelab simulate --sensor intel --without people,clutter -o sim/"
)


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
        help="Label value -> class: a YAML/JSON file, or inline VALUE=CLASS pairs separated "
        "by commas: 77=room,115=corridor,179=doorway.",
    ),
    resolution: float | None = typer.Option(None, "--resolution", help="Map m/pixel (image maps)."),
    origin: str | None = typer.Option(
        None, "--origin", help="Map origin X,Y (m) of the lower-left pixel (image maps)."
    ),
    unknown_labels: UnknownLabels = typer.Option(
        UnknownLabels.error, "--unknown-labels", help="What label values not in --values become."
    ),
    seed: int = typer.Option(0, "--seed", help="Random seed (floor plans, routes, noise)."),
    scale: float | None = typer.Option(
        None,
        "--scale",
        help="Run length factor: the number of tours through the building per run (1: one "
        "tour; 10: ten tours, FR-sized runs; 0.3: a partial tour). Default: 1, and "
        f"{MAP_TOURS:g} for a --map (one tour of a real map is too few scans to learn from).",
    ),
    plans: int | None = typer.Option(
        None,
        "--plans",
        help=f"Floor plans per style of a suite, each driven --scale / --plans (default "
        f"{DEFAULT_PLANS} for a suite: three of each style; 1: the suite's own three "
        f"buildings, as the experiments use it). Models trained on more plans vary less with "
        f"the seed and score higher on real logs (docs/simulator.md).",
    ),
    size: float = typer.Option(
        1.0,
        "--size",
        help="Floor plan size factor, 0.5 to 4 (--building only): multiplies the corridor "
        "lengths (1: compact/fr52 ~25 x 22 m, long/fr79 ~60 x 16 m, hall/fr101 ~40 x 25 m).",
    ),
    runs: int = typer.Option(
        2,
        "--runs",
        help="Runs per building. placelab train uses every run of its inputs (and validates "
        "by holding out whole runs); the experiments of evaluate train on run 0 and test on "
        "run 1.",
    ),
    sensor: LaserPreset = typer.Option(
        LaserPreset("default"), "--sensor", help="Simulated laser preset (listed below)."
    ),
    laser_alias: LaserPreset | None = typer.Option(
        None, "--laser", hidden=True, help="Deprecated name of --sensor."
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
    realism: str = typer.Option(
        "default",
        "--realism",
        help=f"Domain randomisation: {', '.join(REALISM_BASES)} (default: every part but "
        "keyframes, open_halls and corridor_corners; none: the clean simulator).",
    ),
    without: str | None = typer.Option(
        None,
        "--without",
        help=f"Realism parts to switch off, comma separated: {', '.join(REALISM_PARTS)}; "
        "e.g. --without people,clutter.",
    ),
    corridor_turns: float | None = typer.Option(
        None,
        "--corridor-turns",
        help="Turns on the spot in corridors per metre of corridor driven, towards a side "
        "wall and back (default: the realism's own).",
    ),
    open_halls: bool = typer.Option(
        False,
        "--open-halls",
        help="Halls as open as real open areas: pillars, no furniture, no clutter in their "
        "open space (the realism part open_halls; off by default, docs/simulator.md).",
    ),
    corridor_corners: bool = typer.Option(
        False,
        "--corridor-corners",
        help="Procedural buildings: corridors that turn the corner at the main corridor's free "
        "ends (the realism part corridor_corners; off by default, docs/simulator.md).",
    ),
    furnished: bool | None = typer.Option(
        None,
        "--furnished/--bare",
        help="--map: the map's cells already hold the furniture (built from laser scans), so "
        "no clutter is simulated on top; --bare: a floor plan without furniture, clutter "
        "added (default: furnished when speckled with small occupied pieces, as a SLAM or "
        "mapbuild map of a real robot's scans is).",
        show_default=False,
    ),
    near: Path | None = typer.Option(
        None,
        "--near",
        help="--map: a log of a real robot in the map's frame (a map mapbuild built from it "
        "is): the runs' waypoints stay within --near-m of its poses, where a robot of this "
        "building drives, not in the free space its laser only saw.",
        show_default=False,
    ),
    near_m: float = typer.Option(
        NEAR_PATH_M, "--near-m", help="--near: how far from the log's poses a waypoint may lie (m)."
    ),
    classes: ClassesOpt = None,
    map_class: MapClassOpt = None,
    plot: bool = typer.Option(False, "--plot", help="Also write a PNG per building."),
) -> None:
    """Simulate labelled laser scans: a suite, one building, or runs through a labelled map."""
    _check_output(output, "--out", folder=True)
    # the library's own checks name its parameters (n_runs, scale=, resolution=): check here
    # first so that the message names the option
    if runs < 1:
        raise typer.BadParameter(f"expected at least 1 run, got {runs}", param_hint="--runs")
    if scale is not None and not (math.isfinite(scale) and scale > 0):
        raise typer.BadParameter(f"expected a factor > 0, got {scale:g}", param_hint="--scale")
    if plans is not None and plans < 1:
        raise typer.BadParameter(f"expected at least 1 plan, got {plans}", param_hint="--plans")
    if plans is not None and (building is not None or map_path is not None):
        raise typer.BadParameter(
            f"--plans {plans} goes with a suite (a --building or a --map is one plan)"
        )
    if plans is None:
        plans = DEFAULT_PLANS if building is None and map_path is None else 1
    if not 0.5 <= size <= 4.0:
        raise typer.BadParameter(f"expected 0.5 to 4, got {size:g}", param_hint="--size")
    if (
        map_path is not None
        and map_path.suffix.lower() not in (".yaml", ".yml")
        and resolution is None
    ):
        raise typer.BadParameter(
            f"{map_path} is an image without a ROS map YAML; give its metres per pixel, e.g. "
            f"--resolution 0.05",
            param_hint="--resolution",
        )
    chosen = [x is not None for x in (suite, building, map_path)]
    if sum(chosen) > 1:
        raise typer.BadParameter("give one of --suite, --building or --map")
    if (labels is not None or values is not None) and map_path is None:
        raise typer.BadParameter("--labels and --values go with --map")
    if furnished is not None and map_path is None:
        flag = "--furnished" if furnished else "--bare"
        raise typer.BadParameter(f"{flag} goes with --map (a suite or a building is a bare plan)")
    if near is not None and map_path is None:
        raise typer.BadParameter("--near goes with --map (a log's poses in that map's frame)")
    if not (math.isfinite(near_m) and near_m > 0):
        raise typer.BadParameter(f"expected metres > 0, got {near_m:g}", param_hint="--near-m")
    if size != 1.0 and building is None:
        raise typer.BadParameter(
            f"--size {size:g} goes with --building (suites and maps have fixed sizes)"
        )
    if laser_alias is not None:
        # kept because published commands use it; --laser elsewhere is the CARMEN laser
        err.print(
            f"note: simulate --laser is now --sensor (--sensor {laser_alias.value}); --laser "
            f"names the CARMEN front/rear laser in the other commands",
            markup=False,
        )
        sensor = laser_alias
    if fov is not None and (angle_min is not None or increment is not None):
        raise typer.BadParameter("--fov cannot be combined with --angle-min/--increment")
    las = laser_from(
        sensor.value, angle_min=angle_min, increment=increment, n_beams=beams, fov=fov,
        max_range=max_range, noise_std=noise, n_people=people, p_invalid=p_invalid,
    )  # fmt: skip
    if realism not in REALISM_BASES:
        raise typer.BadParameter(
            f"{realism!r}; expected one of {', '.join(REALISM_BASES)}", param_hint="--realism"
        )
    parts = [p.strip() for p in (without or "").split(",") if p.strip()]
    try:
        real = realism_from(realism, parts)
    except SimError as exc:  # the message names the valid parts
        raise typer.BadParameter(str(exc), param_hint="--without") from None
    if corridor_turns is not None:
        if not (math.isfinite(corridor_turns) and corridor_turns >= 0):
            raise typer.BadParameter(
                f"expected turns per metre >= 0, got {corridor_turns:g}",
                param_hint="--corridor-turns",
            )
        real = replace(real, corridor_turns_per_m=corridor_turns)
    if open_halls:
        real = replace(real, open_halls=True)
    if corridor_corners:
        real = replace(real, corridor_corners=True)
    request = SimulateRequest(
        output=output, suite=suite, building=building, seed=seed, n_runs=runs, laser=las,
        scale=scale, size=size, realism=real, plans=plans, plot=plot, furnished=furnished,
        near=near, near_m=near_m,
        map=None if map_path is None else _map_source(
            map_path, labels, values, resolution, origin, unknown_labels
        ),
        classes=class_choice(classes, map_class),
    )  # fmt: skip
    with usage_errors():
        res = simulate_sets(request, notify=note)
    for table in _tables(dict(res.sets)):
        out.print(table)
    err.print(res.summary)
