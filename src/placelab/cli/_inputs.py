"""Loading the inputs of a command: one or more files of any supported format -> one ScanSet.

Every command that reads scans goes through :func:`load_inputs`, so they all accept the same
formats and options. A command declares one parameter ``reader: ReaderOptions`` and decorates
itself with :func:`reader_options`, which puts the reader options (``--format``,
``--skip-bad``, ``--topic``, ``--odom-topic``, ``--labels``, ``--layout``, ``--laser``,
``--range-max``) on its command line in that parameter's place and builds the record::

    @reader_options()
    def features(inputs: list[Path] = typer.Argument(...),
                 reader: ReaderOptions = ReaderOptions()) -> None:
        scans = load_inputs(inputs, reader)

``reader_options(leave_out=("labels",))`` leaves options out (``only=`` keeps a subset).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer
from numpy.typing import NDArray

from placelab.cli._choices import CarmenLaser, matching_sensor
from placelab.cli._common import err
from placelab.io import ReaderOptions, read_labels_for, read_scans
from placelab.scan import BeamLayout, ScanSet

FormatOpt = Annotated[
    str | None,
    typer.Option(
        "--format",
        help="Input format: scanset, carmen, ros1, ros2, cold (default: from the path).",
    ),
]
SkipBadOpt = Annotated[
    bool,
    typer.Option(
        "--skip-bad",
        help="Skip bad records (lines, messages) instead of stopping; reports how many and where.",
    ),
]
TopicOpt = Annotated[
    str | None,
    typer.Option("--topic", help="sensor_msgs/LaserScan topic of a bag (default: the only one)."),
]
OdomTopicOpt = Annotated[
    str | None,
    typer.Option(
        "--odom-topic",
        help="nav_msgs/Odometry topic for poses (default: the only one, else /tf when present).",
    ),
]
LabelsOpt = Annotated[
    Path | None,
    typer.Option(
        "--labels",
        help="Labels: a CSV (scan_index or timestamp, label), a labelled map YAML/image or "
        "labelled polygons .json (COLD labels.json), the last two looked up at each pose.",
    ),
]
LayoutOpt = Annotated[
    str | None,
    typer.Option(
        "--layout",
        help="Beam angles 'START:STEP' in degrees, e.g. '-90:0.5', for any CARMEN log: "
        "old-format FLASER/RLASER lines (which store none) and ROBOTLASER lines alike "
        "(default: the lines' own angles, else PARAM lines, else by beam count).",
    ),
]
LaserOpt = Annotated[
    CarmenLaser,
    typer.Option("--laser", help="CARMEN laser (merge: front+rear -> 360 deg)."),
]
RangeMaxOpt = Annotated[
    float | None,
    typer.Option("--range-max", help="Largest valid range in metres (default: from the input)."),
]

#: The reader options of a command line: parameter name -> (annotation, default), in the order
#: ``--help`` lists them.
READER_PARAMETERS: dict[str, tuple[Any, Any]] = {
    "format": (FormatOpt, None),
    "labels": (LabelsOpt, None),
    "skip_bad": (SkipBadOpt, False),
    "topic": (TopicOpt, None),
    "odom_topic": (OdomTopicOpt, None),
    "layout": (LayoutOpt, None),
    "laser": (LaserOpt, CarmenLaser.front),
    "range_max": (RangeMaxOpt, None),
}

_F = TypeVar("_F", bound=Callable[..., Any])


def reader_options(
    *, only: Sequence[str] | None = None, leave_out: Sequence[str] = ()
) -> Callable[[_F], _F]:
    """Decorator of a command: its parameter ``reader`` (a :class:`ReaderOptions`) becomes the
    reader options on the command line, in that parameter's place, and the command receives
    the record built from them.

    Parameters
    ----------
    only : sequence of str or None, default=None
        The options to offer (names of :data:`READER_PARAMETERS`); ``None``: all.
    leave_out : sequence of str, default=()
        Options not to offer (the record keeps their defaults).

    Returns
    -------
    callable
        The decorator.

    Raises
    ------
    ValueError
        A name in ``only`` or ``leave_out`` that is not a reader option.
    """
    names = [n for n in READER_PARAMETERS if (only is None or n in only) and n not in leave_out]
    unknown = sorted(set(only or ()).union(leave_out) - set(READER_PARAMETERS))
    if unknown:
        raise ValueError(f"unknown reader option(s) {unknown}; known: {list(READER_PARAMETERS)}")

    def decorate(func: _F) -> _F:
        sig = inspect.signature(func)
        params = list(sig.parameters.values())
        at = [p.name for p in params].index("reader")
        kind = params[at].kind
        added = [
            inspect.Parameter(n, kind, default=READER_PARAMETERS[n][1],
                              annotation=READER_PARAMETERS[n][0])
            for n in names
        ]  # fmt: skip

        @functools.wraps(func)
        def command(*args: Any, **kwargs: Any) -> Any:
            given = {n: kwargs.pop(n) for n in names if n in kwargs}
            return func(*args, reader=ReaderOptions(**given), **kwargs)

        # typer reads the parameters from the signature and the annotations
        command.__signature__ = sig.replace(  # type: ignore[attr-defined]
            parameters=params[:at] + added + params[at + 1 :]
        )
        hints = {k: v for k, v in func.__annotations__.items() if k != "reader"}
        command.__annotations__ = hints | {p.name: p.annotation for p in added}
        return command  # type: ignore[return-value]

    return decorate


ClassesOpt = Annotated[
    str | None,
    typer.Option(
        "--classes",
        help="Keep only these classes, comma separated (e.g. corridor,room,doorway); scans of "
        "other classes become unlabelled (counted). Applied after --map-class.",
    ),
]
MapClassOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--map-class",
        help="Rename or merge a class, OLD=NEW (repeatable), e.g. --map-class hall=room.",
    ),
]


def choose_classes(
    scans: ScanSet, classes: str | None, map_class: Sequence[str] | None
) -> tuple[ScanSet, int]:
    """``--map-class OLD=NEW`` merges, then ``--classes A,B`` keeps (others unlabelled), both
    through :meth:`ScanSet.map_classes`.

    Parameters
    ----------
    scans : ScanSet
        The labelled scans.
    classes : str or None
        ``--classes``: the classes to keep, comma separated (None: all).
    map_class : sequence of str or None
        ``--map-class``: ``OLD=NEW`` renamings or merges (None: none).

    Returns
    -------
    scans : ScanSet
        The scans with the classes chosen.
    n_unlabelled : int
        How many labelled scans became unlabelled.

    Raises
    ------
    typer.BadParameter
        A usage error: a class named that the input does not have (listing those it has),
        or a ``--map-class`` item that is not ``OLD=NEW``.
    """
    (out,), n = choose_classes_of([scans], classes, map_class)
    return out, n


def choose_classes_of(
    sets: Sequence[ScanSet], classes: str | None, map_class: Sequence[str] | None
) -> tuple[list[ScanSet], int]:
    """:func:`choose_classes` on several inputs at once (the simulated scans and a real log):
    the same renaming and choice for each; a class name must be a class of one of them.

    Parameters
    ----------
    sets : sequence of ScanSet
        The labelled inputs.
    classes : str or None
        ``--classes``: the classes to keep, comma separated (None: all).
    map_class : sequence of str or None
        ``--map-class``: ``OLD=NEW`` renamings or merges (None: none).

    Returns
    -------
    sets : list of ScanSet
        The inputs with the classes chosen, in the order given.
    n_unlabelled : int
        How many labelled scans of all of them became unlabelled.

    Raises
    ------
    typer.BadParameter
        As :func:`choose_classes`.
    """
    have = list(dict.fromkeys(c for s in sets for c in s.class_names))
    mapping: dict[str, str | None] = {}
    for item in map_class or []:
        old, sep, new = (p.strip().lower() for p in item.partition("="))
        if not sep or not old or not new:
            raise typer.BadParameter(
                f"{item!r}: expected OLD=NEW, e.g. hall=room", param_hint="--map-class"
            )
        if old not in have:
            raise typer.BadParameter(
                f"{old!r} is not a class of the input; its classes are {', '.join(have)}",
                param_hint="--map-class",
            )
        mapping[old] = new
    out = [s.map_classes(mapping) for s in sets] if mapping else list(sets)
    before = sum(int((s.labels >= 0).sum()) for s in out)
    if classes is not None:
        have = list(dict.fromkeys(c for s in out for c in s.class_names))
        keep = [c.strip().lower() for c in classes.split(",") if c.strip()]
        unknown = [c for c in keep if c not in have]
        if not keep or unknown:
            raise typer.BadParameter(
                f"{', '.join(unknown) or repr(classes)}: not a class of the input (after "
                f"--map-class); its classes are {', '.join(have)}",
                param_hint="--classes",
            )
        out = [s.map_classes({c: None for c in s.class_names if c not in keep}) for s in out]
    return out, before - sum(int((s.labels >= 0).sum()) for s in out)


#: How many skipped records are listed on stderr per input (all are in meta["skipped"]).
_SHOW_SKIPPED = 10


def load_inputs(
    paths: Sequence[Path], reader: ReaderOptions | None = None, *, quiet: bool = False
) -> ScanSet:
    """Read every path and concatenate them (they must share one beam layout).

    Reader options apply to the inputs whose format takes them. Records left out (bad ones
    with ``skip_bad``, unpaired front/rear scans) are counted on stderr with their first
    positions unless ``quiet``. ``reader.labels`` (CSV or labelled map) is applied to the
    concatenated scans: scan indices count through all inputs in the order given. Inputs keep
    their runs apart: a run id that an earlier input has already is renamed
    ``<file stem>/<run>``, so no sequence joins scans of two files.

    Parameters
    ----------
    paths : sequence of Path
        The inputs (files or bag folders), at least one.
    reader : ReaderOptions or None, default=None
        The reader options (None: the defaults of :class:`ReaderOptions`).
    quiet : bool, default=False
        Do not report left-out records on stderr.

    Returns
    -------
    ScanSet
        The scans of all inputs, in the order given.

    Raises
    ------
    typer.BadParameter
        No input given.
    """
    return load_inputs_with_sources(paths, reader, quiet=quiet)[0]


def load_inputs_with_sources(
    paths: Sequence[Path], reader: ReaderOptions | None = None, *, quiet: bool = False
) -> tuple[ScanSet, NDArray[np.str_]]:
    """:func:`load_inputs`, also returning the input file of every scan.

    Parameters
    ----------
    paths : sequence of Path
        The inputs (files or bag folders), at least one.
    reader : ReaderOptions or None, default=None
        The reader options (None: the defaults of :class:`ReaderOptions`).
    quiet : bool, default=False
        Do not report left-out records on stderr.

    Returns
    -------
    scans : ScanSet
        The scans of all inputs, in the order given.
    sources : ndarray of str, shape (M,)
        The input file of every scan.
    """
    if not paths:
        raise typer.BadParameter("no input given; expected at least one file or bag")
    reader = reader or ReaderOptions()
    each = dataclasses.replace(reader, labels=None)  # labels count through all inputs
    sets = []
    seen: set[str] = set()
    for p in paths:
        scans = read_scans(p, each)
        if not quiet:
            report_skipped(p, scans)
        runs = np.asarray(scans.runs).astype(str)
        clash = {r for r in runs.tolist() if r in seen}
        if clash:  # the same run id in two inputs: keep them two runs
            scans = scans.with_runs(
                np.array([f"{Path(p).stem}/{r}" if r in clash else r for r in runs.tolist()])
            )
        seen.update(np.asarray(scans.runs).astype(str).tolist())
        sets.append(scans)
    sources = np.concatenate([np.full(len(s), str(p)) for s, p in zip(sets, paths, strict=True)])
    scans = sets[0] if len(sets) == 1 else ScanSet.concat(sets)
    if reader.labels is not None:
        scans = read_labels_for(scans, reader.labels)
    return scans, sources.astype(np.str_)


def expand_inputs(paths: Sequence[Path]) -> list[Path]:
    """Folders of scan-set files (what ``placelab simulate`` writes) become their ``.npz``
    files, sorted; other paths (files, bag folders) stay as they are.

    Parameters
    ----------
    paths : sequence of Path
        The inputs as given.

    Returns
    -------
    list of Path
        The inputs, folders expanded.
    """
    outp: list[Path] = []
    for p in paths:
        npz = sorted(p.glob("*.npz")) if p.is_dir() else []
        outp.extend(npz or [p])
    return outp


def report_skipped(path: Path, scans: ScanSet) -> None:
    """One stderr line per input with left-out records: how many and where (first few).

    Parameters
    ----------
    path : Path
        The input, named in the line.
    scans : ScanSet
        Its scans (their ``info.skipped`` records; nothing is printed when there are none).
    """
    skipped = scans.info.skipped
    if not skipped:
        return
    where = [f"{item.where} ({item.reason})" for item in skipped[:_SHOW_SKIPPED]]
    more = f"; and {len(skipped) - _SHOW_SKIPPED} more" if len(skipped) > _SHOW_SKIPPED else ""
    err.print(
        f"{path}: skipped {len(skipped)} record(s): " + "; ".join(where) + more,
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


def check_model_layout(model_layout: BeamLayout, scans: ScanSet, *, model: Path) -> None:
    """The model's beam layout against the input's, before classifying: a mismatch is a usage
    error naming the value that differs (received vs expected) and the options that fix it:
    ``--layout`` when the input's angles were read wrong (any CARMEN log), else a model
    trained in the input's layout (the ``simulate`` options that reproduce it).

    Parameters
    ----------
    model_layout : BeamLayout
        The model's beam layout.
    scans : ScanSet
        The input's scans.
    model : Path
        The model file, named in the message.

    Raises
    ------
    typer.BadParameter
        The layouts differ (a usage error on ``--model``).
    """
    why = scans.layout.mismatch(model_layout)
    if why is None:
        return
    fixes = []
    if scans.layout.n_beams == model_layout.n_beams:
        start = f"{np.degrees(model_layout.angle_min):.6g}"
        step = f"{np.degrees(model_layout.angle_increment):.6g}"
        fixes.append(
            f"if the input's beam angles were read wrong, give them with --layout START:STEP "
            f"(degrees, any CARMEN log; the model's layout is --layout {start}:{step})"
        )
    sim = matching_sensor(scans.layout, scans.range_max)
    fixes.append(
        f"{'else ' if fixes else ''}train a model in the input's layout: placelab simulate "
        f"{sim} -o sim/, then placelab train sim/ (placelab info INPUT prints this too)"
    )
    fixes.append(
        "or resample the input to the model's layout with --resample (or leave out --model "
        "for a ready model; docs/sensors.md)"
    )
    raise typer.BadParameter(
        f"{model} was trained on {model_layout.describe()}, the input has "
        f"{scans.layout.describe()}: {why}. The features depend on the beam layout; "
        + "; ".join(fixes)
        + ".",
        param_hint="--model",
    )
