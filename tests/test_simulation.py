"""``placelab.evaluation.simulate_sets`` called as a library (no CLI): the request in, the
scan-set files (and PNGs) written and the result record's fields out."""

from __future__ import annotations

from pathlib import Path

import pytest

from placelab.evaluation import SimulateRequest, simulate_sets
from placelab.io import ClassChoice, InputError, MapSource, read_map_source, read_scanset
from placelab.sim import laser_from, simulate_scans


def test_simulate_sets_writes_one_file_per_building(tmp_path: Path) -> None:
    heard: list[str] = []
    laser = laser_from("default")
    res = simulate_sets(
        SimulateRequest(
            output=tmp_path / "sim", building="compact", seed=5, n_runs=1, scale=0.05,
            laser=laser, classes=ClassChoice(keep=("corridor", "room")), plot=True,
        ),
        notify=heard.append,
    )  # fmt: skip
    plain = simulate_scans(building="compact", seed=5, n_runs=1, scale=0.05, laser=laser)
    assert list(res.sets) == list(plain)
    (name,) = res.sets
    n_door = int((plain[name].label_names == "doorway").sum())
    assert n_door > 0 and res.n_class_dropped == {name: n_door}
    assert res.files == (tmp_path / "sim" / f"{name}.npz",)
    assert res.plots == (tmp_path / "sim" / f"{name}.png",) and res.plots[0].is_file()
    written = read_scanset(res.files[0])
    assert list(written.class_names) == ["corridor", "room"]
    assert len(written) == len(plain[name]) and res.seconds > 0
    assert tuple(heard) == res.notes
    assert res.notes == (
        f"{name}: --classes: {n_door} labelled scan(s) of other classes are unlabelled now",
        f"wrote {res.files[0]}",
        f"wrote {res.plots[0]}",
    )
    assert res.summary.startswith(f"{len(plain[name])} scans ({laser.layout.describe()}) in ")


def test_simulate_sets_through_a_labelled_map(tmp_path: Path) -> None:
    from test_fused_cli import _write_map

    yml, labels = _write_map(tmp_path / "map")
    source = MapSource(yml, labels, {77: "room", 115: "corridor", 179: "doorway"})
    occ, lab = read_map_source(source)
    assert occ.shape == lab.shape == (80, 160)
    res = simulate_sets(SimulateRequest(output=tmp_path / "out", map=source, n_runs=1, scale=0.2))
    (scans,) = res.sets.values()
    assert set(scans.class_names) <= {"room", "corridor", "doorway"} and len(scans) > 0
    assert [p.name for p in res.files] == ["map.npz"] and res.plots == ()
    assert res.n_class_dropped == {}
    with pytest.raises(InputError, match="not in"):
        read_map_source(MapSource(yml, labels, {77: "room"}))
    with pytest.raises(InputError, match="needs --values") as info:
        read_map_source(MapSource(yml, labels))
    assert info.value.option == "--values"
