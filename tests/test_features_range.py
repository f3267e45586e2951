"""The relative range cap (``FeatureConfig.relative_cap``): each scan capped at a factor of its
own median valid range, so the features follow the scan rather than the sensor's maximum."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from _reference_features import reference_features
from placelab.features import (
    FeatureConfig,
    FeatureError,
    FeatureExtractor,
    compute_features,
    relative_capped,
)
from placelab.features.numpy_impl import compute_features_numpy
from placelab.scan import BeamLayout

FRONT = BeamLayout.from_fov(180.0, 181)
CIRCLE = BeamLayout.from_fov(360.0, 360)


def test_config_field_is_validated_and_round_trips() -> None:
    cfg = FeatureConfig(relative_cap=2)
    assert cfg.relative_cap == 2.0 and isinstance(cfg.relative_cap, float)
    assert FeatureConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.to_dict()["relative_cap"] == 2.0
    # a configuration without it (every model stored before it existed) reads as off
    assert "relative_cap" not in FeatureConfig().to_dict()
    assert FeatureConfig.from_dict({"range_cap": 5.0}).relative_cap is None
    assert "2 x the scan's median" in cfg.describe()
    for bad in (0.5, 0.0, -1.0, math.inf, math.nan, "two"):
        with pytest.raises(FeatureError, match="relative_cap"):
            FeatureConfig(relative_cap=bad)  # type: ignore[arg-type]


def test_relative_capped_caps_at_the_scans_median() -> None:
    r = np.array([[1.0, 2.0, 3.0, 10.0, np.nan, 100.0, 0.0]])
    # valid (0.02 < r < 30): 1, 2, 3, 10 -> median 2.5, cap 2 x 2.5 = 5 m
    got = relative_capped(r, 0.02, 30.0, 2.0, "range_max")
    np.testing.assert_array_equal(got, [[1.0, 2.0, 3.0, 5.0, 5.0, 5.0, 5.0]])
    # "zero": the invalid readings are left for the policy (they go to the sensor)
    z = relative_capped(r, 0.02, 30.0, 2.0, "zero")
    np.testing.assert_array_equal(z[0, :4], [1.0, 2.0, 3.0, 5.0])
    assert np.isnan(z[0, 4]) and z[0, 5] == 100.0 and z[0, 6] == 0.0
    # a scan without a valid reading is returned as it is (the policy and range_cap decide)
    none = np.array([[np.nan, 50.0, 0.0]])
    np.testing.assert_array_equal(relative_capped(none, 0.02, 30.0, 2.0, "range_max"), none)
    with pytest.raises(FeatureError, match=r"\(M, N\)"):
        relative_capped(np.ones(3), 0.02, 30.0, 2.0, "range_max")


def test_features_are_those_of_the_relatively_capped_ranges() -> None:
    rng = np.random.default_rng(3)
    r = rng.uniform(0.3, 25.0, size=(20, CIRCLE.n_beams))
    r[rng.random(r.shape) < 0.05] = np.nan
    cfg = FeatureConfig(relative_cap=1.5, range_cap=6.0)
    got = compute_features(r, CIRCLE, 0.02, 30.0, cfg)
    capped = relative_capped(r, 0.02, 30.0, 1.5, "range_max")
    for i in range(0, 20, 5):  # the spec's reference on the capped ranges
        want = reference_features(
            capped[i], CIRCLE.angles, 0.02, 30.0, cyclic=True, range_cap=6.0
        )
        np.testing.assert_allclose(got[i], want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "cfg",
    [FeatureConfig(relative_cap=2.0), FeatureConfig("zero", 5.0, cues=True, relative_cap=1.5)],
    ids=str,
)
def test_batch_single_scan_and_numpy_paths_agree(cfg: FeatureConfig) -> None:
    rng = np.random.default_rng(4)
    r = rng.uniform(0.1, 40.0, size=(30, FRONT.n_beams))
    r[rng.random(r.shape) < 0.1] = np.inf
    r[0] = np.nan  # a scan without a valid reading
    fx = FeatureExtractor(FRONT, 0.02, 30.0, cfg)
    batch = fx.batch(r)
    single = np.stack([fx(row) for row in r])
    np.testing.assert_array_equal(batch, single)
    np.testing.assert_allclose(
        batch[:, :50], compute_features_numpy(r, FRONT, 0.02, 30.0, cfg), rtol=1e-9, atol=1e-9
    )
    # the clearance cues read the raw scan: the same as without the relative cap
    if cfg.cues:
        plain = FeatureExtractor(FRONT, 0.02, 30.0, FeatureConfig("zero", 5.0, cues=True))
        np.testing.assert_array_equal(batch[:, 50:], plain.batch(r)[:, 50:])


@settings(max_examples=40, deadline=None)
@given(
    ranges=st.lists(st.floats(0.2, 4.0), min_size=FRONT.n_beams, max_size=FRONT.n_beams),
    far=st.sets(st.integers(0, FRONT.n_beams - 1), max_size=30),
    lost=st.sets(st.integers(0, FRONT.n_beams - 1), max_size=30),
    cap=st.sampled_from([None, 10.0, 20.0]),
)
def test_far_readings_and_the_sensor_maximum_do_not_matter(
    ranges: list[float], far: set[int], lost: set[int], cap: float | None
) -> None:
    """With relative_cap=2 the features of a scan do not depend on how far its far beams reach
    (25 m or 28 m), on the sensor's maximum range (what a beam without a return becomes), or
    on a range cap above the relative one."""
    a = np.asarray(ranges)
    a[sorted(far)] = 25.0
    a[sorted(lost)] = np.nan  # no return
    a2 = a.copy()
    a2[sorted(far - lost)] = 28.0
    fa = compute_features(a[None], FRONT, 0.02, 30.0, FeatureConfig(relative_cap=2.0))
    fb = compute_features(
        a2[None], FRONT, 0.02, 81.91, FeatureConfig(relative_cap=2.0, range_cap=cap)
    )
    assume(not np.isnan(a).all())  # no valid reading: the policy and range_max decide
    assume(cap is None or cap >= 2.0 * float(np.nanmedian(a)))  # else the range cap is tighter
    np.testing.assert_allclose(fa, fb, rtol=1e-12, atol=1e-12)


def test_classifier_stores_and_applies_the_relative_cap(tmp_path: Path) -> None:
    from placelab.classifier import PlaceClassifier
    from placelab.features import extract_features
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=5, n_runs=1, scale=0.05, name="b1")
    cfg = FeatureConfig(range_cap=5.0, relative_cap=2.0)
    clf = PlaceClassifier("svm-b", feature_config=cfg, random_state=0).fit(s)
    clf.save(tmp_path / "m.skops")
    back = PlaceClassifier.load(tmp_path / "m.skops")
    assert back.feature_config == cfg
    np.testing.assert_array_equal(back.feature_matrix(s), extract_features(s, cfg))
    plain = extract_features(s, FeatureConfig(range_cap=5.0))
    assert not np.array_equal(back.feature_matrix(s), plain)


def test_training_features_draw_one_cap_per_scan() -> None:
    from placelab.features import extract_features, training_features
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=5, n_runs=1, scale=0.05, name="b1")
    cfg = FeatureConfig(range_cap=5.0, train_caps=(3.0, None), cues=True)
    X = training_features(s, cfg, seed=0)
    at3 = extract_features(s, FeatureConfig(range_cap=3.0, cues=True))
    free = extract_features(s, FeatureConfig(range_cap=None, cues=True))
    is3 = np.all(np.equal(X, at3), axis=1)
    isfree = np.all(np.equal(X, free), axis=1)
    assert np.all(is3 | isfree)  # every row is one of the two caps ...
    assert 0.3 < is3.mean() < 0.7 and (~np.all(at3 == free, axis=1)).any()  # ... both drawn
    np.testing.assert_array_equal(X, training_features(s, cfg, seed=0))  # seeded
    # without train_caps: the features at the configuration's own cap
    plain = FeatureConfig(range_cap=5.0)
    np.testing.assert_array_equal(training_features(s, plain), extract_features(s, plain))
    # classifying ignores train_caps: the stored cap applies
    np.testing.assert_array_equal(
        extract_features(s, cfg), extract_features(s, FeatureConfig(range_cap=5.0, cues=True))
    )


def test_train_caps_are_validated_and_round_trip() -> None:
    cfg = FeatureConfig(train_caps=[3, None, 10.0])  # type: ignore[arg-type]
    assert cfg.train_caps == (3.0, None, 10.0)
    assert cfg.to_dict()["train_caps"] == [3.0, None, 10.0]
    assert FeatureConfig.from_dict(cfg.to_dict()) == cfg
    assert "train_caps" not in FeatureConfig().to_dict()
    for bad in ("3,5", [0.0], [-1.0], [math.inf], ["x"]):
        with pytest.raises(FeatureError, match="train_caps"):
            FeatureConfig(train_caps=bad)  # type: ignore[arg-type]


def test_train_cli_stores_the_range_options(tmp_path: Path) -> None:
    from placelab.cli.app import main
    from placelab.io import write_scanset
    from placelab.models import load_model
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=5, n_runs=1, scale=0.05, name="b1")
    write_scanset(s, tmp_path / "s.npz")
    out = tmp_path / "m.skops"
    code = main([
        "train", str(tmp_path / "s.npz"), "--model", "svm-b", "-o", str(out), "--no-validate",
        "--range-cap", "0", "--relative-cap", "2", "--train-caps", "3,none",
    ])  # fmt: skip
    assert code == 0
    _, meta = load_model(out)
    assert meta["feature_config"] == {
        "invalid_policy": "range_max", "range_cap": None, "cues": False, "relative_cap": 2.0,
        "train_caps": [3.0, None],
    }  # fmt: skip
    bad = main([
        "train", str(tmp_path / "s.npz"), "--model", "svm-b", "-o", str(out), "--train-caps", "3,x"
    ])  # fmt: skip
    assert bad != 0


def test_fit_with_real_fits_the_training_rows_of_both_sets(monkeypatch: pytest.MonkeyPatch) -> None:
    """A few real labels (train --real) take the training caps too: both sets' rows come
    from training_features, at the classifier's seed."""
    import placelab.classifier.mixed as mixed
    from placelab.classifier import PlaceClassifier, fit_with_real
    from placelab.sim import simulate_building

    sim = simulate_building("compact", seed=5, n_runs=1, scale=0.05, name="b1")
    real = simulate_building("compact", seed=6, n_runs=1, scale=0.05, name="b2")
    seen = []

    def spy(scans, config, *, seed=None):
        seen.append((len(scans), config.train_caps, seed))
        return mixed_training(scans, config, seed=seed)

    mixed_training = mixed.training_features
    monkeypatch.setattr(mixed, "training_features", spy)
    cfg = FeatureConfig(range_cap=5.0, train_caps=(3.0, None))
    clf = PlaceClassifier("svm-b", feature_config=cfg, random_state=7)
    fit_with_real(clf, sim, real, real_share=0.5)
    assert seen == [(len(sim), (3.0, None), 7), (len(real), (3.0, None), 7)]
    assert clf.metadata.feature_config == cfg
