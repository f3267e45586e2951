"""Loading the inputs of a command: one or more files of any supported format -> one ScanSet.

Every command that reads scans (``info``, ``features``, ``train``, ``classify``, ``evaluate``)
goes through :func:`load_inputs`, so they all accept the same formats and options.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from placelab.io.auto import read_scans
from placelab.scan import ScanSet


def load_inputs(paths: Sequence[Path], *, format: str | None = None) -> ScanSet:
    """Read every path and concatenate them (they must share one beam layout)."""
    sets = [read_scans(p, format=format) for p in paths]
    return sets[0] if len(sets) == 1 else ScanSet.concat(sets)
