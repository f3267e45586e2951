"""The thinning, scoring and record of benchmarks/bench_sparse.py (the figures of the sparse
section of docs/temporal.md and docs/results/15-sparse.json)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_sparse
from placelab.scan import BeamLayout, ScanSet


def scans_along(x: list[float], runs: list[str]) -> ScanSet:
    n = len(x)
    poses = np.column_stack([x, np.zeros(n), np.zeros(n)])
    return ScanSet(
        np.full((n, 4), 2.0), BeamLayout(-1.5, 1.0, 4), range_max=10.0,
        timestamps=np.arange(n, dtype=float), poses=poses, runs=runs,
        labels=["room"] * n, class_names=["room"],
    )  # fmt: skip


def test_thin_keeps_a_scan_each_spacing_metres_per_run() -> None:
    x = [0.0, 0.2, 0.4, 0.6, 0.9, 1.0, 1.3, 0.0, 0.7, 0.8]
    s = scans_along(x, ["a"] * 7 + ["b"] * 3)
    t = bench_sparse.thin(s, 0.5)
    # run a: 0.0, then 0.6 (>= 0.5 from 0.0), then 1.3 (0.7 from 0.6); run b restarts
    np.testing.assert_allclose(np.asarray(t.poses)[:, 0], [0.0, 0.6, 1.3, 0.0, 0.7])
    assert list(np.asarray(t.runs)) == ["a", "a", "a", "b", "b"]
    np.testing.assert_allclose(t.steps(), [np.nan, 0.6, 0.7, np.nan, 0.7])
    assert bench_sparse.thin(s, 0.0) is s


def test_metrics_are_fbar_and_recall_over_labelled_scans() -> None:
    truth = np.array(["corridor", "corridor", "doorway", "room", ""])
    pred = np.array(["corridor", "hall", "doorway", "corridor", "room"])
    m = bench_sparse.metrics(truth, pred)
    assert m["n"] == 4
    assert m["recall"] == {"corridor": 50.0, "doorway": 100.0, "room": 0.0}
    # F corridor 2*1/(2+2) = 0.5, doorway 1, room 0 (a predicted hall is an error)
    assert m["f_bar"] == pytest.approx(100 * 1.5 / 3)


def test_record_pairs_before_and_after_rows(tmp_path: Path) -> None:
    def row(what: str, f: float) -> dict:
        rec = {"corridor": 80.0, "room": 70.0, "doorway": 20.0}
        return {"set": "intel-lab", "spacing": 0.5, "mean_step": 0.58, "what": what, "n": 10,
                "recall": rec, "f_bar": f}  # fmt: skip

    rows_b = [row("causal", 55.5), row("mixture argmax", 1.0)]
    rows_a = [row("causal", 63.6), row("mixture argmax", 2.0)]
    (tmp_path / "b.json").write_text(json.dumps({"measured": "then", "rows": rows_b}))
    (tmp_path / "a.json").write_text(json.dumps({"measured": "now", "rows": rows_a}))
    out = tmp_path / "15.json"
    bench_sparse.write_record(out, [str(tmp_path / "b.json")], [str(tmp_path / "a.json")], [])
    table = json.loads(out.read_text())["tables"][0]
    assert table["id"] == "sparse" and table["measured"] == "before then; after now"
    assert [r["cells"] for r in table["rows"]] == [["55.5", "80 / 70 / 20", "63.6", "80 / 70 / 20"]]
    # two pairs, one of them of two files per side: rows prefixed by their tag
    both = f"{tmp_path / 'b.json'},{tmp_path / 'b.json'}"
    bench_sparse.write_record(
        out, [str(tmp_path / "b.json"), both], [str(tmp_path / "a.json")] * 2, ["s0.3", "full"]
    )
    keys = [r["key"] for r in json.loads(out.read_text())["tables"][0]["rows"]]
    assert [k.split(":")[0] for k in keys] == ["s0.3", "full"]
    with pytest.raises(SystemExit, match="as many --before as --after"):
        bench_sparse.write_record(out, [str(tmp_path / "b.json")], [], [])
