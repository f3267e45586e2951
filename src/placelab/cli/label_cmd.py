"""``placelab label``: per-scan labels by pose from a labelled map, optionally registered."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._common import _check_output, label_values_option, note, out, usage_errors
from placelab.cli._inputs import reader_options
from placelab.io import LabelFileKind, MapSource, ReaderOptions, label_file_kind
from placelab.mapping import LabelRequest, label_log_files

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
    polygons = label_file_kind(labels) is LabelFileKind.POLYGONS
    if not polygons and values is None:
        raise typer.BadParameter("a label image needs --values (e.g. 77=room,...)")
    source = MapSource(
        map_path, labels, resolution=resolution, unknown="unlabeled",
        values=label_values_option(values, polygons=polygons) if values else None,
    )  # fmt: skip
    request = LabelRequest(
        log, source, output, plot=plot, reader=reader, register=register, radius=radius,
        min_inliers=min_inliers, scale_range=scales,
    )  # fmt: skip
    with usage_errors():
        res = label_log_files(request, notify=note)
    for line in res.lines:
        out.print(line, markup=False)
