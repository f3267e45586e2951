"""``placelab demo``: the whole pipeline on built-in simulated data, no files, no network."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import typer
from rich.table import Table

from placelab.cli._common import RichProgress, _check_output, err, out
from placelab.evaluation import DEMO_SCALE, run_demo, summary_rows

#: ``--help`` example.
EPILOG = "Example: placelab demo --quick -o placelab-report"


def demo(
    output: Path = typer.Option(Path("placelab-report"), "-o", "--out", help="Report folder."),
    seed: int = typer.Option(0, "--seed", help="Seed of the simulated buildings and runs."),
    scale: float = typer.Option(
        DEMO_SCALE,
        "--scale",
        help="Run length factor of the simulator (as in placelab simulate --scale).",
    ),
    quick: bool = typer.Option(False, "--quick", help="A smaller, faster run (scale x 0.3)."),
) -> None:
    """Simulate the fr-synthetic suite, train the SVM baselines and DBMM, run the seed's
    Tables III-V and write a report (report.md, results.json, CSV, figures)."""
    _check_output(output, "--out", folder=True)
    t0 = time.perf_counter()
    err.print(
        f"placelab demo: simulating fr-synthetic (scale {scale:g}{', quick' if quick else ''}), "
        f"seed {seed}; report -> {output}/",
        markup=False,
    )
    with RichProgress("demo") as prog:
        res, report = run_demo(
            output,
            seed=seed,
            scale=scale,
            quick=quick,
            progress=prog,
            command=["placelab", *sys.argv[1:]],
        )
    table = Table(title="F-bar [%]: best single SVM vs DBMM (test data)")
    table.add_column("protocol")
    table.add_column("train -> test")
    table.add_column("best SVM", justify="right")
    table.add_column("DBMM", justify="right")
    table.add_column("DBMM - SVM", justify="right")
    for r in summary_rows(res):
        table.add_row(
            r.protocol,
            r.split,
            f"{r.svm_f_bar:.1f} ({r.svm_method})",
            f"{r.dbmm_f_bar:.1f}",
            f"{r.dbmm_f_bar - r.svm_f_bar:+.1f}",
        )
    out.print(table)
    out.print(f"report: {report}  ({time.perf_counter() - t0:.0f} s)", markup=False)
