"""Per-scan predictions and their CSV: one schema for ``placelab classify`` and for reports.

Columns: ``scan_index, run, timestamp, x, y, theta, true_label, label, p_<class>...``, one row
per scan in input order; ``timestamp``/pose cells are empty where unknown, ``true_label`` is
empty for unlabelled scans.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from placelab.classifier.errors import ClassifierError

#: Leading columns of a predictions CSV (then one ``p_<class>`` column per class).
PREDICTION_COLUMNS: tuple[str, ...] = (
    "scan_index", "run", "timestamp", "x", "y", "theta", "true_label", "label",
)  # fmt: skip


def _fmt(v: float) -> str:
    return "" if not math.isfinite(float(v)) else f"{float(v):.6f}"


@dataclass(frozen=True)
class ScanPredictions:
    """A classifier's output on M scans.

    Attributes:
        class_names: the K classes, the column order of ``proba``.
        proba: (M, K) posteriors.
        true_labels: (M,) the scans' own class names, ``""`` when unlabelled.
        runs: (M,) run id of every scan.
        timestamps: (M,) seconds, NaN where unknown.
        poses: (M, 3) ``x, y, theta`` (m, m, rad) or None.
        decisions: (M,) the classifier's decisions as codes into ``class_names`` (its
            decision rule, e.g. the learned DBMM's offsets), or None for the arg-max of
            ``proba``.
    """

    class_names: tuple[str, ...]
    proba: NDArray[np.float64]
    true_labels: NDArray[np.str_]
    runs: NDArray[np.str_]
    timestamps: NDArray[np.float64]
    poses: NDArray[np.float64] | None = None
    decisions: NDArray[np.int64] | None = None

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

    def write_csv(self, path: str | PathLike[str]) -> Path:
        """Write the predictions CSV (schema in the module docstring); returns the path."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        labels = self.labels
        nan3 = (math.nan,) * 3
        with out.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow([*PREDICTION_COLUMNS, *[f"p_{c}" for c in self.class_names]])
            for i in range(len(self)):
                pose = self.poses[i] if self.poses is not None else nan3
                w.writerow([
                    i, self.runs[i], _fmt(self.timestamps[i]), *(_fmt(v) for v in pose),
                    self.true_labels[i], labels[i], *(f"{v:.6g}" for v in self.proba[i]),
                ])  # fmt: skip
        return out

