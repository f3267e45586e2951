"""Labelling a log's scans by pose from files, as ``placelab label`` promises: the labelled map
read, the log read (and optionally registered onto the map), the label CSV and the figure
written.

:func:`label_log_files` takes a :class:`LabelRequest` (what the command line says, typed) and
returns a :class:`LabelResult`; the command only parses its options and prints the result.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from placelab.io import MapSource, ReaderOptions, read_inputs, read_map_source, write_label_csv
from placelab.mapping.label import LabelledLog, label_log, plot_labelled_trajectory


@dataclass(frozen=True)
class LabelRequest:
    """Which log to label from which map, and where to write the labels.

    Attributes
    ----------
    log : Path
        A log with poses.
    map : MapSource
        The occupancy map the labels belong to, its labels and their values.
    output : Path
        The label CSV to write (scan_index,timestamp,x,y,theta,label).
    plot : Path or None, default=None
        Also write a figure of the trajectory coloured by the labels, over the map.
    reader : ReaderOptions, default=ReaderOptions()
        How the log is read.
    register : bool, default=False
        First fit the log -> map similarity transform (refuses a poor fit).
    radius : float, default=0.3
        A scan takes the nearest labelled cell within this distance (m).
    min_inliers : float, default=0.35
        With ``register``: smallest fraction of endpoints within 0.2 m of a wall.
    scale_range : tuple of float, default=(0.85, 1.2)
        With ``register``: map metres per log metre, low and high.
    """

    log: Path
    map: MapSource
    output: Path
    plot: Path | None = None
    reader: ReaderOptions = field(default_factory=ReaderOptions)
    register: bool = False
    radius: float = 0.3
    min_inliers: float = 0.35
    scale_range: tuple[float, float] = (0.85, 1.2)


@dataclass(frozen=True)
class LabelResult:
    """What :func:`label_log_files` labelled and wrote.

    Attributes
    ----------
    labelled : LabelledLog
        The labelled scans, the lookup's details and the registration (or None).
    output : Path
        The label CSV written.
    plot : Path or None
        The figure written, or None.
    counts : Mapping[str, int]
        Scans per label (``"unknown"``: no label found), sorted by label.
    lines : tuple of str
        What the command prints on stdout, in order: the figure, the registration and one
        line with the counts and why scans stayed unknown.
    """

    labelled: LabelledLog
    output: Path
    plot: Path | None
    counts: Mapping[str, int]
    lines: tuple[str, ...]


def label_log_files(
    request: LabelRequest, *, notify: Callable[[str], None] | None = None
) -> LabelResult:
    """Read the map and the log, label every scan by the place at its pose (registered first
    when asked), write the label CSV (and the figure) and count the labels.

    Parameters
    ----------
    request : LabelRequest
        The log, the map and the outputs.
    notify : callable or None, default=None
        Called with the notes of reading the log (records it left out).

    Returns
    -------
    LabelResult
        The labelled log, the files written and the lines that describe them.

    Raises
    ------
    placelab.io.InputError
        A file that cannot be read.
    placelab.mapping.MappingError
        A registration that fails (too few inliers) or scans without poses.
    """
    occ, lab_map = read_map_source(request.map)
    scans = read_inputs([request.log], request.reader, notify=notify)[0]
    done = label_log(
        scans, lab_map, occupancy=occ, register=request.register, radius=request.radius,
        **({"scale_range": request.scale_range, "min_inlier_fraction": request.min_inliers}
           if request.register else {}),
    )  # fmt: skip
    write_label_csv(done.scans, request.output)
    lines = []
    if request.plot is not None:
        plot_labelled_trajectory(
            done.scans, request.plot, occupancy=occ, label_map=lab_map,
            transform=None if done.registration is None else done.registration.transform,
            title=f"{request.log.name}: scans labelled by pose in {request.map.labels.name}",
        )  # fmt: skip
        lines.append(f"figure {request.plot}")
    if done.registration is not None:
        lines.append(f"registration: {done.registration.describe()}")
    counts = dict(sorted(Counter(str(n) or "unknown" for n in done.scans.label_names).items()))
    f = done.found
    lines.append(
        f"{request.output}: {len(scans)} scans; "
        + ", ".join(f"{k} {v}" for k, v in counts.items())
        + f" (unknown: {f.n_far} with no labelled cell within {request.radius:g} m, "
        f"{f.n_ties} ties)"
    )
    return LabelResult(done, request.output, request.plot, counts, tuple(lines))
