"""The exact per-line parsers of CARMEN messages: one line -> one record, or a
:class:`~placelab.io._records.BadRecord` naming the field that is wrong.

The fast block path (:mod:`placelab.io.carmen.blocks`) sends every line that fails one of
its checks here, so these parsers write the error messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from placelab.io._records import (
    BadRecord,
    quote,
)
from placelab.scan import fmt_number

Laser = Literal["front", "rear", "merge"]


TWO_PI = 2.0 * math.pi
SCAN_TAGS = {
    "FLASER": "front",
    "RLASER": "rear",
    "ROBOTLASER1": "front",
    "ROBOTLASER2": "rear",
    "RAWLASER1": "front",
    "RAWLASER2": "rear",
}


@dataclass
class Scan:
    tag: str
    line: int
    ordinal: int  # k-th line of this tag in the file (0-based), for VERTEX2 k
    ranges: np.ndarray
    timestamp: float
    pose: np.ndarray
    start: float | None = None  # ROBOTLASER only (rad)
    step: float | None = None
    range_max: float | None = None

    def key(self) -> tuple[Any, ...]:
        """What must stay the same through a log: beam count (and the line's own layout)."""
        if self.start is None or self.step is None:
            return (self.ranges.shape[0],)
        return (self.ranges.shape[0], round(self.start, 5), round(self.step, 7))

    def describe_key(self) -> str:
        n = self.ranges.shape[0]
        if self.start is None or self.step is None:
            return f"{n} beams"
        return (
            f"{n} beams from {math.degrees(self.start):.3f} deg at "
            f"{math.degrees(self.step):.4f} deg"
        )


def _floats(parts: list[str], lo: int, hi: int, what: str) -> np.ndarray:
    """Fields ``lo..hi-1`` as float64, naming the first field that is not a number."""
    try:
        return np.array(parts[lo:hi], dtype=np.float64)
    except ValueError:
        for k in range(lo, hi):
            try:
                float(parts[k])
            except ValueError:
                raise BadRecord(
                    f"field {k + 1} ({what}) is {quote(parts[k], 40)}; expected a number"
                ) from None
        raise BadRecord(f"{what}: expected numbers") from None  # pragma: no cover


def _count(parts: list[str], k: int, what: str) -> int:
    try:
        n = int(parts[k])
    except ValueError:
        raise BadRecord(
            f"field {k + 1} ({what}) is {quote(parts[k], 40)}; expected a whole number"
        ) from None
    if n < 0:
        raise BadRecord(f"field {k + 1} ({what}) is {n}; expected a count >= 0")
    return n


def _need(parts: list[str], n_fields: int, what: str) -> None:
    if len(parts) != n_fields:
        state = "truncated line? " if len(parts) < n_fields else ""
        tag = quote(parts[0], 40)[1:-1]
        raise BadRecord(f"{state}{tag} {what} needs {n_fields} fields, got {len(parts)}")


def _check_ranges(r: np.ndarray) -> None:
    if r.shape[0] == 0:
        raise BadRecord("scan with 0 readings; expected at least one range")
    neg = np.isfinite(r) & (r < 0)
    if neg.any():
        k = int(np.flatnonzero(neg)[0])
        raise BadRecord(f"negative range {fmt_number(r[k])} m at beam {k}; expected ranges >= 0")


def _check_finite(values: np.ndarray, what: str) -> None:
    if not np.isfinite(values).all():
        shown = " ".join(fmt_number(v) for v in values[:8].tolist())
        more = " ..." if values.size > 8 else ""
        raise BadRecord(f"{what} [{shown}{more}]: expected finite numbers")


def parse_old_laser(parts: list[str], line: int, ordinal: int) -> Scan:
    if len(parts) < 2:
        raise BadRecord(f"truncated line? {parts[0]} needs a reading count after the tag")
    n = _count(parts, 1, "number of readings")
    _need(parts, n + 11, f"with {n} readings")
    ranges = _floats(parts, 2, 2 + n, "range")
    _check_ranges(ranges)
    tail = _floats(parts, 2 + n, 9 + n, "pose/odometry/timestamp")
    _check_finite(tail, "pose, odometry and timestamp")
    return Scan(parts[0], line, ordinal, ranges, float(tail[6]), tail[0:3].copy())


def parse_robotlaser(parts: list[str], line: int, ordinal: int) -> Scan:
    """ROBOTLASERn, or RAWLASERn (the same up to the remissions, then only the timestamps)."""
    raw = parts[0].startswith("RAWLASER")
    n_tail = 3 if raw else 14  # [poses, velocities, safety, turn axis] timestamp host logger
    if len(parts) < 10:
        raise BadRecord(
            f"truncated line? {parts[0]} needs at least 10 fields (7 laser settings, counts), "
            f"got {len(parts)}"
        )
    settings = _floats(parts, 2, 8, "laser settings")
    _check_finite(settings, "laser settings")
    start, _fov, step, max_range = (float(v) for v in settings[:4])
    n = _count(parts, 8, "number of readings")
    if len(parts) < 10 + n:
        raise BadRecord(
            f"truncated line? {parts[0]} with {n} readings needs at least {n + 10 + n_tail} "
            "fields, "
            f"got {len(parts)}"
        )
    m = _count(parts, 9 + n, "number of remissions")
    _need(parts, 10 + n_tail + n + m, f"with {n} readings and {m} remissions")
    if not (step > 0 and n * step <= TWO_PI + 1e-6):
        raise BadRecord(
            f"angular resolution {fmt_number(step)} rad for {n} readings; expected > 0 and at most "
            "360 deg in total"
        )
    if not max_range > 0:
        raise BadRecord(f"max range {fmt_number(max_range)} m; expected > 0")
    ranges = _floats(parts, 9, 9 + n, "range")
    _check_ranges(ranges)
    tail = _floats(parts, 10 + n + m, 10 + n + m + n_tail - 2, "poses/velocities/timestamp")
    _check_finite(tail, "poses, velocities and timestamp")
    pose = np.zeros(3) if raw else tail[0:3].copy()  # the laser pose
    return Scan(parts[0], line, ordinal, ranges, float(tail[-1]), pose, start, step, max_range)


def parse_odom(parts: list[str]) -> tuple[float, np.ndarray]:
    _need(parts, 10, "(x y theta tv rv accel timestamp host logger_timestamp)")
    v = _floats(parts, 1, 8, "odometry")
    _check_finite(v, "odometry")
    return float(v[6]), v[0:3].copy()


def parse_vertex(parts: list[str]) -> tuple[int, np.ndarray]:
    _need(parts, 5, "(id x y theta)")
    vid = _count(parts, 1, "vertex id")
    v = _floats(parts, 2, 5, "vertex pose")
    _check_finite(v, "vertex pose")
    return vid, v


def parse_edge(parts: list[str]) -> None:
    if len(parts) < 6:
        raise BadRecord(f"truncated line? EDGE2 needs at least 6 fields, got {len(parts)}")
    _count(parts, 1, "from-vertex id")
    _count(parts, 2, "to-vertex id")
    _floats(parts, 3, len(parts), "edge value")
