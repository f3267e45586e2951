"""``benchmarks/bench_corners.py``: how often a robot faces a wall close ahead, per class."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_corners import corner_shares
from placelab.scan import UNLABELED, BeamLayout, ScanSet

LAYOUT = BeamLayout.from_fov(180.0, 181)


def _box(front: float, left: float, right: float) -> np.ndarray:
    """Ranges from inside a box: a wall ``front`` m ahead and side walls ``left`` / ``right`` m
    away (the beams of a front laser at the robot's position)."""
    a = LAYOUT.angles
    c, s = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore"):
        to_front = np.where(c > 1e-9, front / c, np.inf)
        to_side = np.where(s > 1e-9, left / s, np.where(s < -1e-9, right / -s, np.inf))
    return np.minimum(np.minimum(to_front, to_side), 29.0)


def test_blocked_corner_and_enclosed_scans_per_class() -> None:
    dead_end = _box(1.5, 1.0, 1.0)  # a wall 1.5 m ahead, walls 1 m either side: enclosed
    corner = _box(1.5, 1.0, 25.0)  # the same, but the right side opens: a corner
    along = _box(25.0, 1.0, 1.0)  # a long corridor ahead: not blocked
    ranges = np.vstack([dead_end, corner, along, along, corner, corner])
    scans = ScanSet(
        ranges, LAYOUT, range_max=30.0, labels=[0, 0, 0, 0, 1, UNLABELED],
        class_names=["corridor", "room"],
    )  # fmt: skip
    got = corner_shares(scans)
    assert list(got) == ["corridor", "room"]  # the unlabelled scan is no class
    n, blocked, corner_share, enclosed = got["corridor"]
    assert n == 4 and (blocked, corner_share, enclosed) == pytest.approx((50.0, 25.0, 25.0))
    assert got["room"] == pytest.approx((1, 100.0, 100.0, 0.0))


def test_a_beam_without_a_return_counts_as_an_opening() -> None:
    r = _box(1.5, 1.0, 1.0)
    r[LAYOUT.angles < -np.radians(40)] = 30.0  # at range_max: no return on the right
    scans = ScanSet(r[None, :], LAYOUT, range_max=30.0, labels=[0], class_names=["corridor"])
    assert corner_shares(scans)["corridor"] == pytest.approx((1, 100.0, 100.0, 0.0))
