"""``placelab label``: per-scan labels by pose from a labelled map, optionally registered."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import typer

from placelab.cli._common import _check_output, label_values_option, out
from placelab.cli._inputs import load_inputs, reader_options
from placelab.io import (
    LabelFileKind,
    ReaderOptions,
    label_file_kind,
    label_map_from_polygons,
    read_label_map,
    read_label_polygons,
    read_occupancy_map,
    write_label_csv,
)
from placelab.mapping import label_log, plot_labelled_trajectory

#: ``--help`` example.
EPILOG = (
    "Example: placelab label freiburg-101-corrected.log.gz --map Fr101_original.png "
    "--resolution 0.05 --labels training_Fr101.png --values 77=room,115=corridor,179=doorway "
    "-o fr101.csv --register --plot fr101-labels.png"
)


@reader_options(leave_out=("labels",))
def label(
    log: Path = typer.Argument(..., help="A log with poses."),
    map_path: Path = typer.Option(
        ..., "--map", help="Occupancy map the labels belong to: ROS map YAML or an image."
    ),
    labels: Path = typer.Option(
        ..., "--labels", help="Label image of the map's size, or labelled polygons (.json/.yaml)."
    ),
    values: str | None = typer.Option(
        None,
        "--values",
        help="Label values -> classes, e.g. 77=room,115=corridor,179=doorway (or a YAML file); "
        "for polygons optional (their labels are the classes).",
    ),
    output: Path = typer.Option(..., "-o", "--out", help="Label CSV to write."),
    plot: Path | None = typer.Option(
        None,
        "--plot",
        help="Also write a figure: the trajectory coloured by the labels, "
        "over the map and its labels.",
    ),
    register: bool = typer.Option(
        False,
        "--register",
        help="Fit the log -> map similarity transform (scale, rotation, translation) by "
        "matching the scans to the map's walls; refuses a poor fit.",
    ),
    resolution: float | None = typer.Option(
        None,
        "--resolution",
        help="m/pixel of a map given as a bare image (nominal with "
        "--register: the fit finds the scale).",
    ),
    radius: float = typer.Option(
        0.3, "--radius", help="A scan takes the nearest labelled cell within this distance (m)."
    ),
    min_inliers: float = typer.Option(
        0.35,
        "--min-inliers",
        help="With --register: smallest fraction of endpoints within 0.2 m of a wall.",
    ),
    scale_range: str = typer.Option(
        "0.85:1.2", "--scale-range", help="With --register: map metres per log metre, LO:HI."
    ),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Label every scan by the place at its pose in a labelled map (unknown where no
    labelled cell is within --radius, or two classes are equally near); writes
    scan_index,timestamp,x,y,theta,label (what train/classify/score --labels read)."""
    lo, sep, hi = scale_range.partition(":")
    try:
        scales = (float(lo), float(hi if sep else lo))
    except ValueError:
        raise typer.BadParameter(f"{scale_range!r}: expected LO:HI, e.g. 0.85:1.2",
                                 param_hint="--scale-range") from None  # fmt: skip
    _check_output(output, "--out")
    if plot is not None:
        _check_output(plot, "--plot")
    occ = read_occupancy_map(map_path, resolution=resolution)
    if label_file_kind(labels) is LabelFileKind.POLYGONS:
        regions = read_label_polygons(labels)
        classes: dict[str, str | None] = (
            label_values_option(values, polygons=True)
            if values
            else {lab: lab for lab, _ in regions}
        )
        lab_map = label_map_from_polygons(regions, classes, like=occ, source=str(labels))
    else:
        if values is None:
            raise typer.BadParameter("a label image needs --values (e.g. 77=room,...)")
        vals = label_values_option(values, polygons=False)
        lab_map = read_label_map(labels, vals, like=occ, unknown="unlabeled")
    scans = load_inputs([log], reader)
    options = {"scale_range": scales, "min_inlier_fraction": min_inliers} if register else {}
    done = label_log(scans, lab_map, occupancy=occ, register=register, radius=radius, **options)
    write_label_csv(done.scans, output)
    if plot is not None:
        plot_labelled_trajectory(
            done.scans, plot, occupancy=occ, label_map=lab_map,
            transform=None if done.registration is None else done.registration.transform,
            title=f"{log.name}: scans labelled by pose in {labels.name}",
        )  # fmt: skip
        out.print(f"figure {plot}", markup=False)
    if done.registration is not None:
        out.print(f"registration: {done.registration.describe()}", markup=False)
    counts = Counter(str(n) or "unknown" for n in done.scans.label_names)
    f = done.found
    out.print(
        f"{output}: {len(scans)} scans; "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        + f" (unknown: {f.n_far} with no labelled cell within {radius:g} m, {f.n_ties} ties)",
        markup=False,
    )
