"""The whole user path on a real robot log, through the real entry point: simulate scans in the
log's beam layout, train on them, classify the real Intel lab log, draw its map."""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.cli.app import main

pytestmark = pytest.mark.shared


def _flaser_timestamps(path: Path) -> list[float]:
    """Timestamps of the FLASER lines, read straight from the log (not through placelab)."""
    out = []
    with gzip.open(path, "rt") as fh:
        for line in fh:
            if line.startswith("FLASER "):
                f = line.split()
                n = int(f[1])
                out.append(float(f[2 + n + 6]))  # n ranges, then x y theta odom_x odom_y odom_th
    return out


def test_sim_trained_model_classifies_the_real_intel_log(
    datasets_raw: Path, tmp_path: Path
) -> None:
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    sim = tmp_path / "sim"
    model = tmp_path / "m.skops"
    pred = tmp_path / "pred.csv"
    png = tmp_path / "map.png"
    args = ["simulate", "--building", "fr52", "--laser", "intel", "--scale", "0.3"]
    assert main([*args, "-o", str(sim)]) == 0
    assert (
        main(["train", str(sim), "--model", "svm-bp", "--range-cap", "10", "-o", str(model)]) == 0
    )
    assert (
        main(["classify", str(log), "--model", str(model), "-o", str(pred), "--plot", str(png)])
        == 0
    )

    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    stamps = _flaser_timestamps(log)
    assert len(rows) == len(stamps) == 910  # every scan of the log, none dropped
    assert [int(r["scan_index"]) for r in rows] == list(range(910))
    np.testing.assert_allclose([float(r["timestamp"]) for r in rows], stamps, atol=1e-6)
    pcols = [c for c in rows[0] if c.startswith("p_")]
    assert {c[2:] for c in pcols} >= {"corridor", "room", "doorway"}
    p = np.array([[float(r[c]) for c in pcols] for r in rows])
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-4)
    labels = [r["label"] for r in rows]
    assert all(lab == pcols[int(np.argmax(pi))][2:] for lab, pi in zip(labels, p, strict=True))
    # a model trained on simulation alone is weak here (docs/results.md), but it is not constant
    assert len(set(labels)) >= 2

    img = np.asarray(Image.open(png).convert("L"))
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert (img < 128).mean() > 0.01  # the map drawn from the scans' end points is there
