"""The domain gap of simulated scans against real logs named by files, as ``placelab gap``
promises: the inputs read, the gaps measured, the JSON and the figures written.

:func:`measure_gap_files` takes a :class:`GapRequest` (what the command line says, typed)
and returns a :class:`GapResult`; the command only parses its options and prints the result.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from placelab.evaluation.gap import DomainGap, plot_gap, scan_domain_gaps
from placelab.features import FeatureConfig
from placelab.io import ReaderOptions, expand_inputs, read_inputs


@dataclass(frozen=True)
class GapRequest:
    """Which simulated scans to compare with which real logs, and what to write.

    Attributes
    ----------
    sim : Path
        The simulated scans: a scan-set file or a folder of them (read with the defaults).
    real : tuple of Path
        The real logs, each scored on its own.
    output : Path or None, default=None
        Write the gaps as JSON here.
    plot : Path or None, default=None
        A bar chart of the most different features (PNG; with several real logs one file per
        log, ``<plot>-<log>.png``).
    config : FeatureConfig, default=FeatureConfig()
        How the features of both sides are computed.
    top : int, default=5
        Features listed per real log in the lines.
    cv : int, default=5
        Folds of the sim-vs-real classifier.
    seed : int, default=0
        Seed of the folds and the subsample.
    reader : ReaderOptions, default=ReaderOptions()
        How the real logs are read.
    """

    sim: Path
    real: tuple[Path, ...]
    output: Path | None = None
    plot: Path | None = None
    config: FeatureConfig = field(default_factory=FeatureConfig)
    top: int = 5
    cv: int = 5
    seed: int = 0
    reader: ReaderOptions = field(default_factory=ReaderOptions)


@dataclass(frozen=True)
class GapResult:
    """What :func:`measure_gap_files` measured and wrote.

    Attributes
    ----------
    gaps : Mapping[str, DomainGap]
        The gap of each real log (by its path as given).
    output : Path or None
        The JSON written, or None.
    plots : tuple of Path
        The figures written, one per real log.
    lines : tuple of str
        What the command prints on stdout: per real log its AUC, the scan counts and the
        ``top`` most different features.
    """

    gaps: Mapping[str, DomainGap]
    output: Path | None
    plots: tuple[Path, ...]
    lines: tuple[str, ...]


def _stem(path: str) -> str:
    name = Path(path).name
    for ext in (".gz", ".log", ".npz"):
        name = name.removesuffix(ext)
    return name


def measure_gap_files(
    request: GapRequest, *, notify: Callable[[str], None] | None = None
) -> GapResult:
    """Read the simulated scans and every real log, measure each log's domain gap and write
    the JSON and figures asked for.

    Parameters
    ----------
    request : GapRequest
        The inputs, the feature settings and the outputs.
    notify : callable or None, default=None
        Called with the notes of reading the inputs (records they left out).

    Returns
    -------
    GapResult
        The gaps, the files written and the lines that summarise them.

    Raises
    ------
    placelab.io.InputError
        An input that cannot be read.
    placelab.evaluation.EvaluationError
        A real log of another beam layout than the simulated scans.
    """
    sim_scans = read_inputs(expand_inputs([request.sim]), notify=notify)[0]
    reals = {str(p): read_inputs([p], request.reader, notify=notify)[0] for p in request.real}
    gaps = scan_domain_gaps(
        sim_scans, reals, config=request.config, cv=request.cv, random_state=request.seed
    )
    lines = []
    for name, g in gaps.items():
        feats = ", ".join(f"{f.name} {f.d:+.2f}" for f in g.top(request.top))
        lines.append(f"{name}: AUC {g.auc:.3f} ({g.n_sim} sim, {g.n_real} real); {feats}")
    if request.output is not None:
        request.output.write_text(json.dumps({k: g.to_dict() for k, g in gaps.items()}, indent=1))
    plots = []
    if request.plot is not None:
        plot = request.plot
        for name, g in gaps.items():
            png = plot if len(gaps) == 1 else plot.with_name(f"{plot.stem}-{_stem(name)}.png")
            plots.append(plot_gap(g, png, title=f"{Path(name).name}: domain AUC {g.auc:.3f}"))
    return GapResult(gaps, request.output, tuple(plots), tuple(lines))
