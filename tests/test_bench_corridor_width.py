"""``benchmarks/bench_corridor_width.py``: the passage width per labelled class."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_corridor_width import width_by_class
from placelab.scan import UNLABELED, BeamLayout, ScanSet


def _corridor_scans(width: float, n: int) -> np.ndarray:
    """Ranges of a front 180-beam laser in the middle of a straight corridor ``width`` wide,
    looking along it (walls at y = +-width / 2; beams that hit no wall read 30 m, no return)."""
    angles = BeamLayout.from_fov(180.0, 180).angles
    s = np.abs(np.sin(angles))
    r = np.where(s > 1e-9, (width / 2) / np.maximum(s, 1e-9), 30.0)
    return np.repeat(np.minimum(r, 30.0)[None, :], n, axis=0)


def test_width_is_the_wall_to_wall_distance_per_class_unlabelled_left_out() -> None:
    ranges = np.vstack([_corridor_scans(2.0, 4), _corridor_scans(6.0, 3), _corridor_scans(1.0, 2)])
    scans = ScanSet(
        ranges,
        BeamLayout.from_fov(180.0, 180),
        range_max=30.0,
        labels=[0] * 4 + [1] * 3 + [UNLABELED] * 2,
        class_names=["corridor", "hall"],
    )
    got = width_by_class(scans)
    assert list(got) == ["corridor", "hall"]  # the unlabelled 1 m scans are not a class
    n, q = got["corridor"]
    assert n == 4 and q == pytest.approx([2.0, 2.0, 2.0], abs=0.05)
    n, q = got["hall"]
    assert n == 3 and q == pytest.approx([6.0, 6.0, 6.0], abs=0.05)
