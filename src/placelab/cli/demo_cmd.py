"""``placelab demo``: the whole pipeline on built-in simulated data, no files, no network."""

from __future__ import annotations

import sys
import time
from itertools import groupby
from pathlib import Path

import typer

from placelab.cli._common import RichProgress, _check_output, err, out
from placelab.evaluation import (
    DEMO_SCALE,
    SUMMARY_METHODS,
    SummaryRow,
    run_demo,
    summary_rows,
)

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
    """Simulate the fr-synthetic suite, train the SVM baselines, the paper's DBMM, the HMM and
    the learned DBMM, run the paper's Tables III-V and write a report (report.md,
    results.json, summary.csv, CSVs, figures)."""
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
    rows = summary_rows(res)
    # plain aligned lines (not a rich table): they fit an 80-column terminal and stay greppable
    out.print(
        "F-bar % (doorway recall %) on the test runs: the best single SVM, the paper's DBMM, "
        "the HMM baseline and the learned DBMM (placelab's recommended model)",
        markup=False,
    )
    head = f"{'train -> test':<24}{'best SVM':>17}" + "".join(f"{m:>13}" for m in SUMMARY_METHODS)
    out.print(head, markup=False)
    for (_, split), group in groupby(rows, key=lambda r: (r.protocol, r.split)):
        cells = {("best" if r.best_svm else r.method): r for r in group}

        def fmt(r: SummaryRow | None) -> str:
            if r is None:
                return "-"
            door = "" if r.doorway_recall is None else f" ({r.doorway_recall:.0f})"
            return f"{r.fbar:.1f}{door}"

        best = cells.get("best")
        best_txt = "-" if best is None else f"{best.method} {fmt(best)}"
        line = f"{split:<24}{best_txt:>17}" + "".join(
            f"{fmt(cells.get(m)):>13}" for m in SUMMARY_METHODS
        )
        out.print(line, markup=False)
    out.print(f"report: {report}  ({time.perf_counter() - t0:.0f} s)", markup=False)
