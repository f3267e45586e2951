"""Domain randomisation (placelab.sim.Realism): switches, each part's effect, determinism."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from placelab.sim import REALISM_PARTS, LaserConfig, Realism, SimError, simulate_building
from placelab.sim.realism import sensor_model

EXACT = LaserConfig(noise_std=0.0, noise_rel=0.0, p_invalid=0.0)


def test_switches() -> None:
    assert Realism.all().enabled == REALISM_PARTS
    assert Realism().enabled == tuple(
        p for p in REALISM_PARTS if p not in ("keyframes", "open_halls", "corridor_corners")
    )
    assert Realism.none().enabled == ()
    assert Realism.all().without("people", "clutter").enabled == tuple(
        p for p in REALISM_PARTS if p not in ("people", "clutter")
    )
    assert Realism().only("quantise").enabled == ("quantise",)
    assert Realism(p_mixed=0.7).only("mixed_pixels").p_mixed == 0.7
    with pytest.raises(SimError, match="unknown part"):
        Realism().without("sparkles")
    with pytest.raises(SimError, match="expected a probability"):
        Realism(p_mixed=1.5)
    with pytest.raises(SimError, match="quanta"):
        Realism(quanta=(0.01, 0.05), quanta_p=(1.0,))
    with pytest.raises(SimError, match="True or False"):
        Realism(people=1)  # type: ignore[arg-type]


def test_default_is_deterministic_and_recorded() -> None:
    a = simulate_building("compact", seed=2, n_runs=1, scale=0.3)
    b = simulate_building("compact", seed=2, n_runs=1, scale=0.3)
    assert np.array_equal(a.ranges, b.ranges, equal_nan=True) and np.array_equal(a.poses, b.poses)
    assert a.meta["realism"] == Realism().to_dict()
    fin = a.ranges < a.range_max
    np.testing.assert_allclose(a.ranges[fin] * 100, np.round(a.ranges[fin] * 100), atol=1e-6)
    # neighbouring readings are often equal, as in real centimetre logs (15-30 % there)
    assert np.mean(np.diff(a.ranges, axis=1) == 0) > 0.08


def test_clutter_and_people_only_shorten_beams_and_never_move_the_robot() -> None:
    clean = simulate_building("compact", seed=1, n_runs=1, laser=EXACT, realism=Realism.none())
    for part in ("clutter", "people"):
        s = simulate_building(
            "compact", seed=1, n_runs=1, laser=EXACT, realism=Realism().only(part)
        )
        assert np.array_equal(s.poses, clean.poses)
        shorter = s.ranges < clean.ranges - 1e-9
        assert shorter.mean() > 0.001, part
        assert not (s.ranges > clean.ranges + 1e-9).any(), part


def test_motion_turns_on_the_spot_and_pauses() -> None:
    clean = simulate_building("long", seed=4, n_runs=1, realism=Realism.none())
    s = simulate_building("long", seed=4, n_runs=1, realism=Realism().only("motion"))
    assert len(s) > len(clean)
    p = s.poses
    step = np.hypot(*np.diff(p[:, :2], axis=0).T)
    dth = np.abs(np.angle(np.exp(1j * np.diff(p[:, 2]))))
    on_spot = (step < 0.02) & (dth > 0.1)
    assert on_spot.sum() > 20  # turning in place
    assert (np.diff(s.timestamps) > 0).all()
    assert dth.max() < math.radians(60)  # turns are driven, not jumps (as the planner)


def test_corridor_turns_face_the_corridor_walls_and_default_to_none() -> None:
    base = Realism().only("motion")
    plain = simulate_building("long", seed=4, n_runs=1, realism=base)
    same = simulate_building(
        "long", seed=4, n_runs=1, realism=replace(base, corridor_turns_per_m=0.0)
    )
    assert np.array_equal(plain.poses, same.poses)  # 0 (the default) draws nothing
    more = simulate_building(
        "long", seed=4, n_runs=1, realism=replace(base, corridor_turns_per_m=0.2)
    )

    def corridor_turning(s):  # type: ignore[no-untyped-def]
        p = s.poses
        step = np.hypot(*np.diff(p[:, :2], axis=0).T)
        dth = np.abs(np.angle(np.exp(1j * np.diff(p[:, 2]))))
        lab = np.asarray(s.label_names)[1:]
        return int(((step < 0.02) & (dth > 0.1) & (lab == "corridor")).sum())

    # the added scans turn on the spot in corridors: a corridor drive of ~100 m gains ~20 turns
    assert corridor_turning(more) > corridor_turning(plain) + 50
    assert len(more) > len(plain)
    with pytest.raises(SimError, match="corridor_turns_per_m"):
        Realism(corridor_turns_per_m=-1.0)


def test_sensor_model_parts() -> None:
    rng = np.random.default_rng(0)
    las = LaserConfig.from_fov(180, 180, max_range=81.91, noise_std=0.0, noise_rel=0.0,
                               p_invalid=0.0)  # fmt: skip
    exact = np.full((400, 180), 2.0)
    exact[:, 90:] = 6.0  # one depth edge between beams 89 and 90
    mixed = sensor_model(exact, las, Realism(p_mixed=1.0).only("mixed_pixels"), rng)
    assert ((mixed[:, 90] > 2.0) & (mixed[:, 90] < 6.0)).all()
    assert (mixed[:, :90] == 2.0).all()
    drop = sensor_model(exact, las, Realism(p_grazing=0.0).only("dropouts"), rng)
    m = drop >= las.max_range
    assert 0.005 < m.mean() < 0.05
    # no-return readings come in patches of neighbouring beams, as in the real logs
    starts = (np.diff(m.astype(np.int8), axis=1) == 1).sum()
    assert m.sum() / max(starts, 1) > 2.0
    noisy = sensor_model(exact, las, Realism().only("noise"), rng)
    res = (noisy - exact)[np.abs(noisy - exact) < 0.2]  # without the spurious returns
    assert 0.004 < res.std() < 0.03
    q = sensor_model(exact + 0.0037, las, Realism(quanta=(0.05,), quanta_p=(1.0,)).only("quantise"),
                     rng)  # fmt: skip
    np.testing.assert_allclose(q, np.round((exact + 0.0037) / 0.05) * 0.05)


def test_keyframes_keep_a_scan_per_distance_or_turn() -> None:
    every = simulate_building("long", seed=4, n_runs=1, realism=Realism.none())
    # seed 4's run draws keyframes (not "every scan"): far fewer scans, spaced 0.3-1 m
    kf = Realism(keyframe_p_all=0.0).only("keyframes")
    s = simulate_building("long", seed=4, n_runs=1, realism=kf)
    assert len(s) < 0.6 * len(every)
    step = np.hypot(*np.diff(s.poses[:, :2], axis=0).T)
    dth = np.abs(np.angle(np.exp(1j * np.diff(s.poses[:, 2]))))
    assert np.median(step) > 0.25
    assert ((step >= 0.28) | (dth >= math.radians(24))).mean() > 0.95
    # the kept scans are scans of the full run (same poses, same order)
    idx = [int(np.flatnonzero((every.poses == p).all(axis=1))[0]) for p in s.poses[:50]]
    assert idx == sorted(idx)


def test_corridor_corners_turn_the_main_corridor_at_its_free_ends() -> None:
    """``corridor_corners``: each further corridor starts flush with a free end of the main
    corridor and runs away from it at a right angle; the layout's own corridors and every
    other draw of the plan before it stay as they are; off by default."""
    from placelab.sim import generate_building
    from placelab.sim.buildings import CORNER_LENGTH

    assert not Realism().corridor_corners and Realism.all().corridor_corners
    added = 0
    for style in ("fr52", "fr79", "fr101"):
        for seed in range(4):
            plain = generate_building(style, seed=seed)
            turned = generate_building(style, seed=seed, corners=True)
            assert turned.free_space.is_valid
            old = [r.polygon for r in plain.regions if r.name.startswith("corridor")]
            new = [r.polygon for r in turned.regions if r.name.startswith("corridor")]
            assert len(old) == 2 and len(new) >= 2
            for a, b in zip(old, new[: len(old)], strict=True):  # the layout's corridors
                assert a.equals(b) or a.symmetric_difference(b).area < 1e-6
            main = new[0]
            for corner in new[len(old) :]:
                added += 1
                assert corner.intersection(main).area < 0.1  # they meet along an edge
                assert corner.distance(main) < 1e-6
                x0, y0, x1, y1 = corner.bounds
                length = max(x1 - x0, y1 - y0)
                assert CORNER_LENGTH[0] - 0.01 <= length <= CORNER_LENGTH[1] + 0.01
                # flush with an end of the main corridor (which lies along x)
                mx0, _, mx1, _ = main.bounds
                assert min(abs(x0 - mx0), abs(x1 - mx1)) < 1e-6
            if style == "fr101":  # the hall stays on its side: no corner runs into it
                hall = next(r.polygon for r in turned.regions if r.name == "hall")
                assert all(hall.distance(c) > 0.1 for c in new[len(old) :])
    assert added >= 12  # at least one corner per plan on average


def test_open_halls_clear_the_hall_and_open_its_view() -> None:
    """``open_halls``: the hall keeps its pillars only (no furniture, no open-space clutter),
    so a robot in it sees farther ahead; off by default."""
    import math

    from shapely.geometry import Point

    from placelab.sim import generate_building

    assert not Realism().open_halls and Realism.all().open_halls

    def inside(world, inner) -> tuple[int, list[float]]:  # type: ignore[no-untyped-def]
        """Wall segments wholly inside the hall, and the radii of circles centred in it."""
        segs = sum(
            inner.contains(Point(x0, y0)) and inner.contains(Point(x1, y1))
            for x0, y0, x1, y1 in world.segments
        )
        return int(segs), [r for x, y, r in world.circles if inner.contains(Point(x, y))]

    for seed in (0, 1):
        furnished = generate_building("hall", seed=seed)
        opened = generate_building("hall", seed=seed, open_halls=True)
        inner = next(r for r in opened.regions if r.name == "hall").polygon.buffer(-0.05)
        segs, radii = inside(opened, inner)
        assert segs == 0  # no shelf, cabinet or machine
        assert all(0.15 <= r <= 0.3 for r in radii)  # pillars, no table legs or chairs
        segs_f, radii_f = inside(furnished, inner)
        assert segs_f + sum(r < 0.15 for r in radii_f) > 0  # the default hall is furnished

    def view(realism: Realism) -> float:
        s = simulate_building("hall", seed=0, n_runs=1, laser="intel", realism=realism)
        r = np.where(np.asarray(s.ranges) < s.range_max, np.asarray(s.ranges), np.inf)
        hall = np.asarray(s.label_names) == "hall"
        return float(np.percentile(r[hall].min(axis=1), 90))

    clear, furnished_view = view(Realism(open_halls=True)), view(Realism())
    assert math.isfinite(clear) and clear > furnished_view + 1.0
