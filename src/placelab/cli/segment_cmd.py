"""``placelab segment``: rooms, corridors and doorways of an occupancy map, with no labels."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import typer

from placelab.cli._common import _check_output, out
from placelab.mapping import SegmentParams, SegmentRequest, segment_map_file

#: ``--help`` example.
EPILOG = (
    "Example: placelab segment mapdir/map.yaml -o labels.png --plot segmentation.png; then "
    "placelab simulate --map mapdir/map.yaml --labels labels.png "
    "--values 77=room,115=corridor,179=doorway -o sim/"
)

_FIELDS = {f.name: f for f in dataclasses.fields(SegmentParams)}
_PARAM_HELP = (
    "Method parameter NAME=VALUE (m), repeatable: "
    + ", ".join(f"{name} ({fld.default})" for name, fld in _FIELDS.items())
    + "; docs/segmentation.md explains each."
)


def _params(specs: list[str]) -> SegmentParams:
    values: dict[str, float] = {}
    for spec in specs:
        name, sep, value = spec.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in _FIELDS:
            raise typer.BadParameter(
                f"{spec!r}: expected NAME=VALUE with NAME one of {sorted(_FIELDS)}",
                param_hint="--param",
            )
        try:
            values[name] = float(value)
        except ValueError:
            raise typer.BadParameter(
                f"{spec!r}: {value!r} is not a number (m)", param_hint="--param"
            ) from None
    return SegmentParams(**values)


def segment(
    map_path: Path = typer.Argument(
        ..., help="Occupancy map: ROS map YAML, or an image (with --resolution)."
    ),
    output: Path = typer.Option(
        ..., "-o", "--out", help="Label image to write (PNG; a .yaml with its geometry beside)."
    ),
    plot: Path | None = typer.Option(
        None, "--plot", help="Also write a figure of the segmentation over the map (PNG/PDF)."
    ),
    resolution: float | None = typer.Option(
        None, "--resolution", help="Map m/pixel (image maps; overrides the YAML's)."
    ),
    param: list[str] = typer.Option(
        [],
        "--param",
        help=_PARAM_HELP,
    ),
) -> None:
    """Segment an occupancy map into rooms, corridors and doorways with no labels: a label
    image with the values 77 room, 115 corridor, 179 doorway (0 none), which simulate --map
    and classify --labels take."""
    if (
        map_path.suffix.lower() not in (".yaml", ".yml")
        and map_path.is_file()
        and resolution is None
    ):
        raise typer.BadParameter(
            f"{map_path} is an image without a ROS map YAML; give its metres per pixel, e.g. "
            f"--resolution 0.05",
            param_hint="--resolution",
        )
    if output.suffix.lower() != ".png":
        raise typer.BadParameter(f"{output}: expected a .png label image", param_hint="--out")
    params = _params(param)
    _check_output(output, "--out")
    if plot is not None:
        _check_output(plot, "--plot")
    res = segment_map_file(
        SegmentRequest(map_path, output, plot=plot, resolution=resolution, params=params)
    )
    for line in res.lines:
        out.print(line, markup=False)
