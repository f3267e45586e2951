"""The far-share measurement of ``benchmarks/bench_near_path.py``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_near_path import far_shares  # noqa: E402


def test_far_shares_count_the_simulated_scans_away_from_the_real_path() -> None:
    real = np.column_stack([np.linspace(0.0, 10.0, 101), np.zeros(101)])  # along y = 0
    sim = np.array([[1.0, 0.5], [5.0, 1.9], [5.0, 2.1], [12.5, 0.0], [3.0, -3.0]])
    labels = np.array(["corridor", "corridor", "room", "room", "doorway"])
    got = far_shares(sim, labels, real, metres=2.0)
    assert got["all"] == pytest.approx(60.0)  # 2.1 m off, 2.5 m past the end, 3 m off
    assert got["corridor"] == 0.0 and got["room"] == 100.0 and got["doorway"] == 100.0
    assert "hall" not in got
    assert far_shares(sim, labels, real, metres=3.5)["all"] == 0.0
