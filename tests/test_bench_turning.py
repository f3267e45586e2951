"""``benchmarks/bench_turning.py``: which scans count as taken while turning, and the rates."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_turning import rates, record_rows, turning


def test_turning_is_degrees_per_metre_within_a_run() -> None:
    # straight 0.5 m steps, then a turn on the spot (10 deg, no travel), then 0.5 m with a
    # 10 deg heading change (20 deg/m), then the first scan of another run
    poses = np.array(
        [[0, 0, 0], [0.5, 0, 0], [0.5, 0, math.radians(10)], [1.0, 0, math.radians(20)],
         [5.0, 5.0, math.radians(170)]]
    )  # fmt: skip
    runs = np.array(["a", "a", "a", "a", "b"])
    assert turning(poses, runs, 30.0).tolist() == [False, False, True, False, False]
    assert turning(poses, runs, 15.0).tolist() == [False, False, True, True, False]


def test_rates_split_recall_by_turning() -> None:
    truth = np.array(["corridor"] * 4 + ["room"] * 2)
    pred = np.array(["corridor", "room", "corridor", "corridor", "room", "corridor"])
    turn = np.array([True, True, False, False, True, False])
    got = rates(truth, pred, turn)
    assert got["corridor turning share"] == 50.0
    assert got["corridor recall turning"] == 50.0
    assert got["corridor recall straight"] == 100.0
    assert got["corridor as room turning"] == 50.0
    assert got["corridor as room straight"] == 0.0
    assert got["room recall turning"] == 100.0 and got["room recall straight"] == 0.0
    assert got["doorway recall turning"] is None
    row = record_rows({"log": got})[0]
    assert row.key == "log" and row.cells[:3] == ("50.0", "50.0", "100.0")
    assert row.cells[-1] == "-"
