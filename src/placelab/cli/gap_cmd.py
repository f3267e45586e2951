"""``placelab gap``: how far simulated scans are from real logs (no labels needed)."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._choices import InvalidPolicy
from placelab.cli._common import _check_output, note, out
from placelab.cli._inputs import reader_options
from placelab.evaluation import GapRequest, measure_gap_files
from placelab.features import FeatureConfig
from placelab.io import ReaderOptions

#: ``--help`` example.
EPILOG = "Example: placelab gap sim/ intel-corrected.log.gz --range-cap 10 --plot gap.png"


@reader_options(only=("format", "skip_bad", "layout", "laser", "range_max"))
def gap(
    sim: Path = typer.Argument(..., help="Simulated scans: a scan-set file or a folder of them."),
    real: list[Path] = typer.Argument(..., help="Real logs (each one is scored on its own)."),
    output: Path | None = typer.Option(None, "-o", "--out", help="Write the gaps as JSON."),
    plot: Path | None = typer.Option(
        None,
        "--plot",
        help="Bar chart of the most different features (PNG; with several real logs one "
        "file per log, named <plot>-<log>.png).",
    ),
    range_cap: float | None = typer.Option(
        None, "--range-cap", help="Cap ranges at this many metres before the features."
    ),
    invalid_policy: InvalidPolicy = typer.Option(
        InvalidPolicy("range_max"), "--invalid-policy", help="What replaces invalid readings."
    ),
    top: int = typer.Option(5, "--top", help="Features listed per real log on stdout."),
    cv: int = typer.Option(5, "--cv", help="Folds of the sim-vs-real classifier."),
    seed: int = typer.Option(0, "--seed", help="Seed of the folds and the subsample."),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Domain gap of simulated scans against each real log: the cross-validated AUC of a
    classifier telling them apart (0.5 = indistinguishable) and the features that differ most
    (standardised mean difference d = (real - sim) / pooled std)."""
    if output is not None:  # outputs checked before the work, not after it
        _check_output(output, "--out")
    if plot is not None:
        _check_output(plot, "--plot")
    request = GapRequest(
        sim, tuple(real), output=output, plot=plot, top=top, cv=cv, seed=seed, reader=reader,
        config=FeatureConfig(invalid_policy=invalid_policy.value, range_cap=range_cap),
    )  # fmt: skip
    res = measure_gap_files(request, notify=note)
    for line in res.lines:
        out.print(line, markup=False)
