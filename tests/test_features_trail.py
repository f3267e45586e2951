"""The trail (placelab.features.trail): a full circle of the last metres' end points in the
current scan's frame, its 50 features as a block (FeatureConfig(trail=True)), the trees of
the learned DBMM reading it ("HCT"), and the online path giving the batch's numbers."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.classifier import ClassifierError, ClassifierWarning, PlaceClassifier
from placelab.features import (
    HORIZON_CAP,
    N_CUES,
    N_FEATURES,
    TRAIL_BINS,
    TRAIL_LAYOUT,
    TRAIL_TRAIN_GAPS,
    FeatureConfig,
    FeatureError,
    FeatureExtractor,
    TrailBuffer,
    extract_features,
    subset_indices,
    trail_features,
    trail_poses,
    trail_scans,
    training_features,
)
from placelab.models import ModelError, make_model
from placelab.scan import BeamLayout, ScanSet

LAYOUT = BeamLayout(angle_min=-math.pi / 2, angle_increment=math.pi / 180, n_beams=181)  # front
CFG = FeatureConfig(range_cap=5.0, cues=True, horizon=True, trail=True)


def _bin(bearing_deg: float) -> int:
    return int((math.radians(bearing_deg) + math.pi) / (2 * math.pi) * TRAIL_BINS)


def _beam(angle_deg: float) -> int:
    return round((math.radians(angle_deg) - LAYOUT.angle_min) / LAYOUT.angle_increment)


def _one_return(angle_deg: float, r: float) -> np.ndarray:
    scan = np.full(LAYOUT.n_beams, np.inf)
    scan[_beam(angle_deg)] = r
    return scan


def test_an_end_point_seen_a_metre_back_lies_behind_and_beside() -> None:
    # scan 0 at the origin sees a point 1 m to its left; the robot drives 1 m forward and
    # sees nothing: in its frame the point lies 1 m back, 1 m left (bearing 135 deg, sqrt 2)
    ranges = np.stack([_one_return(90.0, 1.0), np.full(LAYOUT.n_beams, np.inf)])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    v = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, d_max=1.5, gap=0.0)
    assert v.shape == (2, TRAIL_BINS)
    assert np.isfinite(v[1]).sum() == 1
    assert v[1, _bin(135.0)] == pytest.approx(math.sqrt(2.0))
    assert v[0, _bin(90.0)] == pytest.approx(1.0)  # scan 0's own point, where it saw it


def test_the_heading_turns_the_points() -> None:
    # the robot turns 90 deg left on the spot (and moved 1 cm): the point that was ahead is
    # now on its right
    ranges = np.stack([_one_return(0.0, 2.0), np.full(LAYOUT.n_beams, np.inf)])
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.01, math.pi / 2]])
    v = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, d_max=1.5, gap=0.0)
    j = int(np.flatnonzero(np.isfinite(v[1]))[0])
    assert abs(j - _bin(-90.0)) <= 1
    assert v[1, j] == pytest.approx(2.0, abs=0.02)


def test_without_poses_each_trail_is_its_scan() -> None:
    rng = np.random.default_rng(0)
    ranges = rng.uniform(0.5, 8.0, size=(6, LAYOUT.n_beams))
    alone = np.stack(
        [trail_scans(r[None, :], LAYOUT, 0.02, 30.0, None)[0] for r in ranges]
    )  # fmt: skip
    np.testing.assert_array_equal(trail_scans(ranges, LAYOUT, 0.02, 30.0, None), alone)
    # a front laser's trail of one scan covers the front half only
    assert np.isinf(alone[:, : _bin(-91.0)]).all()


def test_the_trail_stops_at_the_metres_runs_and_unknown_poses() -> None:
    m = 8
    ranges = np.stack([_one_return(90.0, 1.0)] * m)
    poses = np.c_[np.arange(m) * 0.5, np.zeros(m), np.zeros(m)]
    count = lambda v: np.isfinite(v).sum(axis=1)  # noqa: E731 (one point per scan taken)
    # 0.5 m steps, 1.5 m back: the scan and the three before it
    assert count(trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, d_max=1.5, gap=0.0)).tolist() == [
        1, 2, 3, 4, 4, 4, 4, 4,
    ]  # fmt: skip
    # a gap of 1 m takes every second scan
    assert count(trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, d_max=1.5, gap=1.0)).tolist() == [
        1, 1, 2, 2, 2, 2, 2, 2,
    ]  # fmt: skip
    # never across runs, never over an unknown pose
    runs = np.array(["a"] * 4 + ["b"] * 4)
    c = count(trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, runs, d_max=1.5, gap=0.0))
    assert c.tolist() == [1, 2, 3, 4, 1, 2, 3, 4]
    bad = poses.copy()
    bad[3] = np.nan
    c = count(trail_scans(ranges, LAYOUT, 0.02, 30.0, bad, d_max=1.5, gap=0.0))
    assert c.tolist() == [1, 2, 3, 1, 1, 2, 3, 4]
    # interleaved runs give each run's own trails
    order = np.array([0, 4, 1, 5, 2, 6, 3, 7])
    mixed = trail_scans(ranges[order], LAYOUT, 0.02, 30.0, poses[order], runs[order], gap=0.0)
    apart = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, runs, gap=0.0)
    np.testing.assert_array_equal(mixed, apart[order])


def test_argument_checks() -> None:
    r = np.ones((2, LAYOUT.n_beams))
    with pytest.raises(FeatureError, match="shape"):
        trail_scans(r[:, :10], LAYOUT, 0.02, 30.0, None)
    with pytest.raises(FeatureError, match="poses"):
        trail_scans(r, LAYOUT, 0.02, 30.0, np.zeros((3, 3)))
    with pytest.raises(FeatureError, match="d_max"):
        trail_scans(r, LAYOUT, 0.02, 30.0, None, d_max=-1.0)
    with pytest.raises(FeatureError, match="k_max"):
        trail_scans(r, LAYOUT, 0.02, 30.0, None, k_max=0)
    with pytest.raises(FeatureError, match="pose"):
        TrailBuffer(LAYOUT, 0.02, 30.0).push(r[0], [1.0, 2.0])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), gap=st.sampled_from([0.25, 0.5, 1.0]))
def test_more_scans_only_bring_walls_closer(seed: int, gap: float) -> None:
    """Each bin is the nearest end point of the scans taken: a trail that takes every scan
    is nowhere farther than one with a gap, which is nowhere farther than the scan alone."""
    rng = np.random.default_rng(seed)
    m = 12
    ranges = rng.uniform(0.3, 12.0, size=(m, LAYOUT.n_beams))
    ranges[rng.random(ranges.shape) < 0.1] = np.nan
    steps = rng.uniform(0.0, 0.4, size=m)
    heading = np.cumsum(rng.normal(0.0, 0.2, size=m))
    poses = np.c_[np.cumsum(steps * np.cos(heading)), np.cumsum(steps * np.sin(heading)), heading]
    every = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, gap=0.0)
    some = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses, gap=gap)
    alone = trail_scans(ranges, LAYOUT, 0.02, 30.0, None)
    assert (every <= some).all() and (some <= alone).all()


def test_the_buffer_gives_the_batch_rows() -> None:
    rng = np.random.default_rng(3)
    m = 30
    ranges = rng.uniform(0.3, 12.0, size=(m, LAYOUT.n_beams))
    heading = np.cumsum(rng.normal(0.0, 0.1, size=m))
    poses = np.c_[np.cumsum(0.2 * np.cos(heading)), np.cumsum(0.2 * np.sin(heading)), heading]
    poses[17] = np.nan
    batch = trail_scans(ranges, LAYOUT, 0.02, 30.0, poses)
    buf = TrailBuffer(LAYOUT, 0.02, 30.0)
    online = np.stack([buf.push(r, p) for r, p in zip(ranges, poses, strict=True)])
    np.testing.assert_array_equal(online, batch)
    # near the origin too, where an unknown pose stored as zeros would look close by
    near = poses - poses[18]
    near[17] = np.nan
    buf.reset()
    online = np.stack([buf.push(r, p) for r, p in zip(ranges, near, strict=True)])
    np.testing.assert_array_equal(online, trail_scans(ranges, LAYOUT, 0.02, 30.0, near))
    alone = trail_scans(ranges[18:19], LAYOUT, 0.02, 30.0, None)[0]
    np.testing.assert_array_equal(online[18], alone)  # the scan after the unknown pose


# ---- the feature block ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")


def test_configuration_checks_and_round_trip() -> None:
    with pytest.raises(FeatureError, match="horizon"):
        FeatureConfig(cues=True, trail=True)
    with pytest.raises(FeatureError, match="trail"):
        FeatureConfig(cues=True, horizon=True, trail=1)  # type: ignore[arg-type]
    assert CFG.n_columns == 3 * N_FEATURES + N_CUES
    assert FeatureConfig.from_dict(CFG.to_dict()) == CFG
    assert "trail" not in FeatureConfig(cues=True, horizon=True).to_dict()  # reads as before
    assert "trail" in CFG.describe()


def test_the_block_sits_before_the_horizon(building: ScanSet) -> None:
    X = extract_features(building, CFG)
    base = extract_features(building, FeatureConfig(range_cap=5.0, cues=True, horizon=True))
    assert X.shape == (len(building), CFG.n_columns)
    np.testing.assert_array_equal(np.c_[X[:, : N_FEATURES + N_CUES], X[:, -N_FEATURES:]], base)
    block = X[:, N_FEATURES + N_CUES : -N_FEATURES]
    np.testing.assert_array_equal(block, trail_features(building, CFG))
    # the block is the 50 of the virtual scans at the fixed 5 m cap
    virtual = trail_scans(
        building.ranges, building.layout, building.range_min, building.range_max,
        building.poses, building.runs,
    )  # fmt: skip
    fifty = FeatureExtractor(TRAIL_LAYOUT, 0.0, 1e3, FeatureConfig(range_cap=HORIZON_CAP))
    np.testing.assert_array_equal(block, fifty.batch(virtual))


def test_training_rows_draw_the_trail_gap_per_scan(building: ScanSet) -> None:
    """Training rows take each scan's trail at one of TRAIL_TRAIN_GAPS (seeded), whatever
    the caps drawn per row; the rest of the row is what extract_features gives."""
    cols = slice(N_FEATURES + N_CUES, -N_FEATURES)
    at = [trail_features(building, gap=g) for g in TRAIL_TRAIN_GAPS]
    assert TRAIL_TRAIN_GAPS[0] == 0.0 and len(TRAIL_TRAIN_GAPS) > 1
    X = training_features(building, CFG, seed=0)
    block = X[:, cols]
    hits = np.stack([(block == a).all(axis=1) for a in at])
    assert hits.any(axis=0).all()  # every row is one of the gaps' blocks
    assert (hits.sum(axis=1) < len(building)).all()  # and not all rows the same gap
    idx = np.arange(X.shape[1])[cols]
    np.testing.assert_array_equal(
        np.delete(X, idx, axis=1), np.delete(extract_features(building, CFG), idx, axis=1)
    )
    np.testing.assert_array_equal(training_features(building, CFG, seed=0), X)  # seeded
    # with caps drawn per row too, the caps are those of the same seed without the trail
    caps = FeatureConfig(range_cap=5.0, cues=True, horizon=True, train_caps=(3.0, None))
    both = training_features(building, replace(caps, trail=True), seed=0)
    np.testing.assert_array_equal(
        both[:, :N_FEATURES], training_features(building, caps, seed=0)[:, :N_FEATURES]
    )
    np.testing.assert_array_equal(both[:, cols], block)


def test_the_extractor_one_scan_at_a_time_gives_the_batch_rows(building: ScanSet) -> None:
    X = extract_features(building, CFG)
    fx = FeatureExtractor(building.layout, building.range_min, building.range_max, CFG)
    runs = np.asarray(building.runs)
    rows = []
    for i in range(len(building)):
        if i == 0 or runs[i] != runs[i - 1]:
            fx.reset()
        rows.append(fx(building.ranges[i], building.poses[i]))
    np.testing.assert_array_equal(np.stack(rows), X)


def test_a_run_that_never_moves_has_no_poses_for_the_trail() -> None:
    rng = np.random.default_rng(1)
    scans = ScanSet(
        rng.uniform(0.5, 8.0, size=(4, LAYOUT.n_beams)), LAYOUT, range_min=0.02,
        range_max=30.0, poses=np.zeros((4, 3)), runs=["a"] * 4,
    )  # fmt: skip
    assert np.isnan(trail_poses(scans)).all()
    alone = trail_scans(scans.ranges, LAYOUT, 0.02, 30.0, None)
    np.testing.assert_array_equal(
        trail_features(scans), FeatureExtractor(TRAIL_LAYOUT, 0.0, 1e3, FeatureConfig(
            range_cap=HORIZON_CAP)).batch(alone)
    )  # fmt: skip


def test_subsets_name_the_block() -> None:
    n = CFG.n_columns
    t = subset_indices("T", n)
    assert t.tolist() == list(range(N_FEATURES + N_CUES, N_FEATURES + N_CUES + N_FEATURES))
    hct = subset_indices("HCT", n)
    assert hct.tolist() == [*range(n - N_FEATURES, n), *range(N_FEATURES, N_FEATURES + N_CUES), *t]
    # "HC" still reads the horizon block, the last 50
    assert subset_indices("HC", n).tolist()[:N_FEATURES] == list(range(n - N_FEATURES, n))
    with pytest.raises(FeatureError, match="trail"):
        subset_indices("HCT", 2 * N_FEATURES + N_CUES)


def test_only_the_presets_with_trees_take_the_trail() -> None:
    with pytest.raises(ModelError, match="trail"):
        make_model("svm-b", trail=True)
    with pytest.raises(ClassifierError, match="trail"):
        PlaceClassifier("dbmm", feature_config=CFG)
    model = make_model("dbmm-learned", trail=True)
    assert dict((n, s) for n, _, s in model.estimators)["gbt"] == "HCT"


def test_the_learned_dbmm_reads_the_trail_online_as_in_batch(building: ScanSet) -> None:
    train = building.by_run(building.run_names[0])
    test = building.by_run(building.run_names[1])
    clf = PlaceClassifier(
        "dbmm-learned", feature_config=CFG, params={"gbt__max_iter": 10, "cv": 2},
        random_state=0,
    ).fit(train)  # fmt: skip
    assert clf.feature_config.trail
    assert clf.estimator_.feature_indices_["gbt"].size == 2 * N_FEATURES + N_CUES
    batch = clf.predict_proba(test)
    online = clf.online()
    steps = test.steps()
    rows = [
        online.update(r, None if not np.isfinite(s) else float(s), pose=p)
        for r, s, p in zip(test.ranges, steps, test.poses, strict=True)
    ]
    np.testing.assert_allclose(np.stack(rows), batch, atol=1e-9)
    # without poses the trail is each scan alone, and the classifier says so once
    online = clf.online()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        online.update(test.ranges[0])
        online.update(test.ranges[1])
    assert sum(issubclass(w.category, ClassifierWarning) for w in caught) == 1
