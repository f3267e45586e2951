"""Procedural buildings, trajectories and simulated scan sets."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from placelab.sim import (
    LASER_PRESETS,
    LaserConfig,
    Realism,
    SimError,
    drive,
    generate_building,
    simulate_building,
    simulate_suite,
)
from placelab.sim.buildings import DOORWAY_DEPTH, FITTED_CORRIDOR_WIDTH, WIDE_CORRIDOR_WIDTH


@pytest.fixture(scope="module")
def suite():
    return simulate_suite("fr-synthetic", seed=0)


@pytest.fixture(scope="module")
def clean_suite():
    return simulate_suite("fr-synthetic", seed=0, realism=Realism.none())


@pytest.fixture(scope="module")
def compact():
    return generate_building("compact", seed=5)


def test_suite_contract(suite) -> None:
    assert list(suite) == ["synth-fr52", "synth-fr79", "synth-fr101"]
    for name, s in suite.items():
        assert s.run_names == (f"{name}/run-0", f"{name}/run-1")
        assert s.is_labeled and s.poses is not None
        assert np.isfinite(s.timestamps).all()
        assert s.meta["building"] == name and s.meta["style"] in ("compact", "long", "hall")
        assert isinstance(s.meta["seed"], int)
        walls = np.asarray(s.meta["walls"])
        assert walls.ndim == 2 and walls.shape[1] == 4 and len(walls) > 50
        assert set(s.class_names) >= {"corridor", "room", "doorway"}
        for _run, counts in s.class_counts().items():
            n = sum(counts.values())
            # keyframed runs (realism "keyframes") are shorter; deep door jambs (realism "doors")
            # lengthen the routes a little
            assert 300 <= n <= 4500
            # rooms dominate, doorways a few percent (seed Table I)
            assert counts["room"] / n > 0.3
            assert 0.02 < counts["doorway"] / n < 0.15
    assert "hall" in suite["synth-fr101"].class_names
    assert "hall" not in suite["synth-fr52"].class_names
    assert list(suite["synth-fr101"].class_names) == ["corridor", "room", "doorway", "hall"]


def test_scan_spacing_speed_and_heading(clean_suite) -> None:
    # the planner's own motion (the realism part "motion" adds turns and pauses on top)
    for s in clean_suite.values():
        for _, run in s.iter_runs():
            p, t = run.poses, run.timestamps
            step = np.hypot(*np.diff(p[:, :2], axis=0).T)
            speed = step / np.diff(t)
            # chords: shorter than the travelled arc only where the robot turns on the spot
            assert np.quantile(step, 0.05) > 0.09 and step.max() < 0.25
            assert np.quantile(speed, 0.05) > 0.29 and speed.max() < 0.81
            assert np.all(np.abs(p[:, 2]) <= math.pi + 1e-9)
            # smooth heading: no jumps above ~60 degrees between consecutive scans
            dth = np.angle(np.exp(1j * np.diff(p[:, 2])))
            assert np.abs(dth).max() < math.radians(60)


def test_same_seed_same_arrays_other_seed_differs() -> None:
    a = simulate_building("compact", seed=3, n_runs=1)
    b = simulate_building("compact", seed=3, n_runs=1)
    c = simulate_building("compact", seed=4, n_runs=1)
    assert a.ranges.tobytes() == b.ranges.tobytes()  # same bytes, not just close
    assert np.array_equal(a.poses, b.poses)
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.timestamps, b.timestamps)
    assert a.meta == b.meta
    assert len(a) != len(c) or not np.array_equal(a.poses, c.poses)


def test_runs_are_distinct(suite) -> None:
    s = suite["synth-fr79"]
    r0, r1 = (s.by_run(r).poses for r in s.run_names)
    assert not np.allclose(r0[0, :2], r1[0, :2])  # different start
    assert len(r0) != len(r1) or not np.allclose(r0, r1)


def test_every_pose_in_free_space_with_clearance(suite) -> None:
    for style in ("compact", "long", "hall", "cold"):
        w = generate_building(style, seed=11)
        p, _ = drive(w, seed=[11, 0])
        assert w.is_free(p[:, :2]).all()
        # exact distance to every wall and furniture segment and circle
        walls = shapely.MultiLineString([[(a, b), (c, d)] for a, b, c, d in w.segments])
        dist = shapely.distance(shapely.points(p[:, :2]), walls)
        if len(w.circles):
            dc = (
                np.hypot(
                    p[:, None, 0] - w.circles[None, :, 0], p[:, None, 1] - w.circles[None, :, 1]
                )
                - w.circles[None, :, 2]
            )
            dist = np.minimum(dist, dc.min(axis=1))
        assert dist.min() > 0.15, style


def test_labels_agree_with_geometry(compact) -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(compact.free_space.bounds[:2], compact.free_space.bounds[2:], (4000, 2))
    codes = compact.label_codes(pts)
    names = np.array([*compact.class_names, ""])[codes]
    doors = [r.polygon for r in compact.regions if r.label == "doorway"]
    rooms = [r.polygon for r in compact.regions if r.name.startswith("room-")]
    corridors = [r.polygon for r in compact.regions if r.label == "corridor"]
    in_door = np.any([shapely.contains_xy(d, pts[:, 0], pts[:, 1]) for d in doors], axis=0)
    in_room = np.any([shapely.contains_xy(r, pts[:, 0], pts[:, 1]) for r in rooms], axis=0)
    in_corr = np.any([shapely.contains_xy(c, pts[:, 0], pts[:, 1]) for c in corridors], axis=0)
    assert (names[in_door] == "doorway").all()
    assert (names[in_room & ~in_door] == "room").all()
    assert (names[in_corr & ~in_door] == "corridor").all()
    assert in_door.any() and in_room.any() and in_corr.any()
    # a doorway reaches DOORWAY_DEPTH either side of the wall: its short side is the opening
    for d in doors:
        rect = d.minimum_rotated_rectangle
        edges = np.hypot(*np.diff(np.asarray(rect.exterior.coords), axis=0).T)[:2]
        assert 0.79 <= edges.min() <= 1.21 or edges.max() == pytest.approx(
            2 * DOORWAY_DEPTH + 0.15, abs=1e-6
        )


def test_hall_label_inside_the_hall() -> None:
    w = generate_building("hall", seed=2)
    hall = next(r.polygon for r in w.regions if r.label == "hall")
    rng = np.random.default_rng(1)
    x0, y0, x1, y1 = hall.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (2000, 2))
    inside = shapely.contains_xy(hall, pts[:, 0], pts[:, 1])
    names = np.array([*w.class_names, ""])[w.label_codes(pts)]
    assert inside.sum() > 500 and (names[inside] == "hall").all()
    assert hall.area > 80.0
    # the corridor side is an open front: no doorway on the way in
    assert not (names == "doorway").any()


def _main_corridor_width(w) -> float:
    spine = next(r.polygon for r in w.regions if r.name == "corridor-0")
    rect = spine.minimum_rotated_rectangle.exterior.coords
    sides = [math.dist(rect[i], rect[i + 1]) for i in range(2)]
    return min(sides)


def test_hall_style_main_corridor_as_wide_as_fr101s() -> None:
    # FR101's labelled corridors open into areas 5-9 m wide; the other styles keep the
    # Intel / FR52 widths, and the clean simulator (geometry off) the style's own range
    hall = [_main_corridor_width(generate_building("hall", seed=s)) for s in range(12)]
    lo, hi = WIDE_CORRIDOR_WIDTH
    assert all(lo - 1e-9 <= w <= hi + 1e-9 for w in hall)
    assert sum(w > 4.0 for w in hall) >= 4  # wider than the style's own range ever was
    for style in ("compact", "long"):
        for s in range(6):
            w = _main_corridor_width(generate_building(style, seed=s))
            assert FITTED_CORRIDOR_WIDTH[0] - 1e-9 <= w <= FITTED_CORRIDOR_WIDTH[1] + 1e-9
    clean = [
        _main_corridor_width(generate_building("hall", seed=s, geometry=False)) for s in range(6)
    ]
    assert all(2.6 - 1e-9 <= w <= 4.0 + 1e-9 for w in clean)


def test_scan_labels_match_pose_regions(suite) -> None:
    s = suite["synth-fr101"]
    w = generate_building("hall", seed=101, name="synth-fr101")
    names = np.array([*w.class_names, ""])[w.label_codes(s.poses[:, :2])]
    assert (names == s.label_names).all()


def test_cold_style_has_nine_classes() -> None:
    s = simulate_building("cold", seed=2, n_runs=1)
    assert (
        len(s.class_names) == 9 and "corridor" in s.class_names and "doorway" not in s.class_names
    )
    assert {"kitchen", "bathroom", "printer_area", "robotics_lab"} <= set(s.class_names)


def test_laser_presets_and_noise() -> None:
    ff = LASER_PRESETS["freiburg-front"]
    assert ff.n_beams == 360 and ff.max_range == pytest.approx(81.91)
    assert math.degrees(ff.angle_min) == pytest.approx(-90) and math.degrees(
        ff.angle_increment
    ) == pytest.approx(0.5)
    intel = LASER_PRESETS["intel"]
    assert intel.n_beams == 180 and math.degrees(intel.angle_increment) == pytest.approx(1.0)
    assert LASER_PRESETS["default"].layout.is_cyclic
    half = LaserConfig.from_fov(180, 180)
    assert math.degrees(half.layout.angle_max) == pytest.approx(89.0)
    las = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0, max_range=10.0)
    clean = Realism.none()  # the laser's own noise model (realism "noise" replaces it)
    s = simulate_building("compact", seed=1, n_runs=1, laser=las, realism=clean)
    assert s.ranges.max() <= 10.0 and s.range_max == 10.0
    las2 = las.with_(p_invalid=0.1, invalid_value="nan", noise_std=0.02)
    s2 = simulate_building("compact", seed=1, n_runs=1, laser=las2, realism=clean)
    frac = np.isnan(s2.ranges).mean()
    assert 0.08 < frac < 0.12
    ok = ~np.isnan(s2.ranges) & (s.ranges < 9.0)
    resid = (s2.ranges - s.ranges)[ok]
    assert 0.015 < resid.std() < 0.025


def test_people_shorten_some_beams() -> None:
    base = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)
    clean = Realism.none()
    a = simulate_building("compact", seed=1, n_runs=1, laser=base, realism=clean)
    b = simulate_building("compact", seed=1, n_runs=1, laser=base.with_(n_people=3), realism=clean)
    assert np.array_equal(a.poses, b.poses)
    shorter = b.ranges < a.ranges - 1e-9
    assert shorter.any() and not (b.ranges > a.ranges + 1e-9).any()


def test_scale_grows_runs() -> None:
    small = simulate_building("compact", seed=2, n_runs=1, scale=1.0)
    big = simulate_building("compact", seed=2, n_runs=1, scale=3.0)
    assert len(big) > 2.2 * len(small)


def test_bad_requests() -> None:
    with pytest.raises(SimError, match="unknown building style 'castle'"):
        simulate_building("castle")
    with pytest.raises(SimError, match="unknown suite"):
        simulate_suite("nope")
    with pytest.raises(SimError, match="n_runs"):
        simulate_building("compact", n_runs=0)
    with pytest.raises(SimError, match="unknown preset"):
        simulate_building("compact", laser="hokuyo-9000")
    with pytest.raises(SimError, match="p_invalid"):
        LaserConfig(p_invalid=1.5)
    with pytest.raises(SimError, match="cover more than 360"):
        LaserConfig(n_beams=720, angle_increment=math.radians(1.0))


@pytest.mark.parametrize("style", ["compact", "long", "hall", "cold"])
def test_every_room_reachable(style: str) -> None:
    from placelab.sim.trajectory import _drivable, cost_grid

    w = generate_building(style, seed=3)  # seed 3 once needed a second cold layout
    cost = cost_grid(w.nav, 0.25)
    reach = _drivable(cost, w.places)
    assert all(reach[p.cells[:, 0], p.cells[:, 1]].any() for p in w.places)
    assert w.meta["n_rooms"] >= 8


def test_plans_add_buildings_of_each_style_and_keep_plan_one() -> None:
    from placelab.sim import SimError, simulate_scans, simulate_suite

    one = simulate_suite(scale=0.2, laser="intel")
    three = simulate_suite(scale=0.6, laser="intel", plans=3)
    assert list(three) == [
        "synth-fr52", "synth-fr52-2", "synth-fr52-3", "synth-fr79", "synth-fr79-2",
        "synth-fr79-3", "synth-fr101", "synth-fr101-2", "synth-fr101-3",
    ]  # fmt: skip
    # plan 1 is the suite's own building, driven scale / plans
    np.testing.assert_array_equal(three["synth-fr52"].ranges, one["synth-fr52"].ranges)
    # the other plans are other floor plans (other walls), not the same plan driven again
    assert three["synth-fr52-2"].info.walls != three["synth-fr52"].info.walls
    assert {s.info.building for s in three.values()} == set(three)
    with pytest.raises(SimError, match="plans"):
        simulate_suite(plans=0)
    with pytest.raises(SimError, match="suite"):
        simulate_scans(building="compact", plans=2)
