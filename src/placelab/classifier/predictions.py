"""Per-scan predictions and their CSV: one schema for ``placelab classify`` and for reports.

Columns: ``scan_index, run, timestamp, x, y, theta, true_label, label, p_<class>...``, one row
per scan in input order; ``scan_index`` is the scan's record index in the input as written
(what a label CSV's ``scan_index`` names: ``0..M-1`` unless records were skipped or the input
is a part of a larger set), ``timestamp``/pose cells are empty where unknown, ``true_label`` is
empty for unlabelled scans. When the scans came from several input files a ``source`` column
(the input file of each scan) follows ``run``. :meth:`ScanPredictions.write_csv` writes the
schema and :meth:`ScanPredictions.read_csv` reads it back (the one home of the format).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from placelab.classifier.errors import ClassifierError
from placelab.io import atomic_write, check_output_path

#: Leading columns of a predictions CSV (then one ``p_<class>`` column per class).
PREDICTION_COLUMNS: tuple[str, ...] = (
    "scan_index", "run", "timestamp", "x", "y", "theta", "true_label", "label",
)  # fmt: skip


def _fmt(v: float) -> str:
    return "" if not math.isfinite(float(v)) else f"{float(v):.6f}"


@dataclass(frozen=True)
class ScanPredictions:
    """A classifier's output on M scans.

    Attributes
    ----------
    class_names : tuple of str
        The K classes, the column order of ``proba``.
    proba : NDArray[np.float64]
        ``(M, K)`` posteriors.
    true_labels : NDArray[np.str_]
        ``(M,)`` the scans' own class names, ``""`` when unlabelled.
    runs : NDArray[np.str_]
        ``(M,)`` run id of every scan.
    timestamps : NDArray[np.float64]
        ``(M,)`` seconds, NaN where unknown.
    poses : NDArray[np.float64] or None, default=None
        ``(M, 3)`` ``x, y, theta`` (m, m, rad) or None.
    decisions : NDArray[np.int64] or None, default=None
        ``(M,)`` the classifier's decisions as codes into ``class_names`` (its decision rule,
        e.g. the learned DBMM's offsets), or None for the arg-max of ``proba``.
    sources : NDArray[np.str_] or None, default=None
        ``(M,)`` input file of every scan, or None (one input; no ``source`` column).
    scan_indices : NDArray[np.int64] or None, default=None
        ``(M,)`` each scan's record index in the input as written (``ScanSet.record_index``:
        what a label CSV's ``scan_index`` names, so that labels by index find the same scans
        in ``classify --labels`` and ``score --labels`` even when records were skipped), or
        None for ``0..M-1``. The ``scan_index`` column.
    """

    class_names: tuple[str, ...]
    proba: NDArray[np.float64]
    true_labels: NDArray[np.str_]
    runs: NDArray[np.str_]
    timestamps: NDArray[np.float64]
    poses: NDArray[np.float64] | None = None
    decisions: NDArray[np.int64] | None = None
    sources: NDArray[np.str_] | None = None
    scan_indices: NDArray[np.int64] | None = None

    def __post_init__(self) -> None:
        m = self.proba.shape[0]
        if self.proba.shape != (m, len(self.class_names)):
            raise ClassifierError(
                f"proba has shape {self.proba.shape}, expected ({m}, {len(self.class_names)})"
            )
        for name in ("true_labels", "runs", "timestamps"):
            if np.shape(getattr(self, name)) != (m,):
                raise ClassifierError(
                    f"{name}: shape {np.shape(getattr(self, name))}, expected ({m},)"
                )
        if self.decisions is not None and np.shape(self.decisions) != (m,):
            raise ClassifierError(f"decisions: shape {np.shape(self.decisions)}, expected ({m},)")
        if self.poses is not None and np.shape(self.poses) != (m, 3):
            raise ClassifierError(f"poses: shape {np.shape(self.poses)}, expected ({m}, 3)")
        if self.sources is not None and np.shape(self.sources) != (m,):
            raise ClassifierError(f"sources: shape {np.shape(self.sources)}, expected ({m},)")
        if self.scan_indices is not None and np.shape(self.scan_indices) != (m,):
            raise ClassifierError(
                f"scan_indices: shape {np.shape(self.scan_indices)}, expected ({m},)"
            )

    @property
    def indices(self) -> NDArray[np.int64]:
        """(M,) the ``scan_index`` column: :attr:`scan_indices`, else ``0..M-1``."""
        if self.scan_indices is not None:
            return np.asarray(self.scan_indices, dtype=np.int64)
        return np.arange(len(self), dtype=np.int64)

    def __len__(self) -> int:
        return int(self.proba.shape[0])

    @property
    def codes(self) -> NDArray[np.int64]:
        """(M,) predicted class codes into ``class_names``: the classifier's decisions, else
        the arg-max of ``proba``."""
        if self.decisions is not None:
            return np.asarray(self.decisions, dtype=np.int64)
        return np.argmax(self.proba, axis=1).astype(np.int64)

    @property
    def labels(self) -> NDArray[np.str_]:
        """(M,) predicted class names."""
        return np.asarray(self.class_names, dtype=str)[self.codes]

    def true_codes(self) -> NDArray[np.int64]:
        """(M,) the true labels as codes into ``class_names``; -1 for unlabelled scans and for
        classes the model does not know."""
        lut = {n: k for k, n in enumerate(self.class_names)}
        return np.array([lut.get(str(s), -1) for s in self.true_labels], dtype=np.int64)

    def counts(self) -> dict[str, int]:
        """Predicted scans per class (classes never predicted left out)."""
        names, n = np.unique(self.labels, return_counts=True)
        order = {c: k for k, c in enumerate(self.class_names)}
        pairs = sorted(zip(names.tolist(), n.tolist(), strict=True), key=lambda t: order[t[0]])
        return {str(c): int(k) for c, k in pairs}

    def columns(self) -> list[str]:
        """Header of the CSV this record writes."""
        lead = list(PREDICTION_COLUMNS)
        if self.sources is not None:
            lead.insert(lead.index("run") + 1, "source")
        return [*lead, *[f"p_{c}" for c in self.class_names]]

    def write_csv(self, path: str | PathLike[str]) -> Path:
        """Write the predictions CSV (schema in the module docstring) atomically: a run killed
        while writing leaves the earlier file, never a complete-looking part.

        Parameters
        ----------
        path : str or PathLike
            The CSV file to write.

        Returns
        -------
        Path
            The path written.
        """
        out = check_output_path(Path(path))
        labels = self.labels
        index = self.indices
        nan3 = (math.nan,) * 3
        with atomic_write(out, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(self.columns())
            for i in range(len(self)):
                pose = self.poses[i] if self.poses is not None else nan3
                src = [] if self.sources is None else [self.sources[i]]
                w.writerow([
                    index[i], self.runs[i], *src, _fmt(self.timestamps[i]),
                    *(_fmt(v) for v in pose),
                    self.true_labels[i], labels[i], *(f"{v:.6g}" for v in self.proba[i]),
                ])  # fmt: skip
        return out

    @classmethod
    def read_csv(cls, path: str | PathLike[str]) -> ScanPredictions:
        """Read a predictions CSV written by :meth:`write_csv` (``placelab classify``).

        The ``label`` column is the classifier's decision (kept as :attr:`decisions`; it must
        name one of the ``p_<class>`` classes).

        Parameters
        ----------
        path : str or PathLike
            The predictions CSV.

        Returns
        -------
        ScanPredictions
            Its rows, in file order.

        Raises
        ------
        ClassifierError
            Naming the file, line and column of a problem.
        """
        src = Path(path)
        try:
            fh = src.open(newline="", encoding="utf-8")
        except OSError as exc:
            raise ClassifierError(f"{src}: cannot read the predictions CSV: {exc}") from exc
        with fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise ClassifierError(f"{src}: empty file; expected a predictions CSV")
            header = [h.strip() for h in header]
            missing = [c for c in PREDICTION_COLUMNS if c not in header]
            pcols = [k for k, h in enumerate(header) if h.startswith("p_")]
            if missing or not pcols:
                what = f"lacks the column(s) {', '.join(missing) or 'p_<class>'}"
                raise ClassifierError(
                    f"{src}: {what}; expected a predictions CSV of placelab classify "
                    f"({', '.join(PREDICTION_COLUMNS)}, p_<class>...)"
                )
            col = {h: k for k, h in enumerate(header)}
            class_names = tuple(header[k][2:] for k in pcols)
            rows = list(reader)
        if not rows:
            raise ClassifierError(f"{src}: no rows; expected one row per scan")

        def num(cell: str, line: int, name: str) -> float:
            if not cell.strip():
                return math.nan
            try:
                return float(cell)
            except ValueError:
                raise ClassifierError(
                    f"{src}, line {line}: column {name}: {cell!r} is not a number"
                ) from None

        m = len(rows)
        proba = np.empty((m, len(pcols)))
        times = np.empty(m)
        poses = np.empty((m, 3))
        index = np.empty(m, dtype=np.int64)
        for i, row in enumerate(rows):
            line = i + 2
            if len(row) != len(header):
                raise ClassifierError(
                    f"{src}, line {line}: {len(row)} cells, expected {len(header)} (the header's)"
                )
            proba[i] = [num(row[k], line, header[k]) for k in pcols]
            times[i] = num(row[col["timestamp"]], line, "timestamp")
            poses[i] = [num(row[col[c]], line, c) for c in ("x", "y", "theta")]
            cell = row[col["scan_index"]].strip()
            if not cell.isdigit():
                raise ClassifierError(
                    f"{src}, line {line}: column scan_index: {cell!r} is not a whole number >= 0"
                )
            index[i] = int(cell)
        if not np.isfinite(proba).all():
            i = int(np.flatnonzero(~np.isfinite(proba).all(axis=1))[0])
            raise ClassifierError(f"{src}, line {i + 2}: empty or non-finite probability")
        preds = cls(
            class_names=class_names,
            proba=proba,
            true_labels=np.array([r[col["true_label"]].strip() for r in rows], dtype=str),
            runs=np.array([r[col["run"]] for r in rows], dtype=str),
            timestamps=times,
            poses=None if np.isnan(poses).all() else poses,
            sources=(
                np.array([r[col["source"]] for r in rows], dtype=str) if "source" in col else None
            ),
            scan_indices=None if np.array_equal(index, np.arange(m)) else index,
        )
        written = np.array([r[col["label"]].strip() for r in rows], dtype=str)
        lut = {c: k for k, c in enumerate(class_names)}
        codes = np.array([lut.get(str(c), -1) for c in written], dtype=np.int64)
        bad = np.flatnonzero(codes < 0)
        if bad.size:
            i = int(bad[0])
            raise ClassifierError(
                f"{src}, line {i + 2}: label {written[i]!r} is not one of the p_ columns' "
                f"classes {list(class_names)} ({bad.size} such row(s))"
            )
        # the label column is the classifier's decision (its own rule: the learned DBMM adds
        # per-class offsets), which need not be the arg-max of the rounded probabilities
        preds = replace(preds, decisions=codes)
        return preds
