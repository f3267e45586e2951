"""Shared bits of the CLI: consoles (results on stdout, progress and messages on stderr)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import typer
import yaml
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from placelab.io import (
    InputError,
    check_output_path,
    parse_label_values,
    read_label_values,
)
from placelab.io import table_kind as io_table_kind
from placelab.io import write_table as write_table  # the commands' import of it


def _hide_flag_type() -> None:
    """Boolean flags show no ``<bool>`` type in ``--help``: a flag takes no value, and
    ``--plot true`` (which the type suggests) fails. typer 0.2x prints a type for every
    option, flags included; this hides it for flags only (--help itself is one too)."""
    from typer.core import TyperOption

    show = getattr(TyperOption, "display_type_rich", None)
    if show is None or getattr(show, "_placelab_flags", False):
        return  # typer 0.16 (the floor) has no such hook: it prints no type for flags

    def display_type_rich(self: TyperOption, ctx: Any) -> str | None:
        return None if self.is_flag else show(self, ctx)

    display_type_rich._placelab_flags = True  # type: ignore[attr-defined]
    TyperOption.display_type_rich = display_type_rich  # type: ignore[method-assign]


_hide_flag_type()

#: Tables and results go to stdout, so they can be piped.
out = Console(highlight=False, soft_wrap=True)
#: Progress bars, warnings and errors go to stderr.
err = Console(stderr=True, highlight=False, soft_wrap=True)  # error lines stay whole


def note(line: str) -> None:
    """Print one note of a library call (progress, counts, warnings) on stderr, as it is.

    Parameters
    ----------
    line : str
        The note (no markup is read in it).
    """
    err.print(line, markup=False)


@contextmanager
def usage_errors() -> Iterator[None]:
    """Within it, an :class:`~placelab.io.InputError` about an option's value (its
    ``option`` set) becomes a usage error on that option, as the command's own checks are.

    Yields
    ------
    None
        Nothing; the body runs inside.

    Raises
    ------
    typer.BadParameter
        For an ``InputError`` with an ``option``; others pass unchanged.
    """
    try:
        yield
    except InputError as exc:
        if exc.option is None:
            raise
        raise typer.BadParameter(str(exc), param_hint=exc.option) from None


class RichProgress:
    """A rich progress bar on stderr for :func:`placelab.evaluation.run_experiment`.

    Parameters
    ----------
    label : str
        The bar's label, in bold before it.
    """

    def __init__(self, label: str) -> None:
        self.label = label
        self._bar = Progress(
            TextColumn("[bold]{task.fields[label]}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("{task.description}"),
            console=err,
            transient=False,
        )
        self._task: Any = None

    def __enter__(self) -> RichProgress:
        self._bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.stop()

    def start(self, total: int) -> None:
        """Show the bar for ``total`` units (once, before the first step)."""
        self._task = self._bar.add_task("", total=total, label=self.label)

    def step(self, description: str) -> None:
        """Advance the bar by one finished unit, ``description`` beside it."""
        if self._task is not None:
            self._bar.update(self._task, advance=1, description=description)


def _check_output(path: Path, option: str, *, folder: bool = False) -> Path:
    """Check an output path before the work that fills it, and create its missing folders
    (:func:`placelab.io.check_output_path`); a problem is a usage error naming ``option``.
    The one place the commands check their outputs."""
    try:
        return check_output_path(path, folder=folder)
    except InputError as exc:
        raise typer.BadParameter(str(exc), param_hint=option) from None


def table_kind(path: Path) -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path`` (:func:`placelab.io.table_kind`);
    a usage error otherwise.

    Parameters
    ----------
    path : Path
        The output table (:data:`placelab.io.TABLE_SUFFIXES`).

    Returns
    -------
    str
        ``"csv"`` or ``"parquet"``.

    Raises
    ------
    typer.BadParameter
        Another suffix (a usage error on ``--out``).
    """
    with usage_errors():
        return io_table_kind(path)


def label_values_option(spec: str, *, polygons: bool) -> dict[Any, str | None]:
    """``--values`` of ``simulate`` and ``label``: a YAML/JSON file, or inline
    ``77=room,115=corridor,179=doorway``.

    Parameters
    ----------
    spec : str
        The option's value: a file, or inline ``VALUE=CLASS`` pairs, comma separated.
    polygons : bool
        For labelled polygons: the keys are polygon labels (``CR=corridor,...``), not grey
        values.

    Returns
    -------
    dict
        ``{grey value or polygon label: class}`` (a class of None: no label).

    Raises
    ------
    typer.BadParameter
        A usage error on ``--values``: neither a file nor ``VALUE=CLASS`` pairs, a pair
        that is not ``VALUE=CLASS``, or (``polygons``) no such file or no mapping in it.
    InputError
        A grey value that is not an integer 0..255, or a bad values file
        (:func:`placelab.io.parse_label_values`, :func:`placelab.io.read_label_values`).
    """
    if "=" not in spec and ":" in spec and not Path(spec).is_file():
        raise typer.BadParameter(
            f"{spec!r} is neither a file nor VALUE=CLASS pairs; write the pairs with '=', "
            f"e.g. {spec.replace(':', '=')} (comma separated: 77=room,115=corridor)",
            param_hint="--values",
        )
    if "=" in spec and not Path(spec).is_file():
        pairs = {}
        for part in spec.split(","):
            k, sep, v = part.partition("=")
            if not sep or not k.strip() or not v.strip():
                raise typer.BadParameter(f"--values: {part!r} is not VALUE=CLASS (e.g. 77=room)")
            pairs[k.strip()] = v.strip()
        return dict(pairs) if polygons else parse_label_values(pairs, source="--values")
    if polygons:
        path = Path(spec)
        if not path.is_file():
            raise typer.BadParameter(
                f"--values: no such file {spec!r} (expected LABEL: class lines)"
            )
        doc = yaml.safe_load(path.read_text())
        if not isinstance(doc, dict) or not doc:
            raise typer.BadParameter(
                f"--values {spec}: expected a mapping of polygon label -> class"
            )
        return {str(k): (None if v is None else str(v)) for k, v in doc.items()}
    return read_label_values(spec)
