"""``placelab map``: a semantic map (where each kind of place is) from a classified run."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._choices import AlignMethod
from placelab.cli._common import _check_output, out
from placelab.cli._inputs import expand_inputs, load_inputs, reader_options
from placelab.cli._models import KeepClassesOpt, ModelOpt, ResampleOpt, model_for_input
from placelab.io import ReaderOptions
from placelab.mapping import map_scans

#: ``--help`` example.
EPILOG = (
    "Example: placelab map intel-corrected.log.gz -m model.skops -o intel-map/ --view"
)


@reader_options(leave_out=("labels",))
def map_(
    inputs: list[Path] = typer.Argument(..., help="Logs or scan sets with poses."),
    model: ModelOpt = None,
    output: Path = typer.Option(
        Path("semantic-map"), "-o", "--out", help="Folder to write the map files into."
    ),
    resolution: float = typer.Option(0.1, "--resolution", help="Cell side (m)."),
    radius: float = typer.Option(
        0.5, "--radius", help="Cells within this distance (m) of each pose get its vote."
    ),
    view: bool = typer.Option(
        False, "--view", help="Also vote for the free cells each scan sees (up to --view-range)."
    ),
    view_range: float = typer.Option(4.0, "--view-range", help="With --view: how far (m)."),
    smooth: bool = typer.Option(
        False, "--smooth", help="Condition each scan on its whole run (forward-backward)."
    ),
    lag: float | None = typer.Option(
        None,
        "--lag",
        min=0.0,
        metavar="METRES",
        help="Fixed lag: condition each scan on the next METRES metres of its run.",
    ),
    align: AlignMethod = typer.Option(
        AlignMethod.none,
        "--align",
        help="Label-free alignment of the input's features onto the model's training "
        "statistics (see classify --align).",
    ),
    reader: ReaderOptions = ReaderOptions(),
    resample: ResampleOpt = False,
    classes: KeepClassesOpt = None,
) -> None:
    """Classify a run and accumulate the class beliefs onto a grid: ROS map_server YAML + PNG
    coloured by class, a label image, per-class probability layers (.npz) and a figure."""
    if resolution <= 0 or radius < 0 or view_range <= 0:
        raise typer.BadParameter(
            f"expected --resolution > 0, --radius >= 0 and --view-range > 0 (m), got "
            f"{resolution}, {radius} and {view_range}"
        )
    _check_output(output, "--out", folder=True)  # before the work, not after it
    scans = load_inputs(expand_inputs(list(inputs)), reader)
    clf, scans, _ = model_for_input(model, scans, resample=resample, classes=classes)
    files = map_scans(
        clf, scans, output, resolution=resolution, radius=radius,
        mode="view" if view else "trajectory", view_range=view_range, smooth=smooth,
        lag_m=lag, align=align.value,
    )  # fmt: skip
    out.print(
        f"{files.yaml}: semantic map of {len(scans)} scans ({', '.join(clf.classes_)}); "
        f"layers {files.layers.name}, figure {files.figure.name if files.figure else '-'}",
        markup=False,
    )
