"""The polar range profile (placelab.features.profile): sectors on every layout, no-return
beams, range caps, mirror symmetry, and its place after the cues."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.features import (
    N_CUES,
    N_FEATURES,
    N_PROFILE,
    PROFILE_BINS,
    PROFILE_HORIZON,
    FeatureConfig,
    FeatureError,
    FeatureExtractor,
    compute_profile,
    subset_indices,
)
from placelab.features.profile import sector_of_beams
from placelab.models.encoder import mirror_columns
from placelab.scan import BeamLayout

LAYOUTS = [
    BeamLayout.from_fov(180, 181),
    BeamLayout.from_fov(180, 361),
    BeamLayout.from_fov(270, 541),
    BeamLayout.from_degrees(-180.0, 1.0, 360),
]
IDS = ["180x1", "180x0.5", "270", "360"]


def near(r: float) -> float:
    return math.log1p(min(r, PROFILE_HORIZON)) / math.log1p(PROFILE_HORIZON)


@pytest.mark.parametrize("layout", LAYOUTS, ids=IDS)
def test_sectors_hold_the_nearest_return_and_unseen_sectors_are_constant(
    layout: BeamLayout,
) -> None:
    a = layout.angles
    r = np.full(a.size, 3.0)
    ahead = np.abs(a) < math.radians(4.0)  # sector 0 (-5..5 deg)
    r[np.flatnonzero(ahead)[0]] = 0.8
    p = compute_profile(r[None, :], a, 0.02, 30.0)[0]
    assert p.shape == (N_PROFILE,)
    assert p[0] == pytest.approx(near(0.8))
    seen = p[PROFILE_BINS:] > 0
    assert seen.sum() == {180: 19, 270: 28, 360: 36}[round(math.degrees(layout.fov) / 90) * 90]
    # every seen sector other than straight ahead reads the 3 m wall; unseen ones read 1, 0
    assert np.allclose(p[1:PROFILE_BINS][seen[1:]], near(3.0))
    assert np.all(p[:PROFILE_BINS][~seen] == 1.0)
    assert np.all(p[PROFILE_BINS:][seen] == 1.0)  # every beam returned


def test_no_return_beams_read_the_horizon_and_lower_the_return_fraction() -> None:
    layout = BeamLayout.from_fov(180, 181)
    r = np.full((1, 181), 2.0)
    r[0, 85:96] = np.nan  # -5..5 deg: all of sector 0 except nothing -> no returns there
    r[0, 0] = 30.0  # max range: no return
    p = compute_profile(r, layout.angles, 0.02, 30.0)[0]
    assert p[0] == 1.0 and p[PROFILE_BINS] == 0.0
    right = PROFILE_BINS - 9  # -90 deg: about 5 beams, one of them without a return
    n = int((sector_of_beams(layout.angle_min, layout.angle_increment, 181) == right).sum())
    assert n in (5, 6)
    assert p[PROFILE_BINS + right] == pytest.approx((n - 1) / n)
    assert p[right] == pytest.approx(near(2.0))


def test_profile_does_not_depend_on_the_range_cap_from_the_horizon_up() -> None:
    layout = BeamLayout.from_fov(270, 541)
    r = np.random.default_rng(0).uniform(0.3, 25.0, size=(20, layout.n_beams))
    out = [
        FeatureExtractor(
            layout, 0.02, 30.0, FeatureConfig(range_cap=cap, cues=True, profile=True)
        ).batch(r)
        for cap in (None, PROFILE_HORIZON, 10.0)
    ]
    for o in out[1:]:
        assert np.array_equal(o[:, N_FEATURES:], out[0][:, N_FEATURES:])


def test_a_mirrored_scan_gives_the_mirrored_profile() -> None:
    layout = BeamLayout.from_degrees(-180.0, 1.0, 360)
    r = np.random.default_rng(3).uniform(0.3, 8.0, size=(4, 360))
    # beam i at angle i - 180 deg; its mirror at 180 - i deg, i.e. beam (360 - i) % 360
    mirrored = r[:, (360 - np.arange(360)) % 360]
    p = compute_profile(r, layout.angles, 0.02, 30.0)
    q = compute_profile(mirrored, layout.angles, 0.02, 30.0)
    np.testing.assert_array_equal(q, p[:, mirror_columns(N_PROFILE, PROFILE_BINS)])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.0, 40.0) | st.just(float("nan")), min_size=90, max_size=90))
def test_profile_is_bounded_and_matches_the_single_scan_path(values: list[float]) -> None:
    fx = FeatureExtractor(
        BeamLayout.from_fov(180, 90), 0.02, 30.0, FeatureConfig(cues=True, profile=True)
    )
    r = np.asarray(values)
    batch = fx.batch(r[None, :])[0]
    assert batch.shape == (N_FEATURES + N_CUES + N_PROFILE,)
    assert np.array_equal(fx(r), batch)
    assert ((batch[-N_PROFILE:] >= 0) & (batch[-N_PROFILE:] <= 1)).all()


def test_the_earlier_columns_are_unchanged_and_subset_r_names_the_profile() -> None:
    layout = BeamLayout.from_fov(180, 181)
    r = np.random.default_rng(1).uniform(0.3, 25.0, size=(5, layout.n_beams))
    cues = FeatureExtractor(layout, 0.02, 30.0, FeatureConfig(cues=True)).batch(r)
    cfg = FeatureConfig(cues=True, profile=True)
    both = FeatureExtractor(layout, 0.02, 30.0, cfg).batch(r)
    assert np.array_equal(both[:, : N_FEATURES + N_CUES], cues)
    assert np.array_equal(both[:, subset_indices("R")], compute_profile(r, layout.angles, 0.02, 30))
    assert cfg.n_columns == both.shape[1]


def test_config_round_trip_old_files_and_refusals() -> None:
    cfg = FeatureConfig(range_cap=5.0, cues=True, profile=True)
    assert FeatureConfig.from_dict(cfg.to_dict()) == cfg
    assert FeatureConfig.from_dict({"cues": True}).profile is False
    with pytest.raises(FeatureError, match="needs cues"):
        FeatureConfig(profile=True)
    with pytest.raises(FeatureError, match="profile"):
        FeatureConfig(cues=True, profile=1)  # type: ignore[arg-type]
    with pytest.raises(FeatureError, match="ranges"):
        compute_profile(np.ones((2, 5)), np.zeros(4), 0.0, 10.0)
    with pytest.raises(FeatureError, match="range limits"):
        compute_profile(np.ones((2, 4)), np.zeros(4), 1.0, 0.5)
