"""The robot side: the ROS-free scan stream, and the ROS 2 node itself when rclpy is there."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

from placelab.classifier import ClassifierError, PlaceClassifier
from placelab.ros import CLASS_SEPARATOR, ScanStream
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")


@pytest.fixture(scope="module")
def model(building: ScanSet) -> PlaceClassifier:
    return PlaceClassifier("dbmm", params={"cv": 2}, random_state=0).fit(
        building.by_run(building.run_names[0])
    )


@pytest.fixture(scope="module")
def test_run(building: ScanSet) -> ScanSet:
    return building.by_run(building.run_names[1])


def _feed(stream: ScanStream, scans: ScanSet, stamps: np.ndarray) -> np.ndarray:
    lay = scans.layout
    return np.array([
        stream.update(float(t), r, angle_min=lay.angle_min,
                      angle_increment=lay.angle_increment).posterior
        for t, r in zip(stamps, np.asarray(scans.ranges), strict=True)
    ])  # fmt: skip


def test_stream_equals_the_batch_posterior(model: PlaceClassifier, test_run: ScanSet) -> None:
    stream = ScanStream(model, reset_gap=1e9)
    got = _feed(stream, test_run, np.arange(len(test_run), dtype=float))
    np.testing.assert_allclose(got, model.predict_proba(test_run), atol=1e-9)
    assert stream.n_scans == len(test_run) and stream.n_resets == 1


def test_stream_with_odometry_steps_equals_the_batch_posterior_of_a_learned_model(
    building: ScanSet, test_run: ScanSet
) -> None:
    clf = PlaceClassifier("hmm", params={"cv": 2}, random_state=0)
    clf.fit(building.by_run(building.run_names[0]))
    assert clf.estimator_.step_length_ is not None  # transitions per metre from the poses
    stream = ScanStream(clf, reset_gap=1e9)
    lay, steps = test_run.layout, test_run.steps()
    got = np.array([
        stream.update(float(t), r, angle_min=lay.angle_min, angle_increment=lay.angle_increment,
                      step=None if np.isnan(d) else float(d)).posterior
        for t, r, d in zip(range(len(test_run)), np.asarray(test_run.ranges), steps, strict=True)
    ])  # fmt: skip
    np.testing.assert_allclose(got, clf.predict_proba(test_run), atol=1e-9)


def test_a_time_gap_or_time_going_back_starts_a_new_run(
    model: PlaceClassifier, test_run: ScanSet
) -> None:
    half = len(test_run) // 2
    stamps = np.arange(len(test_run), dtype=float)
    stamps[half:] += 100.0  # a pause of 100 s
    stream = ScanStream(model, reset_gap=5.0)
    got = _feed(stream, test_run, stamps)
    # the second half is classified as a run of its own, as the batch path would
    second = test_run.select(np.arange(half, len(test_run)))
    np.testing.assert_allclose(got[half:], model.predict_proba(second), atol=1e-9)
    assert stream.n_resets == 2
    _feed(stream, test_run.select(np.arange(3)), np.zeros(3))  # replayed bag: time goes back
    assert stream.n_resets == 3


def test_a_scan_of_another_layout_is_refused_naming_both(
    model: PlaceClassifier, test_run: ScanSet
) -> None:
    stream = ScanStream(model)
    lay = test_run.layout
    with pytest.raises(ClassifierError, match="does not match the model"):
        stream.update(0.0, np.ones(lay.n_beams - 1), angle_min=lay.angle_min,
                      angle_increment=lay.angle_increment)  # fmt: skip
    with pytest.raises(ClassifierError, match="reset_gap"):
        ScanStream(model, reset_gap=0.0)


def test_node_publishes_label_and_posterior(model: PlaceClassifier, test_run: ScanSet) -> None:
    """The real node in rclpy: a publisher sends the run as LaserScan messages, the node's
    labels and posteriors come back on its topics and equal the batch result."""
    rclpy = pytest.importorskip("rclpy", reason="the ROS 2 extra (placelab[ros]) is not installed")
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Float32MultiArray, String

    from placelab.ros import make_node

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    ctx_args = ["--ros-args", "-p", "scan_topic:=test_scan", "-p", "reset_gap:=1000.0"]
    rclpy.init(args=ctx_args)
    try:
        node = make_node(model, name="placelab_test")
        peer = rclpy.create_node("placelab_test_peer")
        labels: list[str] = []
        posts: list[Float32MultiArray] = []
        peer.create_subscription(String, "place/label", lambda m: labels.append(m.data), 100)
        peer.create_subscription(Float32MultiArray, "place/posterior", posts.append, 100)
        pub = peer.create_publisher(LaserScan, "test_scan", 100)
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        ex.add_node(peer)
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        lay = test_run.layout
        n = min(len(test_run), 40)
        for i in range(n):
            msg = LaserScan()
            msg.header.stamp.sec = i
            msg.angle_min = float(lay.angle_min)
            msg.angle_increment = float(lay.angle_increment)
            msg.angle_max = float(lay.angle_min + (lay.n_beams - 1) * lay.angle_increment)
            msg.range_min = float(test_run.range_min)
            msg.range_max = float(test_run.range_max)
            msg.ranges = [float(r) for r in np.asarray(test_run.ranges)[i]]
            pub.publish(msg)
            time.sleep(0.01)  # keep order through the middleware
        deadline = time.monotonic() + 20.0
        while len(posts) < n and time.monotonic() < deadline:
            time.sleep(0.05)
        ex.shutdown()
        spin.join(timeout=5)
    finally:
        rclpy.shutdown()
    assert len(labels) == len(posts) == n
    names = posts[0].layout.dim[0].label.split(CLASS_SEPARATOR)
    assert names == model.classes_.tolist()
    want = model.predict_proba(test_run.select(np.arange(n)))
    got = np.array([p.data for p in posts], dtype=float)
    np.testing.assert_allclose(got, want, atol=1e-5)  # float32 on the wire
    assert labels == model.decide(want).tolist()
