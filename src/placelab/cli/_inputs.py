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

import functools
import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer
from numpy.typing import NDArray

from placelab.cli._choices import CarmenLaser, matching_sensor
from placelab.cli._common import note, usage_errors
from placelab.io import (
    ClassChoice,
    ReaderOptions,
    read_inputs,
    skipped_note,
)
from placelab.io import choose_classes as io_choose_classes
from placelab.io import expand_inputs as expand_inputs  # the commands' import of it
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


def class_choice(classes: str | None, map_class: Sequence[str] | None) -> ClassChoice:
    """``--map-class OLD=NEW`` (merges) and ``--classes A,B`` (kept) as a :class:`ClassChoice`.

    Parameters
    ----------
    classes : str or None
        ``--classes``: the classes to keep, comma separated (None: all).
    map_class : sequence of str or None
        ``--map-class``: ``OLD=NEW`` renamings or merges (None: none).

    Returns
    -------
    ClassChoice
        The choice, names in lower case.

    Raises
    ------
    typer.BadParameter
        A ``--map-class`` item that is not ``OLD=NEW`` (a usage error).
    """
    rename = []
    for item in map_class or []:
        old, sep, new = (p.strip().lower() for p in item.partition("="))
        if not sep or not old or not new:
            raise typer.BadParameter(
                f"{item!r}: expected OLD=NEW, e.g. hall=room", param_hint="--map-class"
            )
        rename.append((old, new))
    keep = None
    if classes is not None:
        keep = tuple(c.strip().lower() for c in classes.split(",") if c.strip())
    return ClassChoice(rename=tuple(rename), keep=keep)


def choose_classes(
    scans: ScanSet, classes: str | None, map_class: Sequence[str] | None
) -> tuple[ScanSet, int]:
    """``--map-class OLD=NEW`` merges, then ``--classes A,B`` keeps (others unlabelled), both
    through :func:`placelab.io.choose_classes`.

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
    choice = class_choice(classes, map_class)
    with usage_errors():
        return io_choose_classes(sets, choice)


def load_inputs(
    paths: Sequence[Path], reader: ReaderOptions | None = None, *, quiet: bool = False
) -> ScanSet:
    """Read every path and concatenate them (:func:`placelab.io.read_inputs`): records left
    out (bad ones with ``skip_bad``, unpaired front/rear scans) are counted on stderr with
    their first positions unless ``quiet``.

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

    Raises
    ------
    typer.BadParameter
        No input given.
    """
    if not paths:
        raise typer.BadParameter("no input given; expected at least one file or bag")
    return read_inputs(paths, reader, notify=None if quiet else note)


def report_skipped(path: Path, scans: ScanSet) -> None:
    """One stderr line per input with left-out records: how many and where (first few,
    :func:`placelab.io.skipped_note`).

    Parameters
    ----------
    path : Path
        The input, named in the line.
    scans : ScanSet
        Its scans (their ``info.skipped`` records; nothing is printed when there are none).
    """
    line = skipped_note(path, scans)
    if line is not None:
        note(line)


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
