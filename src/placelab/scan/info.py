"""The typed contract of what other layers read from a set's ``meta``: :class:`SetInfo`.

A :class:`~placelab.scan.ScanSet` (and a :class:`~placelab.scan.FrameSet`) keeps free-form,
JSON-shaped ``meta``, as its files store it. The few entries that other packages rely on (the
building a set belongs to, the wall segments of a simulated world, the records a reader left
out, the source path) are read through one record, ``scans.info``, built and checked here, so
no layer parses those keys itself and a malformed entry is an error naming the key.
"""

from __future__ import annotations

import numbers
import os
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


#: The ``meta`` keys that hold a plain text field of :class:`SetInfo` (field name = key).
TEXT_KEYS = (
    "source",
    "format",
    "message",
    "topic",
    "layout_source",
    "pose_source",
    "labels_source",
    "building",
    "sensor",
)


@dataclass(frozen=True)
class SetInfo:
    """What other layers read from a set's ``meta``, typed.

    Read it as ``scans.info``; write it as ``scans.info = dataclasses.replace(scans.info,
    building="fr52")`` (only the changed fields' entries of ``meta`` are rewritten) or pass
    :meth:`to_meta` into a new set's ``meta``. ``meta`` keeps the JSON form, so files written
    by earlier versions read as they are.

    Parameters
    ----------
    source : str or None
        The input the set was read from (``meta["source"]``).
    format : str or None
        The reader that read it (``"carmen"``, ``"ros1"``, ...; ``meta["format"]``).
    message : str or None
        The log message type the scans came from (CARMEN ``"FLASER"``, ...).
    topic : str or None
        The bag topic the scans came from.
    layout_source : str or None
        Where the beam layout came from (a message, a ``PARAM`` line, an option).
    pose_source : str or None
        Where the poses came from (``"ODOM (interpolated)"``, ...).
    labels_source : str or None
        The label file or map the labels came from.
    building : str or None
        The building the set belongs to (``meta["building"]``: simulated sets, loaders that
        know it); ``None`` when not known.
    sensor : str or None
        The laser family the set's scans are read as (the ``real-logs`` source's ``sensor``).
    walls : tuple of (x0, y0, x1, y1)
        Wall segments (m) of a simulated world (``meta["walls"]``), for map figures.
    skipped : tuple of SkippedRecord
        The records the reader left out (``meta["skipped"]``, with their count in
        ``meta["n_skipped"]``), in input order.
    """

    source: str | None = None
    format: str | None = None
    message: str | None = None
    topic: str | None = None
    layout_source: str | None = None
    pose_source: str | None = None
    labels_source: str | None = None
    building: str | None = None
    sensor: str | None = None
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

        Parameters
        ----------
        meta : mapping
            A set's ``meta`` (JSON-shaped, as its files store it).

        Returns
        -------
        SetInfo
            The typed entries; other keys are not read.

        Raises
        ------
        ScanError
            An entry of the wrong shape, naming its key.
        """
        text: dict[str, str | None] = {}
        for key in TEXT_KEYS:
            value = meta.get(key)
            if value is not None and not isinstance(value, str | numbers.Real | os.PathLike):
                raise ScanError(f"meta['{key}']: {str(value)[:80]}; expected a name")
            text[key] = None if value in (None, "") else str(value)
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
        return cls(**text, walls=walls, skipped=skipped)

    def to_meta(self) -> dict[str, Any]:
        """The JSON form: the ``meta`` entries of the fields that are set.

        Returns
        -------
        dict
            ``{key: value}`` for every field that is not ``None`` or empty (``skipped``
            with ``n_skipped``).
        """
        out: dict[str, Any] = {}
        for key in TEXT_KEYS:
            out.update(self._entries(key))
        out.update(self._entries("walls"))
        out.update(self._entries("skipped"))
        return out

    def _entries(self, field: str) -> dict[str, Any]:
        """The ``meta`` entries of one field (none when it is unset)."""
        value = getattr(self, field)
        if field == "walls":
            return {"walls": [list(w) for w in value]} if value else {}
        if field == "skipped":
            if not value:
                return {}
            return {"skipped": [s.to_dict() for s in value], "n_skipped": len(value)}
        return {} if value is None else {field: value}

    def write_into(self, meta: dict[str, Any]) -> None:
        """Rewrite the entries of ``meta`` whose fields differ from its current record.

        Entries of unchanged fields are left exactly as they are (keys a reader added to a
        skipped record, the key order), so a round trip rewrites nothing.

        Parameters
        ----------
        meta : dict
            A set's ``meta``, changed in place.
        """
        old = SetInfo.from_meta(meta)
        for field in (*TEXT_KEYS, "walls", "skipped"):
            if getattr(self, field) == getattr(old, field):
                continue
            for key in (field, "n_skipped") if field == "skipped" else (field,):
                meta.pop(key, None)
            meta.update(self._entries(field))
