"""``placelab evaluate``: run experiments (TOML files or names) and write a report folder."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from placelab.cli._common import RichProgress, _check_output, note, out
from placelab.cli._inputs import reader_options
from placelab.evaluation import (
    SCHEDULER_ENV,
    EvaluateRequest,
    evaluate_experiments,
    list_experiments,
    load_experiment,
)
from placelab.io import ReaderOptions

#: ``--help`` example.
EPILOG = (
    "Example: placelab evaluate --list   |   placelab evaluate seed-tables --scale 0.3 -o"
    " report/   |   placelab evaluate intel-real --data datasets-raw/"
)


@reader_options(only=("format", "labels", "skip_bad", "range_max"))
def evaluate(
    experiments: list[str] = typer.Argument(
        None, help="Experiment TOML files or names (see --list); default: demo."
    ),
    output: Path = typer.Option(Path("placelab-report"), "-o", "--out", help="Report folder."),
    data: Path | None = typer.Option(
        None, "--data", help="Folder of the real data (datasets-raw) for fr-maps / intel-real."
    ),
    real_labels: Path | None = typer.Option(
        None,
        "--real-labels",
        help="Folder of placelab's own label CSVs for real logs (benchmarks/real-labels of "
        "the source tree, its default), for experiments over labelled real logs (sim2real).",
    ),
    logs: Path | None = typer.Option(
        None,
        "--logs",
        help="A TOML file of [[logs]] entries (name, log, labels or own_labels, sensor): the "
        "labelled real logs of experiments over real logs (sim2real), instead of their own "
        "list; paths as in the experiment (log and labels under --data).",
    ),
    inputs: list[Path] = typer.Option(
        None,
        "--input",
        "-i",
        help="Scan-set files (or logs) to evaluate on instead of the "
        "experiment's data; each file is one building, its runs are the drives.",
    ),
    seed: int | None = typer.Option(None, "--seed", help="Override the experiment's seed."),
    scale: float | None = typer.Option(
        None, "--scale", help="Multiply the size of simulated data by this factor."
    ),
    repetitions: int | None = typer.Option(None, "--repetitions", help="Override repetitions."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Draw the figures."),
    list_: bool = typer.Option(False, "--list", help="List the known experiments and exit."),
    jobs: int = typer.Option(
        1, "--jobs", "-j", help="Fits run in parallel on this many local cores (-1: all)."
    ),
    scheduler: str | None = typer.Option(
        None,
        "--scheduler",
        help=f"Run the fits on the Dask cluster of this scheduler (tcp://host:8786; default "
        f"${SCHEDULER_ENV}); needs placelab[dask]. Results equal a local run.",
    ),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Run experiments (Tables III-V of Premebida et al., IROS 2015, and more) and write
    report.md, results.json, metrics.csv, per-scan predictions and figures to the report
    folder."""
    known = list_experiments()
    if list_:
        out.print(
            "demo  (built in; placelab demo)\n    Premebida et al. (IROS 2015) Tables III-V on "
            "the simulated fr-synthetic suite, smaller and once",
            markup=False,
        )
        for name, path in known.items():
            exp = load_experiment(name)
            desc = " ".join(exp.description.split())
            out.print(f"{name}  ({path.name})\n    {exp.title}\n    {desc}", markup=False)
        return
    _check_output(output, "--out", folder=True)
    if jobs == 0 or jobs < -1:
        raise typer.BadParameter(
            f"expected a positive number or -1, got {jobs}", param_hint="--jobs"
        )
    request = EvaluateRequest(
        experiments=tuple(experiments or ["demo"]), output=output, data=data,
        real_labels=real_labels, logs=logs, inputs=tuple(inputs or ()), reader=reader,
        seed=seed, scale=scale, repetitions=repetitions, figures=figures, jobs=jobs,
        scheduler=scheduler, command=("placelab", *sys.argv[1:]),
    )  # fmt: skip
    res = evaluate_experiments(request, progress=RichProgress, notify=note)
    for line in res.lines:
        out.print(line, markup=False)
