"""Ray casting agrees with analytic distances and with the brute-force caster."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.sim.errors import SimError
from placelab.sim.raycast import build_index, cast_grid, cast_naive, cast_world

ANGLES = np.linspace(-math.pi, math.pi, 360, endpoint=False)
BOX = np.array([[0, 0, 10, 0], [10, 0, 10, 6], [10, 6, 0, 6], [0, 6, 0, 0]], dtype=float)


def _box_distance(x: float, y: float, a: np.ndarray, w: float = 10.0, h: float = 6.0) -> np.ndarray:
    dx, dy = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore", over="ignore"):
        tx = np.where(dx > 0, (w - x) / dx, np.where(dx < 0, -x / dx, np.inf))
        ty = np.where(dy > 0, (h - y) / dy, np.where(dy < 0, -y / dy, np.inf))
    return np.minimum(tx, ty)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.05, 9.95), y=st.floats(0.05, 5.95), th=st.floats(-math.pi, math.pi))
def test_box_ranges_are_analytic(x: float, y: float, th: float) -> None:
    idx = build_index(BOX, cell=0.7)
    r = cast_world(idx, [[x, y, th]], ANGLES, max_range=100.0)[0]
    np.testing.assert_allclose(r, _box_distance(x, y, th + ANGLES), rtol=0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(cx=st.floats(-5, 5), cy=st.floats(-5, 5), rad=st.floats(0.1, 3.0), th=st.floats(-3.0, 3.0))
def test_circle_inside_reads_zero_outside_reads_gap(
    cx: float, cy: float, rad: float, th: float
) -> None:
    idx = build_index(np.zeros((0, 4)), [[cx, cy, rad]], cell=0.5)
    r = cast_world(idx, [[cx, cy, th]], ANGLES, max_range=100.0)[0]
    # from inside the circle the ray starts in the obstacle: range 0 (solid disc)
    assert np.all(r == 0.0)
    # from outside, the distance to the near side along the line of centres is d - r
    d = rad + 2.0
    r2 = cast_world(idx, [[cx - d, cy, 0.0]], np.array([0.0]), max_range=100.0)[0, 0]
    assert r2 == pytest.approx(d - rad, abs=1e-9)


def test_circle_tangent_and_miss() -> None:
    idx = build_index(np.zeros((0, 4)), [[5.0, 0.0, 1.0]], cell=0.5)
    # beam at angle a from (0,0) hits at distance 5 cos a - sqrt(1 - 25 sin^2 a)
    a = np.linspace(-0.19, 0.19, 21)
    r = cast_world(idx, [[0.0, 0.0, 0.0]], a, max_range=100.0)[0]
    expect = 5 * np.cos(a) - np.sqrt(1 - 25 * np.sin(a) ** 2)
    np.testing.assert_allclose(r, expect, atol=1e-9)
    miss = cast_world(idx, [[0.0, 0.0, 0.0]], np.array([0.25, math.pi]), max_range=100.0)[0]
    assert np.all(np.isinf(miss))


def test_max_range_gives_inf() -> None:
    idx = build_index(BOX, cell=0.5)
    r = cast_world(idx, [[1.0, 3.0, 0.0]], np.array([0.0, math.pi]), max_range=5.0)[0]
    assert math.isinf(r[0]) and r[1] == pytest.approx(1.0)


def test_fast_caster_matches_brute_force_in_clutter() -> None:
    rng = np.random.default_rng(3)
    segs = np.concatenate([BOX, rng.uniform(0.5, 9.5, size=(60, 4))])
    circ = np.column_stack(
        [rng.uniform(1, 9, 30), rng.uniform(1, 5, 30), rng.uniform(0.02, 0.3, 30)]
    )
    poses = np.column_stack(
        [rng.uniform(0.2, 9.8, 50), rng.uniform(0.2, 5.8, 50), rng.uniform(-3, 3, 50)]
    )
    for cell in (0.13, 0.5, 2.0):
        fast = cast_world(build_index(segs, circ, cell=cell), poses, ANGLES, max_range=50.0)
        slow = cast_naive(segs, circ, poses, ANGLES, max_range=50.0)
        np.testing.assert_allclose(fast, slow, atol=1e-9)


def test_dynamic_circles_are_hit() -> None:
    idx = build_index(BOX, cell=0.5)
    dyn = np.array([[[3.0, 3.0, 0.5]]])
    r = cast_world(idx, [[1.0, 3.0, 0.0]], np.array([0.0]), max_range=50.0, dynamic=dyn)
    assert r[0, 0] == pytest.approx(1.5)


def test_grid_box_within_one_cell() -> None:
    res = 0.05
    occ = np.zeros((120, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True  # inner free box 0.05..9.95 x 0.05..5.95
    rng = np.random.default_rng(0)
    poses = np.column_stack(
        [rng.uniform(0.2, 9.8, 30), rng.uniform(0.2, 5.8, 30), rng.uniform(-3, 3, 30)]
    )
    g = cast_grid(occ, res, (0.0, 0.0), poses, ANGLES, max_range=50.0)
    for p, row in zip(poses, g, strict=True):
        exact = _box_distance(p[0] - res, p[1] - res, p[2] + ANGLES, 9.9, 5.9)
        np.testing.assert_allclose(row, exact, atol=1e-9)


def test_grid_pose_in_obstacle_reads_zero_and_leaving_reads_inf() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[5, 5] = True
    g = cast_grid(
        occ, 1.0, (0.0, 0.0), [[5.5, 5.5, 0.0], [0.5, 0.5, 0.0]], np.array([0.0]), max_range=50.0
    )
    assert g[0, 0] == 0.0 and math.isinf(g[1, 0])


def test_bad_inputs() -> None:
    with pytest.raises(SimError, match="no walls"):
        build_index(np.zeros((0, 4)))
    idx = build_index(BOX)
    with pytest.raises(SimError, match=r"shape \(M, 3\)"):
        cast_world(idx, [[1.0, 2.0]], ANGLES, max_range=10.0)
    with pytest.raises(SimError, match="non-finite pose"):
        cast_world(idx, [[np.nan, 2.0, 0.0]], ANGLES, max_range=10.0)


def test_empty_world_casts_only_dynamic_circles() -> None:
    idx = build_index(np.zeros((0, 4)), None, allow_empty=True)
    dyn = np.array([[[3.0, 0.0, 1.0], [0.0, 0.0, 0.0]]])
    r = cast_world(idx, [[0.0, 0.0, 0.0]], np.array([0.0, math.pi]), max_range=50.0, dynamic=dyn)
    assert r[0, 0] == pytest.approx(2.0) and math.isinf(r[0, 1])
