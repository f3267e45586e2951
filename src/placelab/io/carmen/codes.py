""""No return" codes of old CARMEN logs: the statistics of the longest readings, gathered
block by block, and the code they show.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from placelab.io.carmen.blocks import Rows
from placelab.io.carmen.lines import Scan

_BAND = 2.15  # m below the maximum that find_max_range_code looks at


@dataclass
class KeyStats:
    """What the decisions need of all scans of one (tag, key), gathered block by block."""

    first: Scan
    count: int = 0
    nonzero_pose: bool = False
    max_range: float | None = None
    n_finite: int = 0
    top_values: np.ndarray = field(default_factory=lambda: np.empty(0))
    top_counts: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    n_at_code: int = 0  # readings at or above an explicit max-range code
    lines: list[np.ndarray] = field(default_factory=list)  # line numbers (8 bytes a scan)

    def update(self, rows: Rows, code: float | None) -> None:
        self.count += rows.lines.shape[0]
        self.lines.append(rows.lines)
        self.nonzero_pose = self.nonzero_pose or bool(np.any(rows.poses != 0.0))
        if rows.max_range is not None and rows.max_range.size:
            m = float(rows.max_range.max())
            self.max_range = m if self.max_range is None else max(self.max_range, m)
        v = rows.ranges[np.isfinite(rows.ranges)]
        if code is not None:
            self.n_at_code += int((v >= code - 1e-9).sum())
        if v.size == 0:
            return
        self.n_finite += v.size
        top = max(float(v.max()), float(self.top_values.max()) if self.top_values.size else -np.inf)
        vals, counts = np.unique(v[v >= top - _BAND], return_counts=True)
        vals = np.concatenate([self.top_values, vals])
        counts = np.concatenate([self.top_counts, counts])
        vals, inv = np.unique(vals, return_inverse=True)
        counts = np.bincount(inv, weights=counts).astype(np.int64)
        keep = vals >= top - _BAND
        self.top_values, self.top_counts = vals[keep], counts[keep]

    def max_range_code(self) -> float | None:
        return _code_from_top(self.top_values, self.top_counts, self.n_finite)

    def n_at(self, value: float) -> int:
        return int(self.top_counts[self.top_values >= value - 1e-9].sum())


def _code_from_top(values: np.ndarray, counts: np.ndarray, n_finite: int) -> float | None:
    """:func:`find_max_range_code` from the readings near the maximum (distinct values with
    their counts, every value within 2.15 m of the maximum) and the number of finite readings."""
    if n_finite == 0 or values.size == 0:
        return None
    vmax = float(values.max())
    in_pile = values >= vmax - 0.15
    pile = int(counts[in_pile].sum())
    below = int(counts[(values >= vmax - 2.15) & (values < vmax - 0.15)].sum())
    if max(20, 5e-4 * n_finite) <= pile < 0.9 * n_finite and below * 5 < pile:
        return float(values[in_pile].min())
    return None


def find_max_range_code(ranges: np.ndarray) -> float | None:
    """The "no return" code of a laser log, or None when its longest readings look real.

    Old CARMEN logs write a fixed value where the laser got no return: 81.91 m (SICK LMS,
    cm mode), also 81.83-81.89 (its other overflow codes), 32.77 (mm mode), 51.1x or 50.0 on
    other setups. Such a code shows as a pile of readings within 0.15 m of the log's
    maximum. It counts as a code when the pile holds at least 20 readings and 0.05 % of all
    (but not nearly all: under 90 %), and the 2 m below it hold fewer than a fifth as many
    (real long readings thin out smoothly). Returns the lowest value of the pile (m).
    """
    v = np.asarray(ranges, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    values, counts = np.unique(v[v >= float(v.max()) - _BAND], return_counts=True)
    return _code_from_top(values, counts, v.size)
