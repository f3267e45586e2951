"""``benchmarks/bench_open_view.py``: the nearest return in front of the robot."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_open_view import OPEN_M, by_class, open_view, summary
from placelab.scan import UNLABELED, BeamLayout, ScanSet


def _centre_of_square(half: float, layout: BeamLayout) -> np.ndarray:
    """Ranges from the centre of a square room ``2 * half`` across, facing a wall."""
    a = layout.angles
    return half / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a)))


def test_open_view_is_the_nearest_wall_ahead_and_ignores_the_back_and_no_returns() -> None:
    layout = BeamLayout.from_fov(360.0, 360)
    r = _centre_of_square(5.0, layout)
    back = np.abs(layout.angles) > math.pi / 2 + 1e-9
    r_obstacle_behind = r.copy()
    r_obstacle_behind[np.flatnonzero(back)[10]] = 0.5  # behind the robot: not its view
    r_dead = r.copy()
    r_dead[np.argmin(np.abs(layout.angles))] = 0.0  # no return (<= range_min)
    r_dead[np.argmin(np.abs(layout.angles - 0.3))] = np.nan
    got = open_view(np.vstack([r, r_obstacle_behind, r_dead]), layout.angles, 0.02, 30.0)
    assert got == pytest.approx([5.0, 5.0, 5.0], abs=1e-6)
    # a beam at max range is no return either: a scan of nothing but max range reads inf
    assert open_view(np.full((1, 360), 30.0), layout.angles, 0.02, 30.0)[0] == math.inf


def test_summary_and_by_class_group_the_labelled_scans() -> None:
    layout = BeamLayout.from_fov(180.0, 180)
    ranges = np.vstack(
        [
            np.repeat(_centre_of_square(h, layout)[None], n, axis=0)
            for h, n in ((1.0, 4), (5.0, 3), (9.0, 2))
        ]
    )
    scans = ScanSet(
        ranges, layout, range_max=30.0, labels=[0] * 4 + [1] * 3 + [UNLABELED] * 2,
        class_names=["room", "hall"],
    )  # fmt: skip
    got = by_class(scans)
    assert list(got) == ["room", "hall"]  # the unlabelled scans are no class
    n, q, share = got["room"]
    assert n == 4 and q == pytest.approx([1.0, 1.0, 1.0], abs=1e-6) and share == 0.0
    n, q, share = got["hall"]
    assert n == 3 and q == pytest.approx([5.0, 5.0, 5.0], abs=1e-6) and share == 100.0
    n, q, share = summary(np.array([1.0, OPEN_M, 10.0, 2.0]))
    assert n == 4 and share == 50.0 and q[0] == pytest.approx(2.75)
    n, q, share = summary(np.array([]))
    assert n == 0 and all(math.isnan(v) for v in q) and math.isnan(share)
