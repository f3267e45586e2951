"""Columnar container for many 2D laser scans that share one beam layout.

A :class:`ScanSet` holds ``M`` scans of ``N`` beams each as one ``(M, N)`` array of ranges
(metres), plus per-scan columns: timestamp (s), pose ``(x, y, theta)`` (m, m, rad) when known,
label when known, and the id of the run (one drive of the robot) each scan belongs to. Class
names are kept once, as strings, in :attr:`ScanSet.class_names`; labels are stored as integer
codes into that tuple, with :data:`UNLABELED` (-1) for scans without a label.

Invalid readings (NaN, +/-inf, values <= ``range_min`` or >= ``range_max``) are legal here: the
feature extractor applies the invalid-reading policy of the feature spec. Finite negative ranges
are not legal: no sensor measures them, so they point to a broken reader.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan.errors import ScanError
from placelab.scan.layout import BeamLayout
from placelab.scan.records import RecordColumns, _as_1d
from placelab.scan.resample import resample_ranges
from placelab.scan.text import fmt_number


class ScanSet(RecordColumns):
    """Many laser scans of one beam layout, with per-scan metadata.

    Parameters
    ----------
    ranges : ArrayLike
        ``(M, N)`` ranges in metres; ``N`` must equal ``layout.n_beams``. NaN and
        +/-inf are allowed (invalid readings); finite negative values are not.
    layout : BeamLayout
        The beam layout shared by all scans.
    range_min : float
        Smallest valid range of the sensor (m); readings ``<= range_min`` are invalid.
    range_max : float
        Largest valid range of the sensor (m); readings ``>= range_max`` are invalid.
    timestamps : ArrayLike or None
        ``(M,)`` seconds; NaN where unknown. Default: all NaN.
    poses : ArrayLike or None
        ``(M, 3)`` robot poses ``(x, y, theta)`` in m, m, rad, NaN rows where unknown;
        ``None`` when no pose is known at all.
    labels : ArrayLike or None
        ``(M,)`` class per scan, either as strings (``""`` or ``None`` = unlabeled) or
        as integer codes into ``class_names`` (:data:`UNLABELED` = unlabeled).
    class_names : Sequence[str] or None
        The known classes, in a fixed order. Inferred (sorted) from string labels
        when omitted. A string label that is not in ``class_names`` is an error.
    runs : ArrayLike or None
        ``(M,)`` run id per scan (strings). Default: every scan in run ``"run-0"``.
    meta : Mapping[str, Any] or None
        JSON-serialisable free-form metadata (source file, sensor, generator ...).
    record_index : ArrayLike or None
        ``(M,)`` 0-based index of each scan's record in the input as written
        (the k-th scan line or message, counting the ones a reader skipped), so a label
        file's scan indices keep pointing at the right scans. Default: ``0..M-1``.
    n_records : int or None
        Number of scan records in the input as written (kept and skipped),
        ``> max(record_index)``. Default: ``max(record_index) + 1`` (``M`` by default).
    allow_empty : bool
        Accept ``M = 0`` (used when slicing; user input must not be empty).
    """

    __slots__ = ("_ranges", "_record_index", "layout", "n_records", "range_max", "range_min")
    NOUN = "scan"

    def __init__(
        self,
        ranges: ArrayLike,
        layout: BeamLayout,
        *,
        range_min: float = 0.0,
        range_max: float,
        timestamps: ArrayLike | None = None,
        poses: ArrayLike | None = None,
        labels: ArrayLike | None = None,
        class_names: Sequence[str] | None = None,
        runs: ArrayLike | None = None,
        meta: Mapping[str, Any] | None = None,
        record_index: ArrayLike | None = None,
        n_records: int | None = None,
        allow_empty: bool = False,
    ) -> None:
        if not isinstance(layout, BeamLayout):
            raise ScanError(f"layout: expected a BeamLayout, got {type(layout).__name__}")
        r = np.asarray(ranges, dtype=np.float64)
        if r.ndim != 2:
            raise ScanError(f"ranges: expected a 2-D array (scans x beams), got shape {r.shape}")
        m, n = r.shape
        if m == 0 and not allow_empty:
            raise ScanError("ranges: empty input (0 scans); expected at least one scan")
        if n != layout.n_beams:
            raise ScanError(
                f"ranges: {n} beams per scan, but the layout has n_beams={layout.n_beams}"
            )
        neg = np.isfinite(r) & (r < 0.0)
        if neg.any():
            i, j = np.argwhere(neg)[0]
            raise ScanError(
                f"ranges: negative range {fmt_number(r[i, j])} m at scan {i}, beam {j} "
                f"({int(neg.sum())} negative values); expected ranges >= 0 (NaN/inf mark invalid)"
            )
        try:
            range_min = float(range_min)
            range_max = float(range_max)
        except (TypeError, ValueError):
            raise ScanError(
                f"range limits: expected numbers (m), got range_min={fmt_number(range_min)}, "
                f"range_max={fmt_number(range_max)}"
            ) from None
        if not (math.isfinite(range_min) and range_min >= 0.0):
            raise ScanError(
                f"range_min: expected a finite value >= 0, got {fmt_number(range_min)}"
            )
        if not (math.isfinite(range_max) and range_max > range_min):
            raise ScanError(
                f"range_max: expected a finite value > range_min={fmt_number(range_min)}, "
                f"got {fmt_number(range_max)}"
            )

        self._set_columns(m, timestamps=timestamps, poses=poses, labels=labels,
                          class_names=class_names, runs=runs, meta=meta)  # fmt: skip
        rec, n_rec = _record_index(record_index, n_records, m)

        self._ranges = r
        self._record_index = rec
        self.n_records = n_rec
        self.layout = layout
        self.range_min = range_min
        self.range_max = range_max

    # ----------------------------------------------------------------- columns
    @property
    def ranges(self) -> NDArray[np.float64]:
        """``(M, N)`` ranges in metres (read-only view)."""
        return self._ro(self._ranges)

    @property
    def record_index(self) -> NDArray[np.int64]:
        """``(M,)`` index of each scan's record in the input as written (see the class doc)."""
        return self._ro(self._record_index)

    @property
    def n_beams(self) -> int:
        return self.layout.n_beams

    @property
    def has_poses(self) -> bool:
        return self._poses is not None and bool(np.isfinite(self._poses).all(axis=1).any())

    def steps(self) -> NDArray[np.float64]:
        """``(M,)`` metres driven into each scan since the previous scan of its run (the
        Euclidean distance of consecutive ``x, y``), in stored order. NaN where it is not known:
        no poses, a pose that is not finite, the first scan of a run, and every scan of a run
        that never moves (a log whose poses are all zero has no odometry, not a parked robot).
        """
        if self._poses is None:
            return np.full(len(self), np.nan)
        d = self._per_run_diff(self._poses[:, :2])
        d = np.hypot(d[:, 0], d[:, 1])
        for run in self.run_names:  # a run that never moves: unknown, not standing still
            idx = self._runs == run
            if not np.nan_to_num(d[idx], nan=0.0).any():
                d[idx] = np.nan
        return d

    def intervals(self) -> NDArray[np.float64]:
        """``(M,)`` seconds since the previous scan of the same run, in stored order; NaN at a
        run's first scan and where time does not go forward."""
        dt = self._per_run_diff(self._timestamps[:, None])[:, 0]
        return np.where(dt > 0, dt, np.nan)

    def _per_run_diff(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """``values[t] - values[t-1]`` (M, D) within each run (rows in stored order), NaN at
        each run's first row."""
        out = np.full(values.shape, np.nan)
        for run in self.run_names:
            idx = np.flatnonzero(self._runs == run)
            out[idx[1:]] = np.diff(values[idx], axis=0)
        return out

    def __repr__(self) -> str:
        return (
            f"ScanSet({len(self)} scans, {self.layout.describe()}, range {self.range_min}.."
            f"{self.range_max} m, runs={list(self.run_names)}, classes={list(self._class_names)})"
        )

    # ----------------------------------------------------------------- derived sets
    def with_labels(self, labels: ArrayLike, class_names: Sequence[str] | None = None) -> ScanSet:
        """A copy with new labels (strings or codes, as in the constructor)."""
        return self._rebuild(labels=labels, class_names=class_names)

    def with_runs(self, runs: ArrayLike) -> ScanSet:
        """A copy with new run ids."""
        return self._rebuild(runs=runs)

    def with_ranges(self, ranges: ArrayLike, layout: BeamLayout | None = None) -> ScanSet:
        """A copy with new ranges (and optionally a new layout), same per-scan columns."""
        return self._rebuild(ranges=ranges, layout=layout or self.layout)

    def resample(self, layout: BeamLayout) -> ScanSet:
        """A copy re-expressed in another beam ``layout`` (:func:`placelab.scan.resample_ranges`:
        interpolation in angle that never bridges a range discontinuity; beams outside this
        set's field of view read NaN, a no-return reading). Same per-scan columns; the source
        layout is kept in ``meta["resampled_from"]``. The same layout returns ``self``."""

        if not isinstance(layout, BeamLayout):
            raise ScanError(f"resample: expected a BeamLayout, got {type(layout).__name__}")
        if layout.matches(self.layout):
            return self
        r = resample_ranges(
            self._ranges, self.layout, layout, range_min=self.range_min, range_max=self.range_max
        )
        out = self._rebuild(ranges=r, layout=layout)
        out.meta["resampled_from"] = self.layout.to_dict()
        return out

    def map_classes(self, mapping: Mapping[str, str | None]) -> ScanSet:
        """Rename or merge classes; a class mapped to ``None`` becomes unlabeled.

        Classes not in ``mapping`` keep their name.
        """
        names = self.label_names
        new = np.array(
            [mapping.get(s, s) or "" if s else "" for s in names.tolist()], dtype=np.str_
        )
        return self._rebuild(labels=new, class_names=None)

    @classmethod
    def concat(cls, sets: Iterable[ScanSet], *, same_input: bool = False) -> ScanSet:
        """Concatenate scan sets of one beam layout and range limits.

        Class names are the union in order of first appearance; labels are re-coded. Run ids are
        kept as they are, so two sets that use the same run id end up in the same run. Record
        indices count on through the inputs: set ``k``'s are offset by the ``n_records`` of the
        sets before it (so index ``i`` of a label file means the ``i``-th record of the inputs
        as written, taken in order). With ``same_input`` the sets are parts of one input (the
        chunks of ``placelab.io.iter_carmen_chunks``): record indices are kept as they are.
        """
        sets = list(sets)
        if not sets:
            raise ScanError("concat: no scan sets given")
        first = sets[0]
        for k, s in enumerate(sets[1:], start=1):
            if (why := s.layout.mismatch(first.layout)) is not None:
                raise ScanError(
                    f"concat: scan set {k} has layout {s.layout.describe()}, expected "
                    f"{first.layout.describe()}: {why} (resample one of them first)"
                )
            if (s.range_min, s.range_max) != (first.range_min, first.range_max):
                raise ScanError(
                    f"concat: scan set {k} has range limits {s.range_min}..{s.range_max} m, "
                    f"expected {first.range_min}..{first.range_max} m"
                )
        if same_input:
            offsets = np.zeros(len(sets) + 1, dtype=np.int64)
            offsets[-1] = max(s.n_records for s in sets)
        else:
            offsets = np.cumsum([0] + [s.n_records for s in sets])
        record_index = np.concatenate(
            [s._record_index + off for s, off in zip(sets, offsets[:-1], strict=True)]
        )
        return cls(
            np.concatenate([s._ranges for s in sets]),
            first.layout,
            range_min=first.range_min,
            range_max=first.range_max,
            **cls._concat_columns(sets),
            record_index=record_index,
            n_records=int(offsets[-1]),
            allow_empty=True,
        )

    # ----------------------------------------------------------------- internals
    def _replace(self, idx: np.ndarray) -> ScanSet:
        out = ScanSet.__new__(ScanSet)
        out._ranges = self._ranges[idx]
        out._record_index = self._record_index[idx]
        out.n_records = self.n_records
        out.layout = self.layout
        out.range_min = self.range_min
        out.range_max = self.range_max
        self._copy_columns(out, idx)
        return out

    def _rebuild(self, **changes: Any) -> ScanSet:
        kw: dict[str, Any] = {
            "ranges": self._ranges,
            "layout": self.layout,
            "range_min": self.range_min,
            "range_max": self.range_max,
            "timestamps": self._timestamps,
            "poses": self._poses,
            "labels": self._labels,
            "class_names": self._class_names,
            "runs": self._runs,
            "meta": self.meta,
            "record_index": self._record_index,
            "n_records": self.n_records,
            "allow_empty": True,
        }
        kw.update(changes)
        ranges = kw.pop("ranges")
        layout = kw.pop("layout")
        return ScanSet(ranges, layout, **kw)


def _record_index(
    record_index: ArrayLike | None, n_records: int | None, m: int
) -> tuple[np.ndarray, int]:
    """Checked ``(record_index, n_records)``: whole numbers ``0 <= r < n_records``."""
    if record_index is None:
        rec = np.arange(m, dtype=np.int64)
    else:
        arr = np.asarray(record_index)
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            raise ScanError(
                f"record_index: expected whole numbers (record positions), got {arr.dtype}"
            )
        rec = _as_1d("record_index", arr, m, np.int64)
        if m and rec.min() < 0:
            raise ScanError(
                f"record_index: {fmt_number(rec.min())} is negative; expected indices >= 0"
            )
    top = int(rec.max()) + 1 if m else 0
    if n_records is None:
        return rec, top
    try:
        whole = not isinstance(n_records, bool) and int(n_records) == n_records
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole or n_records < top:
        raise ScanError(
            f"n_records: {fmt_number(n_records)}; expected a whole number >= {top} "
            "(one more than the largest record index)"
        )
    return rec, int(n_records)
