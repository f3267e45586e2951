"""``placelab.mapping.label_log_files`` called as a library (no CLI): a log labelled by pose
from a labelled map named by files, the CSV and the figure written, the result's fields."""

from __future__ import annotations

import csv
from pathlib import Path

from placelab.io import MapSource, write_scanset
from placelab.mapping import LabelRequest, label_log_files
from test_fused_cli import _write_map


def test_label_log_files(tmp_path: Path) -> None:
    from placelab.io import read_map_source
    from placelab.sim import simulate_scans

    yml, labels = _write_map(tmp_path / "map")
    source = MapSource(yml, labels, {77: "room", 115: "corridor", 179: "doorway"})
    occ, lab = read_map_source(source)
    (sim,) = simulate_scans(occupancy=occ, labels=lab, n_runs=1, scale=0.2).values()
    write_scanset(sim, tmp_path / "log.npz")
    out, png = tmp_path / "labels.csv", tmp_path / "labels.png"
    res = label_log_files(LabelRequest(tmp_path / "log.npz", source, out, plot=png))
    assert res.output == out and res.plot == png and png.is_file()
    assert res.labelled.registration is None and len(res.labelled.scans) == len(sim)
    # scans simulated in the map take the map's label at their pose
    assert res.labelled.scans.label_names.tolist() == sim.label_names.tolist()
    assert sum(res.counts.values()) == len(sim) and list(res.counts) == sorted(res.counts)
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["label"] for r in rows] == sim.label_names.tolist()
    assert res.lines[0] == f"figure {png}"
    assert res.lines[-1].startswith(f"{out}: {len(sim)} scans; ")
    assert "(unknown: 0 with no labelled cell within 0.3 m, 0 ties)" in res.lines[-1]
