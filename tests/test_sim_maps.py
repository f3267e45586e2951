"""Simulated scans from occupancy maps with label images, including the real Freiburg maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.io import (
    InputError,
    label_map_from_polygons,
    read_label_map,
    read_label_polygons,
    read_occupancy_map,
)
from placelab.sim import (
    FURNISHED_SPECKS,
    MAP_TOURS,
    NEAR_PATH_M,
    LabelGrid,
    LaserConfig,
    NearPath,
    OccupancyGrid,
    Realism,
    SimError,
    map_is_furnished,
    map_specks,
    simulate_map,
    simulate_scans,
)

FR = {77: "room", 115: "corridor", 179: "doorway"}
IPA = "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"


def _sim(map_path, label_path, values, *, resolution=None, origin=None, unknown="error", **kw):
    """The caller's side: read the map and its labels with placelab.io, then simulate (one
    tour a run unless ``scale`` is given: these tests are about the map, not the run length)."""
    kw.setdefault("scale", 1.0)
    occ = read_occupancy_map(map_path, resolution=resolution, origin=origin)
    if Path(label_path).suffix in (".json", ".yaml"):
        regions = read_label_polygons(label_path)
        lab = label_map_from_polygons(regions, values, like=occ, source=str(label_path))
    else:
        lab = read_label_map(label_path, values, like=occ, unknown=unknown)
    return simulate_map(occ, lab, **kw)


def _toy_map(tmp_path: Path) -> tuple[Path, Path]:
    """A 12 x 6 m two-room map at 0.1 m/pixel: a corridor below, two rooms with doors."""
    h, w = 60, 120
    occ = np.full((h, w), 255, dtype=np.uint8)
    lab = np.zeros((h, w), dtype=np.uint8)
    occ[[0, -1], :] = 0
    occ[:, [0, -1]] = 0
    occ[40, :] = 0  # wall between corridor (bottom 2 m, image rows 41..58) and rooms
    occ[:40, 60] = 0  # wall between the two rooms
    lab[1:40, 1:60] = 77
    lab[1:40, 61:-1] = 77
    lab[41:-1, 1:-1] = 115
    for c in (25, 90):  # 1 m doors
        occ[40, c : c + 10] = 255
        lab[35:46, c : c + 10] = 179
    lab[occ == 0] = 0
    Image.fromarray(occ).save(tmp_path / "occ.png")
    Image.fromarray(lab).save(tmp_path / "lab.png")
    (tmp_path / "map.yaml").write_text(
        "image: occ.png\nresolution: 0.1\norigin: [2.0, -1.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return tmp_path / "map.yaml", tmp_path / "lab.png"


def test_toy_map_scans(tmp_path: Path) -> None:
    yaml_path, lab = _toy_map(tmp_path)
    las = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)
    s = _sim(yaml_path, lab, FR, seed=1, laser=las, realism=Realism.none())
    assert s.run_names == ("map/run-0", "map/run-1")
    assert set(s.class_names) == {"room", "corridor", "doorway"}
    x, y = s.poses[:, 0], s.poses[:, 1]
    assert (x > 2.0).all() and (x < 14.0).all() and (y > -1.0).all() and (y < 5.0).all()
    # beams straight up and down from a corridor pose measure the corridor's walls
    corr = s.label_names == "corridor"
    assert corr.any()
    # a corridor pose sees the corridor's floor wall below it within one cell
    i = np.flatnonzero(corr)[0]
    _px, py, th = s.poses[i]
    angles = s.layout.angles
    down = int(np.argmin(np.abs(np.angle(np.exp(1j * (angles + th + np.pi / 2))))))
    expect = (py - (-1.0 + 0.1)) / abs(np.sin(angles[down] + th))
    assert s.ranges[i, down] == pytest.approx(expect, abs=0.15)
    walls = np.asarray(s.meta["walls"])
    assert walls.shape[1] == 4 and len(walls) >= 4


def test_same_seed_same_map_scans(tmp_path: Path) -> None:
    yaml_path, lab = _toy_map(tmp_path)
    a = _sim(yaml_path, lab, FR, seed=4, n_runs=1)
    b = _sim(yaml_path, lab, FR, seed=4, n_runs=1)
    assert np.array_equal(a.ranges, b.ranges) and np.array_equal(a.labels, b.labels)


def test_a_map_is_driven_map_tours_by_default(tmp_path: Path) -> None:
    # one tour of a real map is a few thousand scans: a map's default run is MAP_TOURS tours,
    # a suite's and a building's stays one (simulate_scans chooses per source)
    yaml_path, lab = _toy_map(tmp_path)
    default = _sim(yaml_path, lab, FR, seed=2, n_runs=1, scale=None)
    one = _sim(yaml_path, lab, FR, seed=2, n_runs=1, scale=1.0)
    explicit = _sim(yaml_path, lab, FR, seed=2, n_runs=1, scale=MAP_TOURS)
    assert MAP_TOURS > 1
    assert default.meta["scale"] == MAP_TOURS and one.meta["scale"] == 1.0
    assert np.array_equal(default.ranges, explicit.ranges)
    assert len(default) > 2 * len(one)
    occ = read_occupancy_map(yaml_path)
    grid = read_label_map(lab, FR, like=occ)
    (via,) = simulate_scans(occupancy=occ, labels=grid, seed=2, n_runs=1).values()
    assert np.array_equal(via.ranges, default.ranges)
    (b,) = simulate_scans(building="compact", seed=2, n_runs=1, laser="intel").values()
    assert b.meta["scale"] == 1.0


def test_map_errors(tmp_path: Path) -> None:
    yaml_path, lab = _toy_map(tmp_path)
    with pytest.raises(InputError, match=r"lab\.png.*pixel values not in the value mapping"):
        _sim(yaml_path, lab, {77: "room"})
    Image.fromarray(np.zeros((10, 10), dtype=np.uint8)).save(tmp_path / "small.png")
    with pytest.raises(InputError, match=r"small\.png.*10 x 10 pixels, expected 120 x 60"):
        _sim(yaml_path, tmp_path / "small.png", FR)
    Image.fromarray(np.zeros((60, 120), dtype=np.uint8)).save(tmp_path / "nolabel.png")
    with pytest.raises(SimError, match="no labelled free area"):
        _sim(yaml_path, tmp_path / "nolabel.png", FR)


@pytest.mark.shared
@pytest.mark.parametrize("building", ["Fr52", "Fr101"])
def test_real_freiburg_maps_give_all_three_classes(datasets_raw: Path, building: str) -> None:
    base = datasets_raw / IPA
    s = _sim(
        base / f"original_maps/{building}_original.png",
        base / f"training_maps/training_{building}.png",
        FR,
        resolution=0.05,
        unknown="unlabeled",  # Fr101 has two stray pixel values
        laser="freiburg-front",
        seed=0,
    )
    assert s.is_labeled
    for run, counts in s.class_counts().items():
        assert set(counts) == {"room", "corridor", "doorway"}, run
        assert min(counts.values()) >= 10, (run, counts)
    assert s.layout.n_beams == 360 and s.range_max == pytest.approx(81.91)
    # scans were cast in a closed building: most beams hit something
    assert (s.ranges < s.range_max).mean() > 0.9


def test_map_with_labelled_polygons(tmp_path: Path) -> None:
    yaml_path, _ = _toy_map(tmp_path)
    # world frame: origin (2, -1); rooms above y = 3.0 (image row 40), corridor below
    (tmp_path / "poly.yaml").write_text(
        "regions:\n"
        "  - {label: R, polygon: [[2, 3.1], [14, 3.1], [14, 5], [2, 5]]}\n"
        "  - {label: C, polygon: [[2, -1], [14, -1], [14, 3.0], [2, 3.0]]}\n"
    )
    s = _sim(yaml_path, tmp_path / "poly.yaml", {"R": "room", "C": "corridor"}, seed=2)
    assert set(s.class_names) == {"room", "corridor"}
    up = s.poses[:, 1] > 3.1
    assert (s.label_names[up] == "room").all() and (
        s.label_names[s.poses[:, 1] < 3.0] == "corridor"
    ).all()


@pytest.mark.shared
@pytest.mark.slow
def test_real_cold_polygons(datasets_raw: Path) -> None:
    d = datasets_raw / "cold-graphspn-annotations/cold-groundtruth/Freiburg/groundtruth/seq1"
    codes = {"CR": "corridor", "2PO": "two_person_office", "BA": "bathroom", "DW": "doorway",
             "PT": "printer_area", "ST": "stairs"}  # fmt: skip
    # map.yaml names map.pgm, which the snapshot lacks: read map.png with the YAML's geometry
    s = _sim(d / "map.png", d / "labels.json", codes, resolution=0.02, origin=(-50, -50, 0))
    assert {"corridor", "doorway"} <= set(s.class_names) and len(s.class_names) >= 4


def test_io_labels_from_map_agrees_with_simulated_labels(tmp_path: Path) -> None:
    from placelab.io import labels_from_map, read_label_map, read_occupancy_map

    yaml_path, lab = _toy_map(tmp_path)
    s = _sim(yaml_path, lab, FR, seed=3, n_runs=1)
    lm = read_label_map(lab, FR, like=read_occupancy_map(yaml_path))
    assert (labels_from_map(s, lm).label_names == s.label_names).all()


def test_map_from_arrays_and_the_grids_must_agree(tmp_path: Path) -> None:
    yaml_path, lab = _toy_map(tmp_path)
    occ = read_occupancy_map(yaml_path)
    labels = read_label_map(lab, FR, like=occ)
    grid = OccupancyGrid(occ.occupied, occ.resolution, occ.origin, free=occ.free, source="toy")
    lgrid = LabelGrid(labels.codes, labels.class_names, labels.resolution, labels.origin)
    a = simulate_map(grid, lgrid, seed=5, n_runs=1)
    b = simulate_map(occ, labels, seed=5, n_runs=1, name="toy")
    assert a.meta["building"] == "toy" and np.array_equal(a.ranges, b.ranges)
    shifted = LabelGrid(labels.codes, labels.class_names, labels.resolution, (0.0, 0.0))
    with pytest.raises(SimError, match="not on the same grid"):
        simulate_map(grid, shifted)
    with pytest.raises(SimError, match="codes must lie in"):
        LabelGrid(np.full((2, 2), 5), ("room",), 0.1)


def test_realism_in_a_map_adds_clutter_and_quantises(tmp_path: Path) -> None:
    yaml_path, lab = _toy_map(tmp_path)
    las = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)
    clean = _sim(yaml_path, lab, FR, seed=1, n_runs=1, laser=las, realism=Realism.none())
    cl = _sim(yaml_path, lab, FR, seed=1, n_runs=1, laser=las, realism=Realism().only("clutter"))
    assert np.array_equal(clean.poses, cl.poses)  # clutter never moves the robot
    assert (cl.ranges < clean.ranges - 1e-9).any() and not (cl.ranges > clean.ranges + 1e-9).any()
    cm = Realism(quanta=(0.01,), quanta_p=(1.0,)).only("quantise")
    q = _sim(yaml_path, lab, FR, seed=1, n_runs=1, laser=las, realism=cm)
    fin = q.ranges < q.range_max
    np.testing.assert_allclose(q.ranges[fin] * 100, np.round(q.ranges[fin] * 100), atol=1e-6)
    assert np.abs(q.ranges - clean.ranges)[fin].max() <= 0.005 + 1e-9


def test_clutter_is_drawn_per_tour_so_a_long_run_keeps_it(tmp_path: Path) -> None:
    # clutter must clear every pose it is drawn for: one draw for a run of many tours kept
    # none in this small map (the tours pass everywhere); a draw per tour keeps some in every
    # stretch of the run
    yaml_path, lab = _toy_map(tmp_path)
    las = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)
    kw = {"seed": 1, "n_runs": 1, "laser": las, "scale": MAP_TOURS}
    clean = _sim(yaml_path, lab, FR, realism=Realism.none(), **kw)
    cl = _sim(yaml_path, lab, FR, realism=Realism().only("clutter"), **kw)
    assert np.array_equal(clean.poses, cl.poses)
    hit = (cl.ranges < clean.ranges - 1e-9).any(axis=1)
    for stretch in np.array_split(hit, int(MAP_TOURS)):
        assert stretch.any()
    assert not (cl.ranges > clean.ranges + 1e-9).any()


def _variant(yaml_path: Path, name: str, *, specks: int = 0, unknown_rows: int = 0) -> Path:
    """The toy map with ``specks`` one-cell obstacles in its left room (as a real laser map
    has chair legs and broken walls) and its top ``unknown_rows`` image rows unknown (205, as
    a SLAM map's unseen cells are); written beside it as ``<name>.yaml``."""
    img = np.array(Image.open(yaml_path.parent / "occ.png"))
    spots = [(r, c) for r in range(4, 31, 4) for c in range(4, 57, 4)]
    for r, c in spots[:specks]:
        img[r, c] = 0
    img[:unknown_rows] = 205
    Image.fromarray(img).save(yaml_path.parent / f"{name}.png")
    out = yaml_path.parent / f"{name}.yaml"
    out.write_text(yaml_path.read_text().replace("image: occ.png", f"image: {name}.png"))
    return out


def test_a_speckled_map_is_taken_as_furnished(tmp_path: Path) -> None:
    yaml_path, _lab = _toy_map(tmp_path)
    plan = read_occupancy_map(yaml_path)
    assert map_specks(plan) == 0.0 and not map_is_furnished(plan)
    free_m2 = plan.free.sum() * 0.01
    # 30 one-cell specks are above 40 per 100 m^2 of the toy map's free floor, 20 below
    slam = read_occupancy_map(_variant(yaml_path, "slam", specks=30, unknown_rows=3))
    assert map_specks(slam) == pytest.approx(30 / (slam.free.sum() * 0.01) * 100)
    assert map_specks(slam) >= FURNISHED_SPECKS and map_is_furnished(slam)
    few = read_occupancy_map(_variant(yaml_path, "few", specks=20))
    assert 20 / free_m2 * 100 < FURNISHED_SPECKS and not map_is_furnished(few)
    # a SLAM map cleaned by hand keeps its unknown cells but loses its specks: a bare plan
    cleaned = read_occupancy_map(_variant(yaml_path, "cleaned", unknown_rows=10))
    assert cleaned.unknown.any() and not map_is_furnished(cleaned)
    assert map_specks(OccupancyGrid(np.ones((3, 3), bool), 0.1)) == 0.0  # no free floor


def test_a_furnished_map_gets_no_clutter_on_top(tmp_path: Path) -> None:
    # a map built from laser scans holds the furniture already: clutter drawn into it would
    # furnish its rooms twice, so a furnished map (by default: one with unknown cells) gets none
    yaml_path, lab = _toy_map(tmp_path)
    slam = _variant(yaml_path, "slam", specks=30, unknown_rows=3)
    las = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)
    kw = {"seed": 1, "n_runs": 1, "laser": las, "realism": Realism().only("clutter")}
    clean = _sim(slam, lab, FR, seed=1, n_runs=1, laser=las, realism=Realism.none())
    auto = _sim(slam, lab, FR, **kw)
    assert auto.meta["furnished"] is True and auto.meta["realism"]["clutter"] is False
    assert auto.meta["map_specks"] == map_specks(read_occupancy_map(slam)) >= FURNISHED_SPECKS
    np.testing.assert_array_equal(auto.ranges, clean.ranges)
    bare = _sim(slam, lab, FR, furnished=False, **kw)
    assert bare.meta["furnished"] is False and bare.meta["realism"]["clutter"] is True
    assert (bare.ranges < clean.ranges - 1e-9).any()
    # a plan of free and occupied cells keeps its clutter unless told it is furnished
    plan = _sim(yaml_path, lab, FR, **kw)
    plan_clean = _sim(yaml_path, lab, FR, seed=1, n_runs=1, laser=las, realism=Realism.none())
    assert plan.meta["furnished"] is False and (plan.ranges < plan_clean.ranges - 1e-9).any()
    told = _sim(yaml_path, lab, FR, furnished=True, **kw)
    assert told.meta["realism"]["clutter"] is False
    with pytest.raises(SimError, match="furnished=True goes with a map"):
        simulate_scans(building="compact", furnished=True)


def test_runs_cover_the_main_free_area_when_a_place_starts_in_a_pocket() -> None:
    # maps built from logs have pockets: free cells joined to a large place through a neck
    # narrower than the robot may pass. The corridor's first drivable cell (lowest row,
    # then column) lies in such an alcove; runs confined to it (the FR101 log's own map gave
    # 78 scans a run, all corridor) must instead drive the corridor and enter the room.
    h, w = 60, 120  # 0.1 m cells: 6 x 12 m
    occ = np.zeros((h, w), bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[15, :] = True  # room (rows 1-14) below, corridor (rows 16-58) above
    occ[15, 60:70] = False  # a 1 m door
    occ[27, 1:13] = occ[16:28, 12] = True  # the alcove's walls, in the corridor's corner
    occ[20:23, 12] = False  # its neck: 0.3 m, free but below the 0.25 m clearance each side
    codes = np.full((h, w), -1)
    codes[1:15, 1:-1] = 0
    codes[16:-1, 1:-1] = 1
    codes[occ] = -1
    grid = OccupancyGrid(occ, 0.1)
    labels = LabelGrid(codes, ("room", "corridor"), 0.1)
    s = simulate_map(grid, labels, seed=0, n_runs=1, scale=1.0, realism=Realism.none())
    assert set(s.label_names) == {"room", "corridor"}
    corr = s.poses[s.label_names == "corridor"]
    in_alcove = (corr[:, 0] < 1.2) & (corr[:, 1] < 2.7)
    assert len(corr) > 20 and in_alcove.mean() < 0.2


def _two_rooms() -> tuple[OccupancyGrid, LabelGrid]:
    """A 16 x 8 m floor (0.1 m cells): a corridor along the bottom (y < 3 m), rooms A (x < 8
    m) and B (x > 8 m) above it, each with a 1 m door."""
    h, w = 80, 160
    occ = np.zeros((h, w), bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[30, :] = True
    occ[30:, 80] = True
    occ[30, 35:45] = occ[30, 115:125] = False
    codes = np.full((h, w), 0)
    codes[:30] = 1
    codes[occ] = -1
    return OccupancyGrid(occ, 0.1), LabelGrid(codes, ("room", "corridor"), 0.1)


def test_near_path_keeps_the_waypoints_near_a_real_robots_path() -> None:
    grid, labels = _two_rooms()
    # the real robot drove the corridor's west half and into room A, never east of x = 7.5 m
    xy = np.vstack([np.column_stack([np.linspace(0.5, 7.5, 30), np.full(30, 1.5)]),
                    np.column_stack([np.full(20, 4.0), np.linspace(1.5, 6.5, 20)])])  # fmt: skip
    near = NearPath(xy, source="test.log")
    assert near.radius == NEAR_PATH_M
    kw = {"seed": 0, "n_runs": 1, "scale": 2.0, "realism": Realism.none()}
    anywhere = simulate_map(grid, labels, **kw)
    assert anywhere.poses[:, 0].max() > 12.0  # the east half and room B are driven
    s = simulate_map(grid, labels, near=near, **kw)
    assert s.meta["near_path"] == "test.log" and s.meta["near_m"] == NEAR_PATH_M
    assert set(s.label_names) == {"room", "corridor"}
    # waypoints lie within 1 m of the path; the smoothed route between them stays close too
    assert s.poses[:, 0].max() < 8.5 + 0.5
    in_b = (s.poses[:, 0] > 8.1) & (s.poses[:, 1] > 3.1)
    assert not in_b.any() and len(s) > 100


def test_near_path_in_another_frame_and_bad_input_are_refused() -> None:
    grid, labels = _two_rooms()
    xy = np.column_stack([np.linspace(0.5, 7.5, 30), np.full(30, 1.5)])
    with pytest.raises(SimError, match=r"0 % of its 30 positions .* map's frame"):
        simulate_map(grid, labels, near=NearPath(xy + 100.0), n_runs=1, scale=1.0)
    with pytest.raises(SimError, match=r"expected positions of shape \(N, 2\)"):
        NearPath(np.zeros((3, 3)))
    with pytest.raises(SimError, match="not finite"):
        NearPath(np.array([[0.0, np.nan]]))
    with pytest.raises(SimError, match="radius must be > 0"):
        NearPath(xy, radius=0.0)
    with pytest.raises(SimError, match="near= goes with a map"):
        simulate_scans(building="compact", near=NearPath(xy))


def test_the_simulator_imports_no_file_reader() -> None:
    import os
    import subprocess
    import sys

    import placelab

    src = str(Path(placelab.__file__).resolve().parents[1])  # this checkout's src/
    env = {**os.environ, "PYTHONPATH": src}
    code = "import sys, placelab.sim; print(any(m.startswith('placelab.io') for m in sys.modules))"
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert res.stdout.strip() == "False"
