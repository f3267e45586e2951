"""``placelab score``: per-class precision, recall, F-measure of predictions CSVs."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._choices import ScoreBy
from placelab.cli._common import _check_output, err, out
from placelab.evaluation import format_score, plot_score, score_predictions

EPILOG = (
    "Example: placelab score pred.csv --labels intel-labels.csv   |   two models side by "
    "side: placelab score svm.csv dbmm.csv --labels "
    "labels.csv --plot confusion.png"
)


def score(
    predictions: list[Path] = typer.Argument(
        ..., help="Predictions CSVs written by placelab classify (several: side by side)."
    ),
    labels: Path | None = typer.Option(
        None,
        "--labels",
        help="True labels: a CSV (scan_index or timestamp, label), a labelled map or labelled "
        "polygons, as for classify (default: the CSV's true_label column, written by "
        "classify --labels).",
    ),
    by: ScoreBy = typer.Option(
        ScoreBy.file, "--by", help="One score per input file, or per run of each file."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of the table."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Also draw the confusion matrices (PNG)."
    ),
) -> None:
    """Score predictions against true labels: per-class precision, recall, F-measure and
    support, F-bar (mean F-measure over the classes present), accuracy and the confusion
    matrix, in percent. Scans without a true label (unknown, unlabelled, no row) are left out
    and counted; scans of a class the model does not know count as errors and are named
    (classify --labels scores by the same rule)."""
    if plot is not None:
        _check_output(plot, "--plot")
    report = score_predictions(predictions, labels=labels, by_run=by is ScoreBy.run)
    if as_json:
        typer.echo(report.to_json())
    else:
        out.print(format_score(report), markup=False, highlight=False)
    if plot is not None:
        err.print(f"wrote {plot_score(report, plot)}", markup=False)
