"""The horizon block (FeatureConfig(horizon=True)): the 50 features again at the fixed 5 m
cap, whatever the model's range choice, and the learned DBMM's trees reading it ("HC")."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.classifier import DEFAULT_RANGE_CAP, PlaceClassifier
from placelab.features import (
    HORIZON_CAP,
    N_CUES,
    N_FEATURES,
    FeatureConfig,
    FeatureError,
    FeatureExtractor,
    extract_features,
    horizon_features,
    subset_indices,
    training_features,
)
from placelab.models import ModelError, resolve_subset
from placelab.scan import BeamLayout, ScanSet

LAYOUT = BeamLayout.from_fov(180, 181)


def _ranges(m: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.3, 25.0, size=(m, LAYOUT.n_beams))
    r[rng.random(r.shape) < 0.05] = np.nan  # no return: the invalid policy's business
    return r


def _fifty_at(r: np.ndarray, cap: float | None, policy: str = "range_max") -> np.ndarray:
    cfg = FeatureConfig(invalid_policy=policy, range_cap=cap)
    return FeatureExtractor(LAYOUT, 0.02, 30.0, cfg).batch(r)


def test_default_cap_is_the_horizon() -> None:
    # the block repeats the 50 at train's default cap, so the default model is unchanged
    assert HORIZON_CAP == DEFAULT_RANGE_CAP == 5.0


@pytest.mark.parametrize("cap", [None, 3.0, 5.0, 10.0])
@pytest.mark.parametrize("policy", ["range_max", "zero"])
def test_block_is_the_50_at_5_m_whatever_the_cap(cap: float | None, policy: str) -> None:
    r = _ranges(40, 1)
    cfg = FeatureConfig(invalid_policy=policy, range_cap=cap, cues=True, horizon=True)
    fx = FeatureExtractor(LAYOUT, 0.02, 30.0, cfg)
    X = fx.batch(r)
    assert X.shape == (40, cfg.n_columns) == (40, 2 * N_FEATURES + N_CUES)
    np.testing.assert_array_equal(X[:, :N_FEATURES], _fifty_at(r, cap, policy))
    np.testing.assert_array_equal(X[:, -N_FEATURES:], _fifty_at(r, 5.0, policy))
    # the online path and the threaded batch give the same rows
    np.testing.assert_array_equal(np.array([fx(x) for x in r]), X)
    np.testing.assert_array_equal(fx.batch(r, parallel=True), X)


def test_block_ignores_the_relative_cap_and_the_training_caps() -> None:
    r = _ranges(60, 2)
    rel = FeatureConfig(range_cap=None, relative_cap=1.5, cues=True, horizon=True)
    X = FeatureExtractor(LAYOUT, 0.02, 30.0, rel).batch(r)
    np.testing.assert_array_equal(X[:, -N_FEATURES:], _fifty_at(r, 5.0))
    assert not np.allclose(X[:, :N_FEATURES], _fifty_at(r, None))  # the relative cap acts
    scans = ScanSet(r, LAYOUT, range_min=0.02, range_max=30.0)
    aug = FeatureConfig(range_cap=5.0, train_caps=(3.0, None), cues=True, horizon=True)
    T = training_features(scans, aug, seed=0)
    np.testing.assert_array_equal(T[:, -N_FEATURES:], _fifty_at(r, 5.0))
    np.testing.assert_array_equal(T[:, -N_FEATURES:], horizon_features(scans, aug))


def test_hc_at_the_default_cap_reads_what_bpc_reads() -> None:
    r = _ranges(30, 3)
    cfg = FeatureConfig(range_cap=5.0, cues=True, horizon=True)
    X = FeatureExtractor(LAYOUT, 0.02, 30.0, cfg).batch(r)
    n = X.shape[1]
    np.testing.assert_array_equal(X[:, subset_indices("HC", n)], X[:, subset_indices("BPC")])
    assert subset_indices("H", n).tolist() == list(range(n - N_FEATURES, n))


def test_configuration_checks_and_round_trip() -> None:
    with pytest.raises(FeatureError, match="horizon=True needs cues=True"):
        FeatureConfig(horizon=True)
    with pytest.raises(FeatureError, match="horizon: got 1"):
        FeatureConfig(cues=True, horizon=1)  # type: ignore[arg-type]
    cfg = FeatureConfig(range_cap=None, cues=True, horizon=True)
    assert cfg.to_dict()["horizon"] is True
    assert FeatureConfig.from_dict(cfg.to_dict()) == cfg
    # a configuration without the block reads and writes as before
    assert "horizon" not in FeatureConfig(cues=True).to_dict()
    assert FeatureConfig.from_dict({"range_cap": 5.0, "cues": True}).horizon is False


def test_hc_names_a_matrix_that_has_no_block() -> None:
    with pytest.raises(FeatureError, match="reads the horizon block"):
        subset_indices("HC", N_FEATURES + N_CUES)
    with pytest.raises(ModelError, match=r"reads the horizon block.*got 60 columns"):
        resolve_subset("HC", 60)


@settings(max_examples=25, deadline=None)
@given(cap=st.one_of(st.none(), st.floats(0.5, 40.0)), seed=st.integers(0, 2**16))
def test_block_never_depends_on_the_cap(cap: float | None, seed: int) -> None:
    r = _ranges(5, seed)
    cfg = FeatureConfig(range_cap=cap, cues=True, horizon=True)
    ref = FeatureConfig(range_cap=HORIZON_CAP, cues=True, horizon=True)
    a = FeatureExtractor(LAYOUT, 0.02, 30.0, cfg).batch(r)[:, -N_FEATURES:]
    b = FeatureExtractor(LAYOUT, 0.02, 30.0, ref).batch(r)[:, -N_FEATURES:]
    np.testing.assert_array_equal(a, b)


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")


def test_trees_of_the_learned_dbmm_do_not_swing_with_the_range_cap(building: ScanSet) -> None:
    """Fitted at caps 5 m, none and 10 m on the same scans, dbmm-learned's trees give the
    same probabilities (they read the horizon block), while its SVMs see the cap."""
    params = {"gbt__max_iter": 10, "cv": 2}
    fits = {
        cap: PlaceClassifier(
            "dbmm-learned", feature_config=FeatureConfig(range_cap=cap), params=params,
            random_state=0,
        ).fit(building)
        for cap in (5.0, None, 10.0)
    }  # fmt: skip
    trees, svms = {}, {}
    for cap, clf in fits.items():
        X = clf.feature_matrix(building)
        assert X.shape[1] == 2 * N_FEATURES + N_CUES
        est = clf.estimator_
        cols = est.feature_indices_
        trees[cap] = est.named_estimators_["gbt"].predict_proba(X[:, cols["gbt"]])
        svms[cap] = est.named_estimators_["svm_bp"].predict_proba(X[:, cols["svm_bp"]])
    np.testing.assert_array_equal(trees[None], trees[5.0])
    np.testing.assert_array_equal(trees[10.0], trees[5.0])
    assert not np.allclose(svms[None], svms[5.0])
    # the 50 alone (the evaluation runner's cache) are completed with the cues and the block
    clf = fits[None]
    X50 = extract_features(building, FeatureConfig(range_cap=None))
    np.testing.assert_array_equal(clf.feature_matrix(building, X50), clf.feature_matrix(building))
