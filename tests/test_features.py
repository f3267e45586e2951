"""The 50 B & P features against the checks of shared/spec/features.md and hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _reference_features import reference_batch
from placelab.exceptions import PlacelabError
from placelab.features import (
    FEATURE_NAMES,
    GAP_THRESHOLDS,
    REL_GAP_THRESHOLDS,
    SUBSETS,
    FeatureConfig,
    FeatureError,
    FeatureExtractor,
    compute_features,
    compute_features_one,
    extract_features,
    subset_indices,
)
from placelab.scan import BeamLayout

EPS = 1e-4
CIRCLE_360 = BeamLayout.from_fov(360.0, 360)
IDX = {name: k for k, name in enumerate(FEATURE_NAMES)}
GAPS = slice(4, 24)  # x5..x24
REL_GAPS = slice(28, 38)  # x29..x38
P = slice(39, 50)


def feats(ranges, layout, range_min=0.0, range_max=30.0, config=None):
    return compute_features(
        np.asarray(ranges, float)[None, :], layout, range_min, range_max, config
    )[0]


def room(layout, wall_distance):
    """Ranges of a room around the sensor, ``wall_distance(theta)`` for each beam."""
    return wall_distance(layout.angles)


# ----------------------------------------------------------------------------- names, subsets


def test_names_are_fifty_unique_in_spec_order():
    assert len(FEATURE_NAMES) == 50
    assert len(set(FEATURE_NAMES)) == 50
    assert FEATURE_NAMES[:4] == ("B1_mean_diff", "B2_std_diff", "B5_mean_range", "B6_std_range")
    assert FEATURE_NAMES[4] == "B7_gaps_0.5m" and FEATURE_NAMES[23] == "B7_gaps_10.0m"
    assert FEATURE_NAMES[28] == "B15_rel_gaps_0.1" and FEATURE_NAMES[37] == "B15_rel_gaps_1.0"
    assert FEATURE_NAMES[38] == "B16_kurtosis_range"
    assert FEATURE_NAMES[39] == "P1_area" and FEATURE_NAMES[49] == "P15_circularity"
    assert all(n.startswith("B") for n in FEATURE_NAMES[:39])
    assert all(n.startswith("P") for n in FEATURE_NAMES[39:])


def test_thresholds_are_the_spec_decimals():
    assert tuple(0.5 * k for k in range(1, 21)) == GAP_THRESHOLDS
    assert REL_GAP_THRESHOLDS[2] == 0.3 and REL_GAP_THRESHOLDS[2] != 0.1 * 3
    assert REL_GAP_THRESHOLDS == (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def test_subsets():
    assert len(subset_indices("B")) == 39 and len(subset_indices("P")) == 11
    np.testing.assert_array_equal(subset_indices("BP"), np.arange(50))
    np.testing.assert_array_equal(subset_indices("P"), np.arange(39, 50))
    assert set(SUBSETS) == {"B", "P", "BP", "C", "BPC", "R"}  # C, BPC: cues; R: the profile
    idx = subset_indices("B")
    idx[0] = 99  # a fresh copy each call
    assert subset_indices("B")[0] == 0
    with pytest.raises(FeatureError, match="unknown feature subset 'Q'"):
        subset_indices("Q")


# ----------------------------------------------------------------------------- config


def test_config_round_trip_and_validation():
    cfg = FeatureConfig(invalid_policy="zero", range_cap=12)
    assert cfg.range_cap == 12.0 and isinstance(cfg.range_cap, float)
    assert FeatureConfig.from_dict(cfg.to_dict()) == cfg
    assert FeatureConfig.from_dict(FeatureConfig().to_dict()) == FeatureConfig()
    # the options added since (profile, relative_cap, train_caps) are written only when set,
    # so the configuration of an older model or feature file reads as it was written
    assert FeatureConfig().to_dict() == {
        "invalid_policy": "range_max", "range_cap": None, "cues": False
    }
    with_profile = FeatureConfig(cues=True, profile=True)
    assert with_profile.to_dict()["profile"] is True
    assert FeatureConfig.from_dict(with_profile.to_dict()) == with_profile
    assert FeatureConfig.from_dict({}) == FeatureConfig() == FeatureConfig.from_dict(None)
    with pytest.raises(FeatureError, match="invalid_policy: got 'drop'"):
        FeatureConfig(invalid_policy="drop")
    for bad in (0.0, -1.0, math.inf, math.nan, "x"):
        with pytest.raises(FeatureError, match="range_cap"):
            FeatureConfig(range_cap=bad)
    with pytest.raises(FeatureError, match="unknown keys"):
        FeatureConfig.from_dict({"invalid_policy": "range_max", "cap": 3})
    with pytest.raises(FeatureError, match="expected a mapping"):
        FeatureConfig.from_dict([1, 2])
    with pytest.raises(AttributeError):
        cfg.range_cap = 3.0  # frozen


# ----------------------------------------------------------------------------- spec checks


@pytest.mark.parametrize("radius", [0.7, 3.0, 25.0])
def test_circle(radius):
    x = feats(np.full(360, radius), CIRCLE_360, 0.02, 81.91)
    n = 360
    area_polygon = 0.5 * n * radius**2 * math.sin(2 * math.pi / n)
    perim_polygon = 2 * n * radius * math.sin(math.pi / n)
    assert x[0] == pytest.approx(0.0, abs=1e-12)  # x1
    assert x[2] == pytest.approx(radius, rel=1e-12)  # x3
    assert x[3] == pytest.approx(0.0, abs=1e-12)  # x4
    assert np.all(x[GAPS] == 0) and np.all(x[REL_GAPS] == 0)
    assert x[24] == pytest.approx(1.0, abs=1e-12)  # x25
    assert x[26] == pytest.approx(1.0, abs=1e-12)  # x27
    assert x[38] == 0.0  # kurtosis of equal readings
    # polygon versus circle: the 360-gon's own values, and the circle's within 1e-4
    assert x[39] == pytest.approx(area_polygon, rel=1e-10)
    assert x[39] == pytest.approx(math.pi * radius**2, rel=1e-4)
    assert x[40] == pytest.approx(perim_polygon, rel=1e-10)
    assert x[40] == pytest.approx(2 * math.pi * radius, rel=1e-4)
    assert x[42] == pytest.approx(radius, rel=1e-12)  # x43
    assert x[43] == pytest.approx(0.0, abs=1e-9 * radius)  # x44
    assert x[44] == pytest.approx(radius, rel=1e-4)  # x45
    assert x[45] == pytest.approx(radius, rel=1e-4)  # x46
    assert x[46] == pytest.approx(1.0, abs=1.5 * EPS / radius)  # x47 = Mi / (Ma + eps)
    assert x[47] == pytest.approx(1.0, abs=1e-12)  # x48
    assert x[48] == pytest.approx(0.0, abs=1e-9)  # x49
    assert x[49] == pytest.approx(1.0, abs=1e-4)  # x50


def test_square_room_circularity_is_pi_over_4():
    # beams every degree from -180: the corners (+-45, +-135 deg) are beams, so the polygon is
    # exactly the square of side 2 (collinear points in between)
    r = room(CIRCLE_360, lambda th: 1.0 / np.maximum(np.abs(np.cos(th)), np.abs(np.sin(th))))
    x = feats(r, CIRCLE_360)
    assert x[39] == pytest.approx(4.0, rel=1e-12)
    assert x[40] == pytest.approx(8.0, rel=1e-12)
    assert x[49] == pytest.approx(math.pi / 4, rel=1e-4)


def test_thin_corridor_is_neither_round_nor_fat():
    r = room(
        CIRCLE_360,
        lambda th: np.minimum(
            0.5 / np.abs(np.sin(th) + 1e-300), 10.0 / np.abs(np.cos(th) + 1e-300)
        ),
    )
    x = feats(r, CIRCLE_360)
    assert x[49] < 0.2  # circularity: square gives 0.785, circle 1
    assert x[46] < 0.1  # minor / major axis
    assert x[39] == pytest.approx(20.0, rel=1e-2)  # 20 m x 1 m (corners fall between beams)


def test_ellipse_first_harmonic_axes():
    layout = BeamLayout.from_fov(360.0, 3600)
    a, b = 2.0, 1.0
    r = room(layout, lambda th: a * b / np.sqrt((b * np.cos(th)) ** 2 + (a * np.sin(th)) ** 2))
    x = feats(r, layout)
    assert x[44] == pytest.approx(1.8284, abs=1e-4)
    assert x[45] == pytest.approx(1.0730, abs=1e-4)
    assert x[46] == pytest.approx(1.0730 / 1.8284, abs=1e-4)


def test_rotating_a_cyclic_scan_leaves_every_value_unchanged():
    rng = np.random.default_rng(3)
    r = rng.uniform(0.3, 12.0, 360)
    r[rng.random(360) < 0.05] = np.nan
    base = feats(r, CIRCLE_360)
    for shift in (1, 17, 180, 359):
        x = feats(np.roll(r, shift), CIRCLE_360)
        np.testing.assert_array_equal(x[GAPS], base[GAPS])
        np.testing.assert_array_equal(x[REL_GAPS], base[REL_GAPS])
        np.testing.assert_allclose(x, base, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("policy", ["range_max", "zero"])
def test_all_invalid_scan_gives_fifty_finite_values(policy):
    r = np.array([np.nan, np.inf, -np.inf, 0.0, 0.02, 30.0, 1e300, -5.0] * 45)
    x = feats(r, CIRCLE_360, 0.02, 30.0, FeatureConfig(invalid_policy=policy))
    assert x.shape == (50,) and np.all(np.isfinite(x))
    if policy == "range_max":  # a circle of radius range_max
        assert x[2] == 30.0 and x[3] == 0.0 and x[42] == pytest.approx(30.0)
        assert x[39] == pytest.approx(math.pi * 900, rel=1e-4)
    else:  # every end point at the sensor: no polygon
        assert x[2] == 0.0 and np.all(x[P] == 0.0)


def test_invalid_readings_become_range_max():
    layout = BeamLayout.from_fov(180.0, 8)
    raw = [np.nan, np.inf, -np.inf, 0.02, 10.0, 0.01, 7.0, 30.0]  # range 0.02 .. 10
    x = feats(raw, layout, 0.02, 10.0)
    cleaned = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 7.0, 10.0]
    np.testing.assert_allclose(x, feats(cleaned, layout, 0.02, 10.0), rtol=0, atol=0)
    assert x[2] == pytest.approx(np.mean(cleaned))


def test_range_cap():
    layout = BeamLayout.from_fov(180.0, 6)
    raw = [2.0, 15.0, np.nan, 4.0, 25.0, 9.0]
    cfg = FeatureConfig(range_cap=8.0)
    x = feats(raw, layout, 0.0, 30.0, cfg)
    np.testing.assert_array_equal(x, feats([2.0, 8.0, 8.0, 4.0, 8.0, 8.0], layout, 0.0, 30.0))
    assert x[2] == pytest.approx(38.0 / 6)
    # all invalid + cap: a circle of the cap's radius
    y = feats(np.full(360, np.nan), CIRCLE_360, 0.0, 81.91, cfg)
    assert y[2] == 8.0 and y[42] == pytest.approx(8.0) and y[49] == pytest.approx(1.0, abs=1e-4)
    # a cap above every reading changes nothing
    z = feats(raw, layout, 0.0, 30.0, FeatureConfig(range_cap=100.0))
    np.testing.assert_array_equal(z, feats(raw, layout, 0.0, 30.0))


# ----------------------------------------------------------------------------- hand-computed


def test_hand_computed_rhombus_all_fifty():
    """4 beams at 0, 90, 180, 270 deg, ranges 1, 2, 1, 2: the rhombus (+-1, 0), (0, +-2)."""
    layout = BeamLayout(0.0, math.pi / 2, 4)
    assert layout.is_cyclic
    x = feats([1.0, 2.0, 1.0, 2.0], layout)
    q = (1 + EPS) / (2 + EPS)
    expected = np.zeros(50)
    expected[0:4] = [1.0, 0.0, 1.5, 0.5]  # 4 cyclic pairs, all d = 1
    expected[4] = 4  # d = 1 > 0.5; not > 1.0 (strict)
    expected[24:26] = [q, 0.0]
    norm_small = (1 + EPS) / (2 + EPS)
    expected[26:28] = [(norm_small + 1) / 2, (1 - norm_small) / 2]
    expected[28:38] = [0, 0, 0, 0, 0, 4, 4, 4, 4, 4]  # q = 0.50002 < 0.6 .. 1.0
    expected[38] = 1.0  # two-point distribution: kurtosis 1
    s5 = math.sqrt(5)
    major, minor = 16 / math.pi**2, 8 / math.pi**2  # |c(+1)| = 12/pi^2, |c(-1)| = 4/pi^2
    expected[39:50] = [
        4.0,  # area: diagonals 2 and 4
        4 * s5,
        4 / (4 * s5 + EPS),
        1.5,  # centroid at the origin, distances 1, 2, 1, 2
        0.5,
        major,
        minor,
        minor / (major + EPS),
        0.75,
        0.25,
        4 * math.pi * 4 / (80 + EPS),
    ]
    np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-12)


def test_hand_computed_triangle_non_cyclic():
    """3 beams at -90, 0, 90 deg (270 deg fov: not cyclic), ranges 1, 2, 4."""
    layout = BeamLayout(-math.pi / 2, math.pi / 2, 3)
    assert not layout.is_cyclic
    x = feats([1.0, 2.0, 4.0], layout)
    q = [(1 + EPS) / (2 + EPS), (2 + EPS) / (4 + EPS)]
    norm = [(v + EPS) / (4 + EPS) for v in (1.0, 2.0, 4.0)]
    exp_b = np.zeros(39)
    exp_b[0:4] = [1.5, 0.5, 7 / 3, math.sqrt(42 / 27)]  # 2 pairs: d = 1, 2
    exp_b[4:7] = [2, 1, 1]  # d > 0.5, > 1.0, > 1.5; none > 2.0
    exp_b[24:26] = [(q[0] + q[1]) / 2, abs(q[0] - q[1]) / 2]
    exp_b[26:28] = [np.mean(norm), np.std(norm)]
    exp_b[33:38] = 2  # q ~ 0.5 < 0.6 .. 1.0
    exp_b[38] = 1.5  # sum e^4 / (N std^4) = (882/81/3) / (42/27)^2
    np.testing.assert_allclose(x[:39], exp_b, rtol=1e-12, atol=1e-12)
    # triangle (0,-1), (2,0), (0,4): area 5, sides sqrt5, sqrt20, 5, centroid (2/3, 1)
    perim = 3 * math.sqrt(5) + 5
    delta = [math.sqrt(40) / 3, 5 / 3, math.sqrt(85) / 3]
    assert x[39] == pytest.approx(5.0, rel=1e-12)
    assert x[40] == pytest.approx(perim, rel=1e-12)
    assert x[41] == pytest.approx(5 / (perim + EPS), rel=1e-12)
    assert x[42] == pytest.approx(np.mean(delta), rel=1e-12)
    assert x[43] == pytest.approx(np.std(delta), rel=1e-12)
    assert x[47] == pytest.approx(np.mean(delta) / max(delta), rel=1e-12)
    assert x[48] == pytest.approx(np.std(delta) / max(delta), rel=1e-12)
    assert x[49] == pytest.approx(4 * math.pi * 5 / (perim**2 + EPS), rel=1e-12)
    # the axes against direct numerical integration (the reference)
    ref = reference_batch([[1.0, 2.0, 4.0]], layout, 0.0, 30.0)[0]
    np.testing.assert_allclose(x[44:47], ref[44:47], rtol=1e-12)


def test_duplicate_vertices_are_dropped():
    """Zeroed readings put end points on the sensor; consecutive ones are one vertex."""
    layout = BeamLayout(0.0, math.pi / 2, 4)
    cfg = FeatureConfig(invalid_policy="zero")
    # (1,0), O, O, (0,-2) -> triangle (1,0), O, (0,-2): area 1, sides 1, 2, sqrt5
    x = feats([1.0, np.nan, np.nan, 2.0], layout, 0.0, 30.0, cfg)
    perim = 3 + math.sqrt(5)
    assert x[39] == pytest.approx(1.0, rel=1e-12)
    assert x[40] == pytest.approx(perim, rel=1e-12)
    c = (1 / 3, -2 / 3)
    delta = [math.hypot(1 - c[0], c[1]), math.hypot(*c), math.hypot(c[0], -2 - c[1])]
    assert x[42] == pytest.approx(np.mean(delta), rel=1e-12)  # 3 vertices, not 4
    assert x[43] == pytest.approx(np.std(delta), rel=1e-12)
    # a duplicate across the closure (last == first): O, (0,1), (-2,0), O -> one O
    y = feats([np.nan, 1.0, 2.0, np.nan], layout, 0.0, 30.0, cfg)
    assert y[39] == pytest.approx(1.0, rel=1e-12)
    assert y[40] == pytest.approx(perim, rel=1e-12)
    assert y[42] == pytest.approx(x[42], rel=1e-12)  # the same triangle, rotated
    # B features still see four beams
    assert x[2] == pytest.approx(0.75) and y[2] == pytest.approx(0.75)


@pytest.mark.parametrize(
    ("layout", "ranges", "policy"),
    [
        (BeamLayout.from_fov(180.0, 1), [3.0], "range_max"),
        (BeamLayout.from_fov(180.0, 2), [3.0, 5.0], "range_max"),
        (BeamLayout(0.0, math.pi / 2, 4), [1.0, np.nan, np.nan, np.nan], "zero"),
        (BeamLayout(0.0, math.pi / 2, 4), [np.nan] * 4, "zero"),
        # beams 1e-17 rad apart: the angles round to one, so do the end points
        (BeamLayout(1.0, 1e-17, 4), [2.0, 2.0, 2.0, 2.0], "range_max"),
    ],
)
def test_degenerate_polygons_give_zero_p_features(layout, ranges, policy):
    x = feats(ranges, layout, 0.0, 30.0, FeatureConfig(invalid_policy=policy))
    assert np.all(x[P] == 0.0)
    assert np.all(np.isfinite(x))


def test_single_beam_has_no_pairs():
    x = feats([3.0], BeamLayout.from_fov(180.0, 1))
    assert x[2] == 3.0
    assert np.all(x[:2] == 0) and np.all(x[24:26] == 0) and np.all(x[REL_GAPS] == 0)
    assert x[26] == 1.0 and x[38] == 0.0


def test_collinear_polygon_uses_vertex_mean_as_centroid():
    # three end points on the line x = 1 (zero area): centroid = mean of the vertices
    layout = BeamLayout(-math.pi / 4, math.pi / 4, 3)
    r = [math.sqrt(2), 1.0, math.sqrt(2)]
    x = feats(r, layout)
    assert x[39] == pytest.approx(0.0, abs=1e-12)
    assert x[40] == pytest.approx(4.0, rel=1e-12)  # 1 + 1 + 2 (closing edge)
    assert x[42] == pytest.approx(2 / 3, rel=1e-12)  # distances 1, 0, 1 from (1, 0)
    assert x[49] == pytest.approx(0.0, abs=1e-12)


# ----------------------------------------------------------------------------- pairs, thresholds


def test_cyclic_scan_uses_n_pairs_and_a_half_circle_n_minus_1():
    r = np.linspace(1.0, 5.0, 360)  # a 4 m jump between the last beam and the first
    cyc = feats(r, CIRCLE_360)
    half = feats(r, BeamLayout.from_fov(180.0, 360))
    step = 4.0 / 359
    assert cyc[4] == 1 and half[4] == 0  # only the closing pair (4 m) is a gap
    assert cyc[10] == 1 and cyc[11] == 0  # 4 m > 3.5, not > 4.0 (strict)
    assert half[0] == pytest.approx(step, rel=1e-9)  # 359 pairs of one step
    assert cyc[0] == pytest.approx((359 * step + 4.0) / 360, rel=1e-9)  # 360 pairs


def test_relative_gap_thresholds_are_the_decimals_k_over_10():
    # a pair whose q is exactly the double 0.3 = 3/10 (not below it), but below 0.1 * 3
    layout = BeamLayout.from_fov(90.0, 2)
    for b in np.linspace(1.0, 2.0, 1001):
        a = 0.3 * (b + EPS) - EPS
        if (a + EPS) / (b + EPS) == 0.3:
            break
    else:  # pragma: no cover - the search above finds one within a few steps
        pytest.fail("no pair with q == 0.3 found")
    q = (a + EPS) / (b + EPS)
    assert q == 3 / 10 and q < 0.1 * 3
    x = feats([a, b], layout)
    assert x[24] == q
    np.testing.assert_array_equal(x[REL_GAPS], [0, 0, 0, 1, 1, 1, 1, 1, 1, 1])


def test_gap_thresholds_are_strict():
    layout = BeamLayout.from_fov(90.0, 4)
    x = feats([1.0, 1.5, 2.5, 5.5], layout)  # d = 0.5, 1.0, 3.0
    assert x[4] == 2  # > 0.5: 1.0 and 3.0
    assert x[5] == 1  # > 1.0: 3.0
    assert x[8] == 1 and x[9] == 0  # > 2.5 yes, > 3.0 no
    q = (1.0 + EPS) / (1.0 + EPS)
    assert q == 1.0
    y = feats([2.0, 2.0], BeamLayout.from_fov(90.0, 2))
    assert y[37] == 0  # q = 1 is not < 1.0


# ----------------------------------------------------------------------------- kurtosis


def test_kurtosis_zero_when_all_readings_equal():
    # the mean of 0.1's is not exactly 0.1, so the computed std is ~1e-17, not 0
    r = np.full(361, 0.1)
    assert np.std(r) > 0
    x = feats(r, BeamLayout.from_fov(180.0, 361))
    assert x[38] == 0.0
    # spread within 1e-12 * max(1, max r): still "all equal"
    r2 = np.full(360, 7.3)
    r2[5] = 7.3 * (1 + 1e-13)
    assert feats(r2, CIRCLE_360)[38] == 0.0


def test_kurtosis_of_a_tiny_spread_is_not_zero():
    n = 360
    r = np.full(n, 1.0)
    r[7] = 1.0 + 1e-10  # spread 1e-10 > 1e-12
    p = 1 / n  # two-point distribution: kurtosis (1 - 3p + 3p^2) / (p (1 - p))
    expected = (1 - 3 * p + 3 * p * p) / (p * (1 - p))
    assert feats(r, CIRCLE_360)[38] == pytest.approx(expected, rel=1e-4)
    r3 = np.array([1.0, 2.0, 3.0, 4.0])  # uniform: sum e^4/N = 2.5625, std^4 = 1.5625
    assert feats(r3, BeamLayout.from_fov(90.0, 4))[38] == pytest.approx(2.5625 / 1.5625)


# ----------------------------------------------------------------------------- layouts vs reference


@pytest.mark.parametrize(
    "layout",
    [
        BeamLayout.from_fov(180.0, 180),  # 180 deg, 1 deg: -90 .. 89
        BeamLayout.from_degrees(-90.0, 1.0, 181),  # -90 .. 90
        BeamLayout.from_degrees(-90.0, 0.5, 361),
        CIRCLE_360,
        BeamLayout.from_fov(360.0, 720),
    ],
    ids=lambda lay: f"{lay.n_beams}x{math.degrees(lay.angle_increment):g}deg",
)
@pytest.mark.parametrize("config", [FeatureConfig(), FeatureConfig("zero", 6.0)], ids=str)
def test_random_scans_match_the_reference(layout, config):
    rng = np.random.default_rng(layout.n_beams)
    r = rng.uniform(0.0, 12.0, size=(6, layout.n_beams))
    r[rng.random(r.shape) < 0.1] = np.nan
    r[rng.random(r.shape) < 0.05] = 81.91
    r[0] = 4.0  # a round room (or a half of one)
    x = compute_features(r, layout, 0.02, 81.91, config)
    ref = reference_batch(
        r, layout, 0.02, 81.91, invalid_policy=config.invalid_policy, range_cap=config.range_cap
    )
    np.testing.assert_array_equal(x[:, GAPS], ref[:, GAPS])
    np.testing.assert_array_equal(x[:, REL_GAPS], ref[:, REL_GAPS])
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-9)


# ----------------------------------------------------------------------------- API paths


def test_single_scan_paths_equal_the_batch(small_scans):
    x = extract_features(small_scans)
    assert x.shape == (10, 50) and x.dtype == np.float64
    fx = FeatureExtractor(small_scans.layout, small_scans.range_min, small_scans.range_max)
    for i in (0, 1, 9):
        np.testing.assert_array_equal(fx(small_scans.ranges[i]), x[i])
        one = compute_features_one(
            small_scans.ranges[i], small_scans.layout, small_scans.range_min, 30.0
        )
        np.testing.assert_array_equal(one, x[i])
    np.testing.assert_array_equal(fx.batch(small_scans.ranges), x)
    np.testing.assert_array_equal(
        compute_features(small_scans.ranges.astype(np.float32), small_scans.layout, 0.02, 30.0),
        compute_features(
            small_scans.ranges.astype(np.float32).astype(float), small_scans.layout, 0.02, 30.0
        ),
    )


def test_parallel_batch_equals_serial():
    rng = np.random.default_rng(5)
    r = rng.uniform(0.1, 20.0, size=(4096, 181))
    layout = BeamLayout.from_degrees(-90.0, 1.0, 181)
    # the same kernel, but inlined into another loop: sums may associate differently (1 ulp)
    np.testing.assert_allclose(
        compute_features(r, layout, 0.0, 81.91, parallel=True),
        compute_features(r, layout, 0.0, 81.91),
        rtol=1e-13,
        atol=1e-13,
    )


def test_empty_batch():
    assert compute_features(np.empty((0, 360)), CIRCLE_360, 0.0, 30.0).shape == (0, 50)


def test_errors_name_what_was_received():
    with pytest.raises(FeatureError, match=r"got shape \(3, 359\), expected \(M, 360\)"):
        compute_features(np.ones((3, 359)), CIRCLE_360, 0.0, 30.0)
    with pytest.raises(FeatureError, match=r"got shape \(360,\), expected \(M, 360\)"):
        compute_features(np.ones(360), CIRCLE_360, 0.0, 30.0)
    fx = FeatureExtractor(CIRCLE_360, 0.0, 30.0)
    with pytest.raises(FeatureError, match=r"expected \(360,\)"):
        fx(np.ones((2, 360)))
    with pytest.raises(FeatureError, match="range_max: got nan"):
        compute_features(np.ones((1, 360)), CIRCLE_360, 0.0, math.nan)
    with pytest.raises(FeatureError, match=r"range_max: got 1\.0 m, expected a finite value > "):
        compute_features(np.ones((1, 360)), CIRCLE_360, 2.0, 1.0)
    with pytest.raises(FeatureError, match=r"expected at most 1e\+15 m"):
        compute_features(np.ones((1, 360)), CIRCLE_360, 0.0, 1e300)
    with pytest.raises(FeatureError, match=r"range_min: got -1\.0"):
        compute_features(np.ones((1, 360)), CIRCLE_360, -1.0, 30.0)
    with pytest.raises(FeatureError, match="layout: expected a BeamLayout, got tuple"):
        compute_features(np.ones((1, 3)), (0.0, 0.1, 3), 0.0, 30.0)
    with pytest.raises(FeatureError, match="config: expected a FeatureConfig, got dict"):
        compute_features(np.ones((1, 360)), CIRCLE_360, 0.0, 30.0, {"range_cap": 3})
    with pytest.raises(FeatureError, match="scans: expected a ScanSet"):
        extract_features(np.ones((1, 360)))
    assert issubclass(FeatureError, PlacelabError) and issubclass(FeatureError, ValueError)


# ----------------------------------------------------------------------------- numpy baseline


@pytest.mark.parametrize(
    "layout",
    [BeamLayout.from_degrees(-90.0, 0.5, 361), CIRCLE_360, BeamLayout(0.0, math.pi / 2, 4)],
    ids=lambda lay: str(lay.n_beams),
)
@pytest.mark.parametrize("config", [FeatureConfig(), FeatureConfig("zero", 6.0)], ids=str)
def test_numpy_baseline_equals_the_kernel(layout, config):
    from placelab.features.numpy_impl import compute_features_numpy

    rng = np.random.default_rng(11)
    r = rng.uniform(0.0, 12.0, size=(40, layout.n_beams))
    r[rng.random(r.shape) < 0.3] = np.nan  # with "zero": runs of duplicate vertices
    r[:, :4] = np.round(r[:, :4] * 2) / 2  # gaps exactly at thresholds
    r[0] = np.nan
    r[1] = 3.0
    x = compute_features(r, layout, 0.02, 81.91, config)
    y = compute_features_numpy(r, layout, 0.02, 81.91, config)
    np.testing.assert_array_equal(x[:, GAPS], y[:, GAPS])
    np.testing.assert_array_equal(x[:, REL_GAPS], y[:, REL_GAPS])
    np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9)


def test_every_path_runs_one_compiled_kernel(small_scans):
    """Read-only ScanSet columns, writable arrays, float32, single scans: one specialisation,
    so the (slow) numba compile happens once per process, or never with a warm cache."""
    from placelab.features import _kernels

    layout = small_scans.layout
    r = np.array(small_scans.ranges)
    extract_features(small_scans)
    compute_features(r, layout, 0.02, 30.0)
    compute_features(r.astype(np.float32), layout, 0.02, 30.0)
    compute_features(r[:, ::-1].T.T, layout, 0.02, 30.0)  # non-contiguous
    fx = FeatureExtractor(layout, 0.02, 30.0)
    fx(r[0])
    fx(small_scans.ranges[1])
    fx(list(r[2]))
    assert len(_kernels.batch_features.signatures) == 1
