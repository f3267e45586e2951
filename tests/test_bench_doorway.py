"""The door-pass measurements of benchmarks/bench_doorway.py (the figures of docs/simulator.md)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_doorway


def test_passes_are_runs_of_doorway_scans() -> None:
    labels = ["room", "doorway", "doorway", "corridor", "doorway", "room", "doorway"]
    assert bench_doorway._passes(labels) == [(1, 3), (4, 5), (6, 7)]
    assert bench_doorway._passes(["room", "corridor"]) == []


@pytest.mark.parametrize("depth", [0.15, 0.4, 0.6])
def test_jamb_depth_is_the_side_walls_run_along_the_heading(depth: float) -> None:
    # a jamb face 0.45 m to the side from 0.1 m behind the robot to depth - 0.1 m ahead, then
    # the room opens: its far wall 3 m to the side and a wall 2.5 m ahead
    jx = np.linspace(-0.1, depth - 0.1, 30)
    x = np.concatenate([jx, np.linspace(0.5, 2.0, 20), np.full(10, 2.5)])
    y = np.concatenate([np.full(30, 0.45), np.full(20, 3.0), np.linspace(0.0, 1.0, 10)])
    assert bench_doorway._jamb_depth(x, y) == pytest.approx(depth, abs=1e-9)


def test_jamb_depth_none_without_a_side_wall_near_the_robot() -> None:
    assert bench_doorway._jamb_depth(np.array([1.0, 2.0]), np.array([0.5, 0.5])) is None
