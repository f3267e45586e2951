"""``placelab.evaluation.gap_files`` called as a library (no CLI): simulated scans against two
other scan sets named by files, the JSON and one figure per set written, the result's fields."""

from __future__ import annotations

import json
from pathlib import Path

from placelab.evaluation import GapRequest, measure_gap_files
from placelab.features import FeatureConfig
from placelab.io import write_scanset


def test_gap_files(tmp_path: Path) -> None:
    from placelab.sim import simulate_building

    sim = tmp_path / "sim"
    sim.mkdir()
    write_scanset(simulate_building("compact", seed=1, n_runs=1, scale=0.05), sim / "a.npz")
    reals = []
    for k, style in enumerate(("long", "hall")):
        s = simulate_building(style, seed=2 + k, n_runs=1, scale=0.05)
        reals.append(write_scanset(s, tmp_path / f"{style}.npz"))
    res = measure_gap_files(
        GapRequest(
            sim, tuple(reals), output=tmp_path / "gap.json", plot=tmp_path / "gap.png",
            config=FeatureConfig(range_cap=10.0), top=3, cv=3,
        )
    )  # fmt: skip
    assert list(res.gaps) == [str(p) for p in reals]
    assert res.output == tmp_path / "gap.json"
    doc = json.loads(res.output.read_text())
    assert set(doc) == set(res.gaps)
    # several real sets: one figure each, named after the set
    assert res.plots == (tmp_path / "gap-long.png", tmp_path / "gap-hall.png")
    assert all(p.is_file() for p in res.plots)
    for line, (name, g) in zip(res.lines, res.gaps.items(), strict=True):
        assert line.startswith(f"{name}: AUC {g.auc:.3f} ({g.n_sim} sim, {g.n_real} real); ")
        assert line.split("; ")[1].count(", ") == 2  # top=3 features
