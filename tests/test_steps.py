"""Metres driven between scans: from the poses, or from the times and the training speed when
an input has no poses (a bag without odometry, the ROS node)."""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import ModelInfo, PlaceClassifier, known_steps
from placelab.ros import ScanStream
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def data() -> tuple[ScanSet, ScanSet]:
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b")
    return s.by_run(s.run_names[0]), s.by_run(s.run_names[1])


@pytest.fixture(scope="module")
def hmm(data: tuple[ScanSet, ScanSet]) -> PlaceClassifier:
    return PlaceClassifier("hmm", params={"cv": 2}, random_state=0).fit(data[0])


def _without_poses(s: ScanSet, slower: float = 1.0) -> ScanSet:
    """``s`` without poses, its scans ``slower`` times further apart in time."""
    t = np.asarray(s.timestamps)
    return ScanSet(
        np.asarray(s.ranges), s.layout, range_min=s.range_min, range_max=s.range_max,
        timestamps=t[0] + (t - t[0]) * slower, labels=s.labels, class_names=s.class_names,
        runs=s.runs,
    )  # fmt: skip


def _streamed(clf: PlaceClassifier, scans: ScanSet) -> np.ndarray:
    """Posteriors (M, K) of ``scans`` fed one by one to a ScanStream, by their stamps only."""
    stream, lay = ScanStream(clf, reset_gap=1e9), scans.layout
    return np.array([
        stream.update(float(t), r, angle_min=lay.angle_min,
                      angle_increment=lay.angle_increment).posterior
        for t, r in zip(np.asarray(scans.timestamps), np.asarray(scans.ranges), strict=True)
    ])  # fmt: skip


def test_the_training_speed_is_stored_and_read_back(
    hmm: PlaceClassifier, data: tuple[ScanSet, ScanSet], tmp_path: Path
) -> None:
    train = data[0]
    steps, dt = train.steps(), np.diff(np.asarray(train.timestamps))
    want = np.nansum(steps[1:]) / dt[np.isfinite(steps[1:])].sum()
    assert hmm.metadata.speed == pytest.approx(want)
    assert 0.05 < hmm.metadata.speed < 3.0  # a walking-pace robot, m/s
    back = PlaceClassifier.load(hmm.save(tmp_path / "m.skops"))
    assert back.metadata.speed == hmm.metadata.speed
    old = hmm.metadata.to_dict()
    del old["speed"]  # a file written before the field existed
    assert ModelInfo.from_dict(old).speed is None


def test_without_poses_the_steps_come_from_the_times(
    hmm: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    test = data[1]
    bare = _without_poses(test)
    assert known_steps(bare) is None
    got = known_steps(bare, 0.5)
    assert got is not None and np.isnan(got[0])
    np.testing.assert_allclose(got[1:], np.diff(np.asarray(test.timestamps)) * 0.5)
    # the classifier uses them: the same as a filter fed time x speed by hand
    est = hmm.estimator_
    speed = hmm.metadata.speed
    by_time = known_steps(bare, speed)
    assert by_time is not None
    X = hmm._features(bare, None)
    want = est.predict_proba(X, runs=np.asarray(bare.runs), steps=by_time)
    np.testing.assert_allclose(hmm.predict_proba(bare), hmm._columns(want, None), atol=1e-12)


def test_the_stream_without_odometry_uses_time_and_speed(
    hmm: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    bare = _without_poses(data[1], slower=5.0)  # a slower logger: 5 training steps per scan
    got = _streamed(hmm, bare)
    np.testing.assert_allclose(got, hmm.predict_proba(bare), atol=1e-9)
    # a model without a stored speed (a file from before) filters at the training rate: one
    # training step per scan, as batch does for an input without poses
    old = copy.copy(hmm)
    old.metadata = replace(hmm.metadata, speed=None)
    per_scan = _streamed(old, bare)
    np.testing.assert_allclose(per_scan, old.predict_proba(bare), atol=1e-9)
    assert not np.allclose(per_scan, got)
