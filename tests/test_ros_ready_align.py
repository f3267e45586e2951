"""The node's stream with running alignment and with a ready model of another layout
(resampled), and the node's ready-model fallback when rclpy is there (docs/ros.md)."""

from __future__ import annotations

import os
import threading
import time
from typing import Any

import numpy as np
import pytest

from placelab.classifier import (
    ClassifierError,
    PlaceClassifier,
    ready_model_for,
    ready_models,
    running_standardise,
)
from placelab.ros import ScanStream
from placelab.scan import BeamLayout, ScanSet


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=7, n_runs=2, scale=0.05, name="b7")


@pytest.fixture(scope="module")
def model(building: ScanSet) -> PlaceClassifier:
    return PlaceClassifier("dbmm-learned", params={"cv": 2}, random_state=0).fit(
        building.by_run(building.run_names[0])
    )


def _feed(stream: ScanStream, scans: ScanSet) -> np.ndarray:
    lay = scans.layout
    return np.array([
        stream.update(float(i), r, angle_min=lay.angle_min, angle_increment=lay.angle_increment,
                      pose=pose, range_min=scans.range_min, range_max=scans.range_max).posterior
        for i, (r, pose) in enumerate(zip(np.asarray(scans.ranges), np.asarray(scans.poses),
                                          strict=True))
    ])  # fmt: skip


def test_stream_with_running_alignment_equals_the_replayed_batch(
    model: PlaceClassifier, building: ScanSet
) -> None:
    run = building.by_run(building.run_names[1])
    stats = model.metadata.feature_stats
    assert stats is not None
    x = running_standardise(model.feature_matrix(run), stats, prior_scans=20)
    want = model.proba_from_features(x, runs=np.asarray(run.runs), steps=run.steps())
    got = _feed(ScanStream(model, reset_gap=1e9, align="standardise", prior_scans=20), run)
    np.testing.assert_allclose(got, want, atol=1e-9)
    plain = _feed(ScanStream(model, reset_gap=1e9), run)
    assert np.abs(got - plain).max() > 1e-4  # the alignment does something
    with pytest.raises(ClassifierError, match="coral"):
        ScanStream(model, align="coral")


def test_stream_with_resample_classifies_another_layout_as_batch_does(
    model: PlaceClassifier, building: ScanSet
) -> None:
    run = building.by_run(building.run_names[1])
    other = BeamLayout(n_beams=121, angle_min=-np.pi / 2, angle_increment=np.pi / 120)
    theirs = run.resample(other)  # what another laser would have seen
    want = model.predict_proba(theirs.resample(model.layout))
    stream = ScanStream(model, reset_gap=1e9, resample=True)
    got = _feed(stream, theirs)
    assert stream.source_layout is not None and stream.source_layout.matches(other)
    np.testing.assert_allclose(got, want, atol=1e-9)
    with pytest.raises(ClassifierError, match="does not match"):
        _feed(ScanStream(model, reset_gap=1e9), theirs)


def _rclpy() -> Any:
    return pytest.importorskip("rclpy", reason="the ROS 2 extra (placelab[ros]) is not installed")


@pytest.mark.slow
def test_node_without_a_model_uses_the_ready_model_of_the_first_scans_layout(
    building: ScanSet,
) -> None:
    """No ``model`` parameter: the node picks the ready model that ``placelab classify``
    picks for the scans' layout, logs it, and publishes that model's posteriors."""
    rclpy = _rclpy()
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Float32MultiArray

    from placelab.ros import CLASS_SEPARATOR, make_node

    if not ready_models():
        pytest.skip("no ready models installed")
    run = building.by_run(building.run_names[1])
    lay = run.layout
    want_clf, note = ready_model_for(lay)
    n = min(len(run), 15)
    # what classify gives for these scans, stamped 1 s apart with no poses (the node has no
    # odometry here: its steps are the seconds between scans times the training speed), in
    # float32 as on the wire
    bare = ScanSet(
        np.asarray(run.ranges, dtype=np.float32)[:n].astype(np.float64), lay,
        range_min=run.range_min, range_max=run.range_max,
        timestamps=np.arange(n, dtype=float),
    )  # fmt: skip
    want = want_clf.predict_proba(bare.resample(want_clf.layout))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    rclpy.init(args=["--ros-args", "-p", "scan_topic:=ready_scan", "-p", "reset_gap:=1000.0",
                     "-p", "odom_topic:=''", "-p", "map_rate:=0.0"])  # fmt: skip
    ex = SingleThreadedExecutor()
    try:
        node = make_node(name="placelab_ready_test")
        assert node.stream is None and node.diagnostics()["scans"] == "0"
        peer = rclpy.create_node("placelab_ready_peer")
        posts: list[Any] = []
        peer.create_subscription(Float32MultiArray, "place/posterior", posts.append, 100)
        pub = peer.create_publisher(LaserScan, "ready_scan", 100)
        ex.add_node(node)
        ex.add_node(peer)
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        try:
            deadline = time.monotonic() + 10
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.02)
            for i in range(n):
                if i == 1:  # the first scan loads the model; the sensor-data QoS would drop
                    deadline = time.monotonic() + 60  # scans sent meanwhile, as on a robot
                    while not posts and time.monotonic() < deadline:
                        time.sleep(0.02)
                msg = LaserScan()
                msg.header.stamp.sec = i
                msg.angle_min = float(lay.angle_min)
                msg.angle_increment = float(lay.angle_increment)
                msg.angle_max = float(lay.angle_min + (lay.n_beams - 1) * lay.angle_increment)
                msg.range_min = float(run.range_min)
                msg.range_max = float(run.range_max)
                msg.ranges = np.asarray(run.ranges, dtype=np.float32)[i].tolist()
                pub.publish(msg)
                time.sleep(0.01)
            deadline = time.monotonic() + 60
            while len(posts) < n and time.monotonic() < deadline:
                time.sleep(0.02)
        finally:
            ex.shutdown()
            spin.join(timeout=5)
    finally:
        rclpy.shutdown()
    assert len(posts) == n
    names = posts[0].layout.dim[0].label.split(CLASS_SEPARATOR)
    assert names == [str(c) for c in want_clf.classes_]
    assert node.model_name == want_clf.model_name
    got = np.array([np.asarray(p.data) for p in posts])
    np.testing.assert_allclose(got, want[:n], atol=1e-5)  # float32 on the wire
    assert node.stream is not None and node.diagnostics()["layout"] == want_clf.layout.describe()
    assert note.startswith("no --model given")
