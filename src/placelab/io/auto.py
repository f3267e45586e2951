"""Read any supported input into a :class:`~placelab.scan.ScanSet`, chosen by path or by name."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io.errors import InputError
from placelab.io.labels import read_labels_for
from placelab.io.options import ReaderOptions
from placelab.scan import ScanSet

#: Input formats by name (``--format``).
FORMATS = ("scanset", "carmen", "ros1", "ros2", "cold")

_SUFFIXES = {
    ".npz": "scanset",
    ".log": "carmen",
    ".clf": "carmen",
    ".gz": "carmen",
    ".bag": "ros1",
    ".db3": "ros2",
    ".mcap": "ros2",
}


def detect_format(path: str | Path) -> str:
    """The format name for ``path``: from its suffix, or ``"ros2"`` for a folder.

    ``.npz`` scan set; ``.log``/``.clf``/``.gz`` CARMEN; ``.bag`` ROS 1; ``.db3``/``.mcap``
    or a folder ROS 2; a folder with one bag and a COLD place-label file (``nodes.dat``,
    ``places.lst``, ...) ``"cold"``.

    Parameters
    ----------
    path : str or Path
        The input file or folder.

    Returns
    -------
    str
        A format name of :data:`READER_OPTIONS`.
    """
    p = Path(path)
    if p.is_dir():
        from placelab.io.cold import find_cold_parts

        return "cold" if find_cold_parts(p) is not None else "ros2"
    fmt = _SUFFIXES.get(p.suffix.lower())
    if fmt is None:
        raise InputError(
            f"cannot tell the format from the name (suffix {p.suffix!r}); expected one of the "
            f"suffixes {sorted(_SUFFIXES)} or a ROS 2 bag folder, or give the format explicitly "
            f"(--format, one of {list(FORMATS)})",
            path=p,
        )
    return fmt


#: Format -> (module, function) of its reader, imported on first use (rosbags is heavy).
_READERS = {
    "scanset": ("placelab.io.scanset", "read_scanset"),
    "carmen": ("placelab.io.carmen", "read_carmen"),
    "ros1": ("placelab.io.rosbag", "read_rosbag"),
    "ros2": ("placelab.io.rosbag", "read_rosbag"),
    "cold": ("placelab.io.cold", "read_cold"),
}


def _reader(fmt: str) -> Callable[..., ScanSet]:
    module, name = _READERS[fmt]
    return getattr(importlib.import_module(module), name)


#: Options each format's reader accepts (others given to :func:`read_scans` are ignored for it,
#: so one command line can carry options for several kinds of input).
READER_OPTIONS: dict[str, tuple[str, ...]] = {
    "scanset": (),
    "carmen": (
        "layout",
        "laser",
        "skip_bad",
        "range_min",
        "range_max",
        "merge_tolerance",
        "max_range_code",
        "run",
    ),
    "ros1": ("topic", "odom_topic", "skip_bad", "run", "tf_frame"),
    "ros2": ("topic", "odom_topic", "skip_bad", "run", "tf_frame"),
    "cold": ("topic", "odom_topic", "skip_bad", "run", "label_file", "tolerance", "classes"),
}


def _reader_options(fmt: str, path: str | Path, options: dict[str, Any]) -> dict[str, Any]:
    if fmt not in _READERS:
        raise InputError(f"unknown format {fmt!r}; expected one of {list(FORMATS)}", path=path)
    known = {k for opts in READER_OPTIONS.values() for k in opts}
    if unknown := sorted(set(options) - known):
        raise TypeError(f"read_scans(): unknown option(s) {unknown}; known: {sorted(known)}")
    allowed = READER_OPTIONS[fmt]
    return {k: v for k, v in options.items() if k in allowed and v is not None}


def _resolve(
    path: str | Path,
    options: ReaderOptions | None,
    format: str | None,
    extra: dict[str, Any],
) -> tuple[str, dict[str, Any]]:
    """The format of ``path`` and the keyword arguments of its reader."""
    if options is not None:
        format = format or options.format
        extra = options.reader_kwargs() | extra
    fmt = format or detect_format(path)
    return fmt, _reader_options(fmt, path, extra)


def read_scans(
    path: str | Path,
    options: ReaderOptions | None = None,
    *,
    format: str | None = None,
    **extra: Any,
) -> ScanSet:
    """Read ``path`` as ``format`` (auto-detected from the path when ``None``).

    Parameters
    ----------
    path : str or Path
        The input file or bag folder.
    options : ReaderOptions or None
        The reader options; its ``labels`` are applied to the scans read.
    format : str or None
        Overrides ``options.format``; ``None``: from the record, else from the path.
    **extra
        Further reader options (see :data:`READER_OPTIONS`), over those of ``options``.
        Options the format's reader does not take, or whose value is ``None``, are dropped,
        so callers may pass one set of options for inputs of different formats.

    Returns
    -------
    ScanSet
        The scans of ``path``.

    Raises
    ------
    TypeError
        An option that no reader takes.
    InputError
        An unknown format, or what the reader raises.
    """
    fmt, kw = _resolve(path, options, format, extra)
    scans = _reader(fmt)(path, **kw)
    if options is not None and options.labels is not None:
        scans = read_labels_for(scans, options.labels)
    return scans


def iter_scans(
    path: str | Path,
    options: ReaderOptions | None = None,
    *,
    chunk: int = 10_000,
    format: str | None = None,
    **extra: Any,
) -> Iterator[ScanSet]:
    """The scans of ``path`` as scan sets of at most ``chunk`` scans, in order.

    CARMEN logs are streamed (:func:`placelab.io.carmen.iter_carmen_chunks`: memory does not
    grow with the log); other formats are read whole and sliced. Options as
    :func:`read_scans`, except that a chunk is not labelled: label the chunks with
    :func:`placelab.io.labels.apply_label_rows` (``part=True``).
    ``ScanSet.concat(chunks, same_input=True)`` equals ``read_scans(path, ...)``.

    Parameters
    ----------
    path : str or Path
        The input file or bag folder.
    options : ReaderOptions or None, default=None
        The reader options (``labels`` must be None).
    chunk : int, default=10000
        Scans per chunk at most.
    format : str or None, default=None
        Overrides ``options.format``; ``None``: from the record, else from the path.
    **extra
        Further reader options, as :func:`read_scans`.

    Yields
    ------
    ScanSet
        The chunks, in input order.

    Raises
    ------
    ValueError
        ``options.labels`` is set.
    """
    if options is not None and options.labels is not None:
        raise ValueError(
            f"iter_scans(): labels={str(options.labels)!r}; expected None (label the chunks "
            "with apply_label_rows(part=True), or read the whole input with read_scans)"
        )
    fmt, kw = _resolve(path, options, format, extra)
    if fmt == "carmen":
        from placelab.io.carmen import iter_carmen_chunks

        yield from iter_carmen_chunks(path, chunk=chunk, **kw)
        return
    whole = _reader(fmt)(path, **kw)
    for k, lo in enumerate(range(0, len(whole), chunk)):
        part = whole.select(np.arange(lo, min(lo + chunk, len(whole))))
        part.meta["chunk"] = k
        yield part
