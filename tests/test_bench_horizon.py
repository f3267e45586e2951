"""``benchmarks/bench_horizon.py``: the per-scan cost of the horizon block."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_horizon import CAPS, measure
from placelab.scan import BeamLayout


def test_every_cap_is_timed_without_and_with_the_block() -> None:
    layout = BeamLayout.from_fov(180.0, 180)
    ranges = np.random.default_rng(0).uniform(0.3, 25.0, size=(20, 180))
    costs = measure(ranges, layout, 0.02, 30.0, repeat=1)
    assert [(c.cap, c.horizon) for c in costs] == [(c, h) for c in CAPS for h in (False, True)]
    assert all(c.one_us > 0 and c.batch_us > 0 for c in costs)
