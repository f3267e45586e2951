"""``benchmarks/bench_trees_threads.py``: the trees member's fit on one OpenMP thread and on
every core, timed, with its trees compared."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_trees_threads import SETTINGS, measure, report
from placelab.models import trees


def test_every_thread_setting_is_timed_and_gives_the_same_trees() -> None:
    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 5))
    y = np.where(X[:, 0] + 0.3 * rng.normal(size=300) > 0, "corridor", "room")
    rows = measure(X, y, repeat=2, busy_conditions=(False,))
    assert [r.threads for r in rows] == list(SETTINGS)
    assert all(r.condition == "idle" and r.what == "trees member" for r in rows)
    assert all(r.seconds > 0 and r.same_trees for r in rows)
    assert trees.FIT_THREADS == 1  # restored after each setting
    table = report(rows)
    assert "OpenMP's own" in table and table.count("\n") == len(rows)
