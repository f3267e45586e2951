"""``placelab mapbuild``: an occupancy map (ROS map_server YAML + PNG) from a log with poses."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._common import _check_output, out
from placelab.cli._inputs import reader_options
from placelab.io import ReaderOptions
from placelab.mapping import OccupancyParams, mapbuild

#: ``--help`` example.
EPILOG = (
    "Example: placelab mapbuild csail-corrected.log.gz -o csail-map/ --plot csail-map.png"
)


@reader_options(leave_out=("labels",))
def mapbuild_(
    log: Path = typer.Argument(
        ...,
        help="A log with poses (corrected CARMEN, ROBOTLASER1 + "
        "VERTEX2, a bag with odometry or tf, a scan set).",
    ),
    output: Path = typer.Option(..., "-o", "--out", help="Folder to write map.yaml + map.png."),
    resolution: float = typer.Option(0.05, "--resolution", help="Cell side (m)."),
    max_range: float = typer.Option(
        30.0, "--max-range", help="Readings longer than this (m) mark free space only."
    ),
    free_cap: float = typer.Option(
        10.0, "--free-cap", help="No-return readings mark cells free up to this far (m)."
    ),
    name: str = typer.Option("map", "--name", help="Stem of the map files."),
    plot: Path | None = typer.Option(None, "--plot", help="Also write a figure (map + path)."),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Ray-cast log-odds occupancy mapping: free along each beam, occupied at its end;
    no-return readings free up to --free-cap. Writes a ROS map_server map (the files
    simulate --map and map read)."""
    _check_output(output, "--out", folder=True)
    if plot is not None:
        _check_output(plot, "--plot")
    params = OccupancyParams(resolution=resolution, max_range=max_range, free_cap=free_cap)
    built = mapbuild(
        log, output, params=params, name=name, figure=plot, format=reader.format,
        **reader.reader_kwargs(),
    )  # fmt: skip
    g = built.grid
    occ = g.to_map()
    h, w = g.shape
    out.print(
        f"{built.yaml}: {w} x {h} cells of {g.resolution:g} m from {g.n_scans} scans "
        f"({g.n_beams} readings); occupied {int(occ.occupied.sum())}, free "
        f"{int(occ.free.sum())} cells"
        + (f"; {g.n_skipped_scans} scans without a pose left out" if g.n_skipped_scans else "")
        + (f"; figure {built.figure}" if built.figure else ""),
        markup=False,
    )
