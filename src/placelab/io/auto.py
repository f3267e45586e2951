"""Read any supported input into a :class:`~placelab.scan.ScanSet`, chosen by path or by name."""

from __future__ import annotations

from pathlib import Path

from placelab.io.errors import InputError
from placelab.io.scanset import read_scanset
from placelab.scan import ScanSet

#: Input formats by name (``--format``), each with a reader ``path -> ScanSet``.
FORMATS = ("scanset",)


def detect_format(path: str | Path) -> str:
    """The format name for ``path``, from its suffix (or folder layout)."""
    p = Path(path)
    if p.suffix == ".npz":
        return "scanset"
    raise InputError(
        f"cannot tell the format from the name; expected one of the suffixes: .npz; "
        f"or give the format explicitly (one of {list(FORMATS)})",
        path=p,
    )


def read_scans(path: str | Path, *, format: str | None = None) -> ScanSet:
    """Read ``path`` as ``format`` (auto-detected from the path when ``None``)."""
    fmt = format or detect_format(path)
    if fmt == "scanset":
        return read_scanset(path)
    raise InputError(f"unknown format {fmt!r}; expected one of {list(FORMATS)}", path=path)
