"""Features of every real log (and of REP 117 bag scans) are finite: the readers hand the feature
extractor ranges it can use, with invalid readings marked rather than dropped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.features import N_FEATURES, extract_features
from placelab.io import read_scans
from test_io_rosbag import write_ros1


@pytest.mark.shared
def test_features_of_every_real_log_are_finite(datasets_raw: Path) -> None:
    logs = sorted((datasets_raw / "radish-carmen-corrected").glob("*.log.gz"))
    logs += sorted((datasets_raw / "flirtlib-robotlaser1-logs").glob("*.log"))
    assert len(logs) == 16
    for log in logs:
        scans = read_scans(log)
        X = extract_features(scans)
        assert X.shape == (len(scans), N_FEATURES), log.name
        assert np.isfinite(X).all(), log.name


def test_features_of_rep117_bag_scans_are_finite(tmp_path: Path) -> None:
    scans = read_scans(write_ros1(tmp_path / "rep117.bag"))
    assert np.isinf(scans.ranges).any() and np.isnan(scans.ranges).any()
    assert np.isfinite(extract_features(scans)).all()
