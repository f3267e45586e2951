"""The laser DBMM on real scans: the Intel Research Lab log with its per-scan place labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.features import extract_features
from placelab.io import read_labels_for, read_scans
from placelab.models import make_model


@pytest.mark.shared
def test_laser_dbmm_on_the_intel_lab(datasets_raw: Path) -> None:
    scans = read_scans(datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz")
    scans = read_labels_for(scans, datasets_raw / "intel-place-labels" / "intel-labels.csv")
    X = extract_features(scans)
    keep = scans.labels >= 0
    X, y = X[keep], scans.labels[keep]
    # first half of the drive to train, second half to test (one run each)
    train = np.arange(y.size) < y.size // 2
    model = make_model("dbmm", random_state=0, cv=3).fit(X[train], y[train])
    Xt, yt = X[~train], y[~train]
    post = model.predict_proba(Xt)
    assert np.all(np.isfinite(post))
    np.testing.assert_allclose(post.sum(axis=1), 1.0)
    majority = np.mean(yt == np.bincount(y[train]).argmax())
    accuracy = np.mean(model.classes_[post.argmax(axis=1)] == yt)
    assert accuracy > majority, (accuracy, majority)
    # online over the real test run reproduces the batch posteriors
    filt = model.online()
    online = np.array([filt.update(x) for x in Xt[:100]])
    np.testing.assert_allclose(online, post[:100], rtol=0, atol=1e-12)
