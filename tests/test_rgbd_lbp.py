"""LBP features: codes equal scikit-image's, bins and names, depth conversion, histograms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from skimage.feature import local_binary_pattern

from placelab.features import (
    FeatureError,
    LBPConfig,
    depth_to_8bit,
    lbp_codes,
    lbp_feature_names,
    lbp_features,
)
from placelab.features.lbp import bin_lut, uniformity
from placelab.scan import FrameSet


def _images(rng: np.random.Generator, shape: tuple[int, int]) -> list[np.ndarray]:
    h, w = shape
    flat = np.full(shape, 7, np.uint8)
    flat[1:3, 2:5] = 9
    ramp = (np.add.outer(np.arange(h), np.arange(w)) // 3 % 256).astype(np.uint8)
    return [rng.integers(0, 256, shape).astype(np.uint8), flat, ramp, np.zeros(shape, np.uint8)]


@pytest.mark.parametrize("P,R", [(8, 1.0), (8, 2.0), (4, 1.0), (16, 2.5), (6, 1.5)])
@pytest.mark.parametrize("shape", [(5, 7), (40, 53)])
def test_codes_equal_scikit_image(P: int, R: float, shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(P * 100 + shape[0])
    for img in _images(rng, shape):
        ref = local_binary_pattern(img, P, R, method="default").astype(np.int64)
        np.testing.assert_array_equal(lbp_codes(img, P, R), ref)


def test_histograms_equal_scikit_image_histograms() -> None:
    rng = np.random.default_rng(1)
    grey = rng.integers(0, 256, (3, 30, 40)).astype(np.uint8)
    depth = rng.integers(0, 6000, (3, 30, 40)).astype(np.uint16)
    depth[:, :5] = 0  # missing depth
    for theta in (2, 4, 8):
        cfg = LBPConfig(theta=theta, grid=(2, 3))
        X = lbp_features((grey, depth), cfg)
        assert X.shape == (3, cfg.n_features) == (3, len(lbp_feature_names(cfg)))
        lut, n_bins = bin_lut(8, theta)
        for i in range(3):
            want = []
            for name, img in (("grey", grey[i]), ("depth", depth_to_8bit(depth[i]))):
                codes = local_binary_pattern(img, 8, 1, method="default").astype(int)
                valid = np.ones(img.shape, bool) if name == "grey" else depth[i] > 0
                for rows in np.array_split(np.arange(30), 2):
                    for cols in np.array_split(np.arange(40), 3):
                        c = codes[np.ix_(rows, cols)][valid[np.ix_(rows, cols)]]
                        h = np.bincount(lut[c], minlength=n_bins).astype(float)
                        want.append(h / max(h.sum(), 1))
            np.testing.assert_allclose(X[i], np.concatenate(want), atol=1e-12)


def test_bins_per_theta_and_bin_order() -> None:
    u = uniformity(8)
    assert u.max() == 8 and set(np.unique(u)) == {0, 2, 4, 6, 8}
    assert (u == 0).sum() == 2 and (u <= 2).sum() == 58
    assert [LBPConfig(theta=t).n_bins for t in (2, 4, 6, 8)] == [59, 199, 255, 256]
    names = lbp_feature_names(LBPConfig(theta=2))
    assert len(names) == 118
    assert names[:3] == ("grey_lbp000", "grey_lbp001", "grey_lbp002")
    assert "grey_lbp005" not in names  # 00000101: four transitions
    assert names[58] == "grey_other" and names[-1] == "depth_other"
    grid = lbp_feature_names(LBPConfig(theta=8, grid=(1, 2), channels=("depth",)))
    assert grid[0] == "depth_r0c0_lbp000" and grid[-1] == "depth_r0c1_lbp255"


def test_depth_conversion_and_missing_policy() -> None:
    d = np.array([[0, 100, 500, 2500, 4500, 9000]], dtype=np.uint16)
    np.testing.assert_array_equal(depth_to_8bit(d), [[0, 1, 1, 128, 255, 255]])
    depth = np.zeros((1, 10, 10), np.uint16)
    depth[0, :, :5] = 1000
    grey = np.zeros((1, 10, 10), np.uint8)
    ex = lbp_features((grey, depth), LBPConfig(channels=("depth",)))
    zero = lbp_features((grey, depth), LBPConfig(channels=("depth",), depth_missing="zero"))
    assert ex.sum() == pytest.approx(1.0) and zero.sum() == pytest.approx(1.0)
    assert not np.allclose(ex, zero)
    none = lbp_features((grey, np.zeros_like(depth)), LBPConfig(channels=("depth",)))
    assert none.sum() == 0.0  # no depth at all: an empty histogram, not a division by 0


def test_frameset_input_and_errors() -> None:
    rng = np.random.default_rng(3)
    fs = FrameSet(
        rng.integers(0, 256, (2, 12, 16)).astype(np.uint8),
        rng.integers(0, 5000, (2, 12, 16)).astype(np.uint16),
    )
    np.testing.assert_array_equal(lbp_features(fs), lbp_features((fs.grey, fs.depth)))
    with pytest.raises(FeatureError, match="uint8"):
        lbp_features((fs.grey.astype(float), fs.depth))
    with pytest.raises(FeatureError, match="differ"):
        lbp_features((fs.grey, fs.depth[:, :10]))
    with pytest.raises(FeatureError, match="theta"):
        LBPConfig(theta=-1)
    with pytest.raises(FeatureError, match="unknown keys"):
        LBPConfig.from_dict({"P": 8, "bogus": 1})
    cfg = LBPConfig(theta=4, grid=(2, 2))
    assert LBPConfig.from_dict(cfg.to_dict()) == cfg


@settings(max_examples=40, deadline=None)
@given(
    img=arrays(np.uint8, st.tuples(st.integers(3, 12), st.integers(3, 12))),
    P=st.sampled_from([4, 8, 12]),
    R=st.sampled_from([1.0, 1.5, 2.0, 3.0]),
)
def test_codes_equal_scikit_image_property(img: np.ndarray, P: int, R: float) -> None:
    ref = local_binary_pattern(img, P, R, method="default").astype(np.int64)
    np.testing.assert_array_equal(lbp_codes(img, P, R), ref)
