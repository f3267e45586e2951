"""Running experiments named on a command line and writing their report, as ``placelab
evaluate`` promises: the experiments loaded and overridden, the input files as their data, the
fits local or on a Dask cluster, the report folder written.

:func:`evaluate_experiments` takes an :class:`EvaluateRequest` (what the command line says,
typed) and returns an :class:`EvaluateResult`; the command only parses its options and prints
the result.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from placelab.evaluation.cluster import dask_backend, scheduler_address
from placelab.evaluation.data import group_buildings
from placelab.evaluation.demo import demo_experiment
from placelab.evaluation.experiment import (
    Experiment,
    list_experiments,
    load_experiment,
    read_real_logs_file,
)
from placelab.evaluation.report import write_report
from placelab.evaluation.results import ExperimentResult
from placelab.evaluation.runner import Components, Progress, run_experiment
from placelab.io import ReaderOptions, read_inputs
from placelab.scan import ScanSet


@dataclass(frozen=True)
class EvaluateRequest:
    """Which experiments to run with which overrides, and where to write the report.

    Attributes
    ----------
    experiments : tuple of str, default=("demo",)
        Experiment TOML files or names (:func:`list_experiments`); ``"demo"``: the built-in
        demo unless a file or an experiment has that name.
    output : Path, default=Path("placelab-report")
        The report folder.
    data : Path or None, default=None
        Folder of the real data the experiments read (their ``data_root``).
    real_labels : Path or None, default=None
        Folder of the labels of the labelled real logs (their ``labels_root``).
    logs : Path or None, default=None
        A file listing labelled real logs (:func:`read_real_logs_file`), instead of the
        experiments' own.
    inputs : tuple of Path, default=()
        Scan-set files or logs as the experiments' data, each one building.
    reader : ReaderOptions, default=ReaderOptions()
        How ``inputs`` are read.
    seed : int or None, default=None
        Overrides the experiments' seed.
    scale : float or None, default=None
        Multiplies the size of simulated data.
    repetitions : int or None, default=None
        Overrides the experiments' repetitions.
    figures : bool, default=True
        Draw the figures.
    jobs : int, default=1
        Fits in parallel on this many local cores (-1: all).
    scheduler : str or None, default=None
        A Dask scheduler address (None: :func:`scheduler_address`'s environment default).
    command : tuple of str, default=()
        The command line, written into the report.
    """

    experiments: tuple[str, ...] = ("demo",)
    output: Path = Path("placelab-report")
    data: Path | None = None
    real_labels: Path | None = None
    logs: Path | None = None
    inputs: tuple[Path, ...] = ()
    reader: ReaderOptions = field(default_factory=ReaderOptions)
    seed: int | None = None
    scale: float | None = None
    repetitions: int | None = None
    figures: bool = True
    jobs: int = 1
    scheduler: str | None = None
    command: tuple[str, ...] = ()


@dataclass(frozen=True)
class EvaluateResult:
    """What :func:`evaluate_experiments` ran and wrote.

    Attributes
    ----------
    results : tuple of ExperimentResult
        One per experiment, in the order asked.
    report : Path
        The report written (report.md in the report folder).
    lines : tuple of str
        What the command prints on stdout: the best F-bar of every table, then the report.
    """

    results: tuple[ExperimentResult, ...]
    report: Path
    lines: tuple[str, ...]


def _load(name: str, known: Sequence[str]) -> Experiment:
    if name == "demo" and name not in known and not Path(name).exists():
        return demo_experiment()
    return load_experiment(name)


def _input_components(
    paths: Sequence[Path], reader: ReaderOptions, notify: Callable[[str], None] | None
) -> Components:
    """The runner's components with the evaluation data from the input files (each file one
    building, its meta or stem); [train_data] still from the experiment."""
    data = group_buildings((read_inputs([p], reader, notify=notify)[0], p.stem) for p in paths)
    components = Components()
    default = components.load_data

    def load(spec: Any, seed: int) -> dict[str, ScanSet]:
        return data if spec.source == "scansets" else default(spec, seed)

    components.load_data = load
    return components


def evaluate_experiments(
    request: EvaluateRequest,
    *,
    progress: Callable[[str], AbstractContextManager[Progress]] | None = None,
    notify: Callable[[str], None] | None = None,
) -> EvaluateResult:
    """Load the experiments with the request's overrides, run them and write the report.

    Parameters
    ----------
    request : EvaluateRequest
        The experiments, overrides and the report folder.
    progress : callable or None, default=None
        Called with each experiment's name; returns the context (a progress bar) the runner
        reports its steps to while that experiment runs.
    notify : callable or None, default=None
        Called with the notes of reading ``request.inputs`` (records they left out).

    Returns
    -------
    EvaluateResult
        The results, the report written and the lines that summarise them.

    Raises
    ------
    placelab.evaluation.EvaluationError
        An unknown experiment or a bad experiment file.
    placelab.io.InputError
        An input that cannot be read.
    """
    known = list(list_experiments())
    real_logs = None if request.logs is None else read_real_logs_file(request.logs)
    loaded = [
        _load(name, known).with_overrides(
            seed=request.seed,
            scale=request.scale,
            repetitions=request.repetitions,
            data_root=None if request.data is None else str(request.data),
            paths=[str(p) for p in request.inputs] if request.inputs else None,
            labels_root=None if request.real_labels is None else str(request.real_labels),
            logs=real_logs,
        )
        for name in request.experiments
    ]
    components = Components()
    if request.inputs:
        components = _input_components(request.inputs, request.reader, notify)
    address = scheduler_address(request.scheduler)
    results = []
    backend = dask_backend(address) if address else nullcontext(request.jobs)
    with backend as n_jobs:
        for exp in loaded:
            with progress(exp.name) if progress is not None else nullcontext() as prog:
                results.append(
                    run_experiment(exp, components=components, progress=prog, n_jobs=n_jobs)
                )
    report = write_report(
        results, request.output, figures=request.figures, command=list(request.command)
    )
    lines = []
    for res in results:
        for t in res.tables:
            best = max(t.cells.items(), key=lambda kv: kv[1].f_bar.mean, default=None)
            if best is not None:
                (s, m), c = best
                lines.append(
                    f"{res.experiment.name} table {t.spec.id}: best F-bar "
                    f"{c.f_bar.mean:.1f} % ({res.labels.get(m, m)} on {s})"
                )
    lines.append(f"report: {report}")
    return EvaluateResult(tuple(results), report, tuple(lines))
