"""The record of ``benchmarks/bench_switches.py``: the causal F-bar, every other switch as its
change against the causal F-bar of the same log, and the causal recall per class."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_switches import record_rows


def test_rows_are_changes_against_the_causal_filter_of_each_log() -> None:
    table = {
        "a": {"causal": (60.0, {"corridor": 70.0, "room": 80.0, "doorway": 25.0}),
              "lag 1 m": (62.5, {}), "align coral": (50.04, {})},
        "b": {"causal": (90.0, {"corridor": 91.0}),
              "lag 1 m": (89.7, {}), "align coral": (90.0, {})},
    }  # fmt: skip
    rows = {r.key: r.cells for r in record_rows(table)}
    assert list(rows) == ["causal", "lag-1-m", "align-coral", "causal-recall"]
    assert rows["causal"] == ("60.0", "90.0")
    assert rows["lag-1-m"] == ("+2.5", "-0.3")
    assert rows["align-coral"] == ("-10.0", "+0.0")
    assert rows["causal-recall"] == ("70.0 / 80.0 / 25.0", "91.0 / - / -")
