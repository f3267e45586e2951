"""The typed contract of what other layers read from a set's ``meta``: :class:`SetInfo`.

A :class:`~placelab.scan.ScanSet` (and a :class:`~placelab.scan.FrameSet`) keeps free-form,
JSON-shaped ``meta``, as its files store it. The few entries that other packages rely on (the
building a set belongs to, the wall segments of a simulated world, the records a reader left
out, the source path) are read through one record, ``scans.info``, built and checked here, so
no layer parses those keys itself and a malformed entry is an error naming the key.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.scan.errors import ScanError


@dataclass(frozen=True)
class SkippedRecord:
    """One record a reader left out (a bad line or message, an unpaired scan).

    Parameters
    ----------
    reason : str
        Why it was left out.
    line : int or None
        1-based line of a text input.
    index : int or None
        0-based message index of a bag.
    file : str or None
        The file it is in, when not the set's source (e.g. a COLD label file).
    """

    reason: str
    line: int | None = None
    index: int | None = None
    file: str | None = None

    @property
    def where(self) -> str:
        """``"line N"`` or ``"message N"`` (``"record"`` when neither is known)."""
        if self.line is not None:
            return f"line {self.line}"
        if self.index is not None:
            return f"message {self.index}"
        return "record"

    @classmethod
    def from_dict(cls, item: Any, k: int = 0) -> SkippedRecord:
        """The record of one ``meta["skipped"]`` entry (``{"line"|"index": n, "reason": ...}``).

        Raises
        ------
        ScanError
            An entry that is not such a mapping (named by its position ``k``).
        """
        if not isinstance(item, Mapping) or not isinstance(item.get("reason"), str):
            raise ScanError(
                f"meta['skipped'][{k}]: {item!r}; expected a mapping with a 'reason' string "
                "and a 'line' or 'index'"
            )
        pos: dict[str, int | None] = {}
        for key in ("line", "index"):
            value = item.get(key)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, numbers.Integral)
            ):
                raise ScanError(
                    f"meta['skipped'][{k}]['{key}']: {value!r}; expected a whole number"
                )
            pos[key] = None if value is None else int(value)
        file = item.get("file")
        return cls(str(item["reason"]), pos["line"], pos["index"],
                   None if file is None else str(file))  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (the keys that are set)."""
        out: dict[str, Any] = {}
        if self.line is not None:
            out["line"] = self.line
        if self.index is not None:
            out["index"] = self.index
        out["reason"] = self.reason
        if self.file is not None:
            out["file"] = self.file
        return out


@dataclass(frozen=True)
class SetInfo:
    """What other layers read from a set's ``meta``, typed.

    Parameters
    ----------
    source : str or None
        The input the set was read from (``meta["source"]``).
    building : str or None
        The building the set belongs to (``meta["building"]``: simulated sets, loaders that
        know it); ``None`` when not known.
    walls : tuple of (x0, y0, x1, y1)
        Wall segments (m) of a simulated world (``meta["walls"]``), for map figures.
    skipped : tuple of SkippedRecord
        The records the reader left out (``meta["skipped"]``), in input order.
    """

    source: str | None = None
    building: str | None = None
    walls: tuple[tuple[float, float, float, float], ...] = ()
    skipped: tuple[SkippedRecord, ...] = ()

    @property
    def n_skipped(self) -> int:
        """How many records the reader left out."""
        return len(self.skipped)

    def wall_array(self) -> NDArray[np.float64]:
        """The wall segments as a ``(K, 4)`` array (m)."""
        return np.asarray(self.walls, dtype=np.float64).reshape(-1, 4)

    @classmethod
    def from_meta(cls, meta: Mapping[str, Any]) -> SetInfo:
        """The record of a set's ``meta`` (missing entries take their defaults).

        Raises
        ------
        ScanError
            An entry of the wrong shape, naming its key.
        """
        source = meta.get("source")
        building = meta.get("building")
        if building is not None and not isinstance(building, str | int):
            raise ScanError(f"meta['building']: {building!r}; expected a name")
        walls_raw = meta.get("walls")
        walls: tuple[tuple[float, float, float, float], ...] = ()
        if walls_raw is not None and len(walls_raw):
            try:
                arr = np.asarray(walls_raw, dtype=np.float64).reshape(-1, 4)
            except (TypeError, ValueError):
                raise ScanError(
                    "meta['walls']: expected wall segments [x0, y0, x1, y1] (m), got "
                    f"{str(walls_raw)[:80]}"
                ) from None
            walls = tuple((a, b, c, d) for a, b, c, d in arr.tolist())
        skipped_raw = meta.get("skipped") or ()
        if not isinstance(skipped_raw, list | tuple):
            raise ScanError(f"meta['skipped']: {skipped_raw!r}; expected a list of records")
        skipped = tuple(SkippedRecord.from_dict(item, k) for k, item in enumerate(skipped_raw))
        return cls(
            source=None if source is None else str(source),
            building=None if building in (None, "") else str(building),
            walls=walls,
            skipped=skipped,
        )

    def to_meta(self) -> dict[str, Any]:
        """The JSON form: the ``meta`` entries of the fields that are set."""
        out: dict[str, Any] = {}
        if self.source is not None:
            out["source"] = self.source
        if self.building is not None:
            out["building"] = self.building
        if self.walls:
            out["walls"] = [list(w) for w in self.walls]
        if self.skipped:
            out["skipped"] = [s.to_dict() for s in self.skipped]
            out["n_skipped"] = len(self.skipped)
        return out
