"""``benchmarks/bench_motion.py``: keyframes and heading change per metre of a trajectory."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_motion import keyframes, per_metre, rotation


def test_keyframes_keep_a_pose_per_metre_or_per_25_degrees() -> None:
    # 0.1 m steps along x for 2 m, then a turn on the spot by 108 degrees in 6-degree steps
    drive = np.array([[0.1 * i, 0.0, 0.0] for i in range(21)])
    turn = np.array([[2.0, 0.0, math.radians(6 * k)] for k in range(1, 19)])
    kept = keyframes(np.vstack([drive, turn]))
    np.testing.assert_allclose(kept[:3, 0], [0.0, 1.0, 2.0], atol=1e-9)
    # the turn keeps the first pose 25 degrees or more past the last kept one
    np.testing.assert_allclose(np.degrees(kept[3:, 2]), [30.0, 60.0, 90.0], atol=1e-9)


def test_rotation_counts_the_heading_change_across_the_wrap() -> None:
    poses = np.array([[0, 0, math.radians(170)], [1, 0, math.radians(-170)], [1.1, 0, 0.0]])
    metres, total, short = rotation(poses)
    assert metres == pytest.approx(1.1)
    assert math.degrees(total) == pytest.approx(20.0 + 170.0)  # across +-180, not 340
    assert math.degrees(short) == pytest.approx(170.0)  # only the 0.1 m step is short
    m, all_deg, short_deg = per_metre([(metres, total, short), (0.9, 0.0, 0.0)])
    assert m == pytest.approx(2.0)
    assert all_deg == pytest.approx(190.0 / 2.0)
    assert short_deg == pytest.approx(170.0 / 2.0)
    assert math.isnan(per_metre([(0.0, 0.0, 0.0)])[1])
