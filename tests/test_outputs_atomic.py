"""Outputs are complete or absent: a classify or features run killed while writing leaves the
earlier file as it was (issue: 656 of 50,000 rows looked finished and replaced the old file)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import ScanPredictions


def _preds(m: int) -> ScanPredictions:
    p = np.full((m, 2), 0.5)
    return ScanPredictions(
        class_names=("a", "b"), proba=p, true_labels=np.array([""] * m),
        runs=np.array(["r"] * m), timestamps=np.arange(m, dtype=float),
    )  # fmt: skip


def test_a_predictions_write_that_dies_leaves_the_earlier_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "pred.csv"
    _preds(3).write_csv(out)
    before = out.read_bytes()

    real_writer = csv.writer

    class Dying:
        def __init__(self, fh: object) -> None:
            self._w = real_writer(fh)  # type: ignore[arg-type]
            self.n = 0

        def writerow(self, row: object) -> None:
            self.n += 1
            if self.n > 100:
                raise KeyboardInterrupt  # as a user's Ctrl-C in the middle of the file
            self._w.writerow(row)  # type: ignore[arg-type]

    monkeypatch.setattr(csv, "writer", Dying)
    with pytest.raises(KeyboardInterrupt):
        _preds(50_000).write_csv(out)
    assert out.read_bytes() == before  # the old file, whole
    assert [p.name for p in tmp_path.iterdir()] == ["pred.csv"]  # no temporary left behind


def test_features_output_is_written_atomically(tmp_path: Path) -> None:
    from placelab.cli.app import main
    from placelab.io import write_scanset
    from placelab.sim import simulate_building

    scans = simulate_building("compact", seed=1, n_runs=1, scale=0.02)
    src = tmp_path / "s.npz"
    write_scanset(scans, src)
    out = tmp_path / "f.csv"
    assert main(["features", str(src), "-o", str(out)]) == 0
    rows = out.read_text().splitlines()
    assert len(rows) == len(scans) + 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.csv", "s.npz"]
