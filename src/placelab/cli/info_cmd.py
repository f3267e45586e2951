"""``placelab info``: what is in an input file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import typer

from placelab.cli._common import out
from placelab.io.auto import read_scans


def info(
    input: Path = typer.Argument(..., help="Input file (scan-set .npz, robot log, bag)."),
    format: str | None = typer.Option(None, "--format", help="Input format (default: by name)."),
) -> None:
    """Describe an input: scans, beams, field of view, range limits, poses, duration, classes."""
    scans = read_scans(input, format=format)
    ts = scans.timestamps
    finite = ts[np.isfinite(ts)]
    duration = f"{finite.max() - finite.min():.1f} s" if finite.size > 1 else "unknown"
    out.print(f"[bold]{input}[/bold]")
    out.print(f"  scans:      {len(scans)}")
    out.print(f"  beams:      {scans.layout.describe()}")
    out.print(f"  fov:        {math.degrees(scans.layout.fov):.1f} deg")
    out.print(f"  range:      {scans.range_min:g} .. {scans.range_max:g} m")
    out.print(f"  poses:      {'yes' if scans.has_poses else 'no'}")
    out.print(f"  duration:   {duration}")
    out.print(f"  runs:       {', '.join(scans.run_names)}")
    for key, value in scans.meta.items():
        if isinstance(value, str | int | float):
            out.print(f"  {key + ':':<11} {value}")
    if scans.class_names:
        for run, counts in scans.class_counts().items():
            summary = ", ".join(f"{c} {n}" for c, n in counts.items())
            out.print(f"  labels {run}: {summary}", markup=False)
