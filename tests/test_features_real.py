"""Features of the real Freiburg/Radish CARMEN logs in ../shared/datasets-raw are sane.

The logs are read with placelab.io's CARMEN reader (FLASER lines; 180/181 beams of 1 degree,
360/361 of 0.5 degree from -90 degrees; range_max 81.91 m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _reference_features import reference_batch
from placelab.features import FeatureConfig, extract_features
from placelab.io import read_scans

pytestmark = pytest.mark.shared

CARMEN = "radish-carmen-corrected"
# one small log of each beam layout
LOGS = {
    180: "aces-corrected.log.gz",
    181: "orebro-corrected.log.gz",
    360: "freiburg-101-corrected.log.gz",
    361: "csail-corrected.log.gz",
}


def check_sane(scans, x):
    """Bounds every feature vector of a real scan must respect."""
    n = scans.layout.n_beams
    n_pairs = n if scans.layout.is_cyclic else n - 1
    assert x.shape == (len(scans), 50)
    assert np.all(np.isfinite(x))
    assert np.all(x[:, 2] <= scans.range_max) and np.all(x[:, 2] > 0)
    counts = np.concatenate([x[:, 4:24], x[:, 28:38]], axis=1)
    assert np.all(counts >= 0) and np.all(counts <= n_pairs)
    assert np.all(counts == np.round(counts))
    assert np.all(np.diff(x[:, 4:24], axis=1) <= 0)
    assert np.all(np.diff(x[:, 28:38], axis=1) >= 0)
    for col in (24, 26, 46, 47):  # q, normalised range, axis ratio, normalised distance
        assert np.all((x[:, col] > 0) & (x[:, col] <= 1 + 1e-12)), col
    assert np.all(x[:, 49] > 0) and np.all(x[:, 49] <= 1 + 1e-9)  # isoperimetric
    assert np.all(x[:, 44] >= x[:, 45])  # major >= minor axis
    assert np.all(x[:, 38] >= 1.0 - 1e-9)  # kurtosis (no -3) of a non-constant scan >= 1


@pytest.mark.parametrize("n_beams", sorted(LOGS))
def test_real_carmen_scans(datasets_raw, n_beams):
    scans = read_scans(datasets_raw / CARMEN / LOGS[n_beams])
    assert scans.layout.n_beams == n_beams
    assert scans.layout.angle_min == pytest.approx(math.radians(-90.0))
    assert scans.range_max == pytest.approx(81.91)
    x = extract_features(scans)
    check_sane(scans, x)
    # a sample of scans against the independent reference
    pick = np.random.default_rng(n_beams).choice(len(scans), size=8, replace=False)
    ref = reference_batch(scans.ranges[pick], scans.layout, scans.range_min, scans.range_max)
    np.testing.assert_array_equal(x[pick][:, 4:24], ref[:, 4:24])
    np.testing.assert_array_equal(x[pick][:, 28:38], ref[:, 28:38])
    np.testing.assert_allclose(x[pick], ref, rtol=1e-9, atol=1e-8)
    # a 10 m cap bounds the polygon by the half disc of radius 10 (plus the chord)
    capped = extract_features(scans, FeatureConfig(range_cap=10.0))
    check_sane(scans, capped)
    assert np.all(capped[:, 2] <= 10.0)
    assert np.all(capped[:, 39] <= math.pi * 100 / 2 + 1e-6)
    assert np.all(capped[:, 39] <= x[:, 39] + 1e-6)


@pytest.mark.slow
def test_every_real_carmen_log(datasets_raw):
    logs = sorted((datasets_raw / CARMEN).glob("*.log.gz"))
    assert len(logs) >= 13
    for path in logs:
        scans = read_scans(path)
        check_sane(scans, extract_features(scans))
