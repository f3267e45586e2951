"""``placelab evaluate``: run experiments (TOML files or names) and write a report folder."""

from __future__ import annotations

import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import typer

from placelab.cli._common import RichProgress, _check_output, out
from placelab.cli._inputs import load_inputs, reader_options
from placelab.evaluation import (
    SCHEDULER_ENV,
    Components,
    dask_backend,
    demo_experiment,
    group_buildings,
    list_experiments,
    load_experiment,
    read_real_logs_file,
    run_experiment,
    scheduler_address,
    write_report,
)
from placelab.io import ReaderOptions
from placelab.scan import ScanSet

#: ``--help`` example.
EPILOG = (
    "Example: placelab evaluate --list   |   placelab evaluate seed-tables --scale 0.3 -o"
    " report/   |   placelab evaluate intel-real --data datasets-raw/"
)


def _input_loader(paths: list[Path], reader: ReaderOptions) -> Any:
    """A data loader for the runner: every input file is one building (its meta or stem)."""
    data = group_buildings((load_inputs([p], reader), p.stem) for p in paths)

    def load(spec: Any, seed: int) -> dict[str, ScanSet]:
        return data

    return load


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
    names = experiments or ["demo"]
    real_logs = None if logs is None else read_real_logs_file(logs)
    loaded = []
    for name in names:
        exp = (
            demo_experiment()
            if name == "demo" and name not in known and not Path(name).exists()
            else load_experiment(name)
        )
        exp = exp.with_overrides(
            seed=seed,
            scale=scale,
            repetitions=repetitions,
            data_root=None if data is None else str(data),
            paths=[str(p) for p in inputs] if inputs else None,
            labels_root=None if real_labels is None else str(real_labels),
            logs=None if logs is None else real_logs,
        )
        loaded.append(exp)
    components = Components()
    if inputs:
        components.load_data = _wrap_inputs(
            components.load_data,
            _input_loader(list(inputs), reader),
        )
    if jobs == 0 or jobs < -1:
        raise typer.BadParameter(
            f"expected a positive number or -1, got {jobs}", param_hint="--jobs"
        )
    address = scheduler_address(scheduler)
    results = []
    with dask_backend(address) if address else nullcontext(jobs) as n_jobs:
        for exp in loaded:
            with RichProgress(exp.name) as prog:
                results.append(
                    run_experiment(exp, components=components, progress=prog, n_jobs=n_jobs)
                )
    report = write_report(results, output, figures=figures, command=["placelab", *sys.argv[1:]])
    for res in results:
        for t in res.tables:
            best = max(t.cells.items(), key=lambda kv: kv[1].f_bar.mean, default=None)
            if best is not None:
                (s, m), c = best
                out.print(
                    f"{res.experiment.name} table {t.spec.id}: best F-bar "
                    f"{c.f_bar.mean:.1f} % ({res.labels.get(m, m)} on {s})",
                    markup=False,
                )
    out.print(f"report: {report}", markup=False)


def _wrap_inputs(default: Any, inputs_loader: Any) -> Any:
    """Evaluation data from the --input files; [train_data] still from the experiment."""

    def load(spec: Any, seed: int) -> dict[str, ScanSet]:
        return inputs_loader(spec, seed) if spec.source == "scansets" else default(spec, seed)

    return load
