"""The robot side: the ROS-free scan stream, and the ROS 2 node itself when rclpy is there."""

from __future__ import annotations

import ast
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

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


@pytest.fixture(scope="module")
def hmm_model(building: ScanSet) -> PlaceClassifier:
    """A model whose transitions follow the metres driven (so the steps matter)."""
    clf = PlaceClassifier("hmm", params={"cv": 2}, random_state=0)
    return clf.fit(building.by_run(building.run_names[0]))


def test_stream_with_odometry_poses_equals_the_batch_posterior(
    hmm_model: PlaceClassifier, test_run: ScanSet
) -> None:
    """Poses in, the metres between them as the batch path takes them from the log's poses;
    without poses the steps come from time x speed and the posteriors differ."""
    stream = ScanStream(hmm_model, reset_gap=1e9)
    lay = test_run.layout
    stamps = np.asarray(test_run.timestamps)
    est = [
        stream.update(float(t), r, angle_min=lay.angle_min, angle_increment=lay.angle_increment,
                      pose=p)
        for t, r, p in zip(stamps, np.asarray(test_run.ranges), np.asarray(test_run.poses),
                           strict=True)
    ]  # fmt: skip
    want = hmm_model.predict_proba(test_run)
    np.testing.assert_allclose([e.posterior for e in est], want, atol=1e-9)
    assert [e.step_source for e in est[:2]] == ["none", "pose"]
    blind = _feed(ScanStream(hmm_model, reset_gap=1e9), test_run, stamps)
    assert np.abs(blind - want).max() > 1e-3  # the steps matter for this model


def test_stream_with_a_lag_gives_each_scan_its_lagged_posterior_once(
    hmm_model: PlaceClassifier, test_run: ScanSet
) -> None:
    """lag_m: every scan's fixed-lag posterior comes out once, with its own stamp, in the order
    of the scans, equal to the batch fixed-lag posterior; a new run flushes the pending ones."""
    stream = ScanStream(hmm_model, reset_gap=1e9, lag_m=2.0)
    lay = test_run.layout
    stamps = np.asarray(test_run.timestamps)
    got: dict[float, np.ndarray] = {}
    order: list[float] = []
    for t, r, p in zip(stamps, np.asarray(test_run.ranges), np.asarray(test_run.poses),
                       strict=True):  # fmt: skip
        est = stream.update(float(t), r, angle_min=lay.angle_min,
                            angle_increment=lay.angle_increment, pose=p)  # fmt: skip
        for lagged in est.lagged:
            assert lagged.stamp not in got and lagged.ahead_m >= 0
            got[lagged.stamp] = lagged.posterior
            order.append(lagged.stamp)
    # the next run's first scan flushes the rest of this one
    last = stream.update(float(stamps[-1]) + 1e10, np.asarray(test_run.ranges)[0],
                         angle_min=lay.angle_min, angle_increment=lay.angle_increment)  # fmt: skip
    assert last.reset
    for lagged in last.lagged:
        got[lagged.stamp] = lagged.posterior
        order.append(lagged.stamp)
    assert order == sorted(order) and len(got) == len(test_run)
    want = hmm_model.predict_proba(test_run, lag_m=2.0)
    np.testing.assert_allclose([got[float(t)] for t in stamps], want, atol=1e-9)
    assert np.abs(want - hmm_model.predict_proba(test_run)).max() > 1e-3  # the lag matters
    with pytest.raises(ClassifierError, match="lag_m"):
        ScanStream(hmm_model, lag_m=-1.0)


def test_pose_history_interpolates_as_the_bag_reader() -> None:
    from placelab.io._records import interpolate_poses
    from placelab.ros.poses import PoseHistory

    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.01, 0.3, 60))
    poses = np.column_stack([np.cumsum(rng.normal(size=60)), np.cumsum(rng.normal(size=60)),
                             np.cumsum(rng.normal(0, 1.5, 60))])  # fmt: skip
    hist = PoseHistory(hold=0.0)
    for ti, p in zip(t, poses, strict=True):
        hist.add(float(ti), *p)
    q = np.concatenate([rng.uniform(t[0] - 1, t[-1], 200), t])
    got = np.array([hist.at(float(x)) for x in q])
    want = interpolate_poses(t, poses, q, max_gap=1.0)
    np.testing.assert_allclose(got, want, atol=1e-12)  # NaN where the reader has none too
    held = PoseHistory(hold=0.2)
    held.add(1.0, 1.0, 2.0, 0.5)
    np.testing.assert_array_equal(held.at(1.1), [1.0, 2.0, 0.5])
    assert np.isnan(held.at(1.3)).all() and np.isnan(held.at(0.9)).all()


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


# ---------------------------------------------------------------------------- the rclpy node


def _rclpy() -> Any:
    return pytest.importorskip("rclpy", reason="the ROS 2 extra (placelab[ros]) is not installed")


@contextmanager
def _running(model: PlaceClassifier, params: list[str]) -> Iterator[tuple[Any, Any]]:
    """The node (in-process, with ``model``) and a peer node, spun by one executor thread."""
    rclpy = _rclpy()
    from rclpy.executors import SingleThreadedExecutor

    from placelab.ros import make_node

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    args = ["--ros-args", "-p", "scan_topic:=test_scan", "-p", "reset_gap:=1000.0"]
    for p in params:
        args += ["-p", p]
    rclpy.init(args=args)
    ex = SingleThreadedExecutor()
    try:
        node = make_node(model, name="placelab_test")
        peer = rclpy.create_node("placelab_test_peer")
        ex.add_node(node)
        ex.add_node(peer)
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        try:
            yield node, peer
        finally:
            ex.shutdown()
            spin.join(timeout=5)
    finally:
        rclpy.shutdown()


def _wait(pred: Any, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.02)


def _scan_msg(scans: ScanSet, i: int) -> Any:
    from sensor_msgs.msg import LaserScan

    lay = scans.layout
    t = float(np.asarray(scans.timestamps)[i])
    msg = LaserScan()
    msg.header.stamp.sec = math.floor(t)
    msg.header.stamp.nanosec = round((t - math.floor(t)) * 1e9)
    msg.header.frame_id = "laser"
    msg.angle_min = float(lay.angle_min)
    msg.angle_increment = float(lay.angle_increment)
    msg.angle_max = float(lay.angle_min + (lay.n_beams - 1) * lay.angle_increment)
    msg.range_min = float(scans.range_min)
    msg.range_max = float(scans.range_max)
    msg.ranges = np.asarray(scans.ranges, dtype=np.float32)[i].tolist()
    return msg


def _odom_msg(stamp: Any, pose: np.ndarray) -> Any:
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = "odom"
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x = float(pose[0])
    msg.pose.pose.position.y = float(pose[1])
    msg.pose.pose.orientation.z = math.sin(float(pose[2]) / 2)
    msg.pose.pose.orientation.w = math.cos(float(pose[2]) / 2)
    return msg


def _play(node: Any, peer: Any, scans: ScanSet, n: int, *, odometry: bool) -> list[Any]:
    """Send the first ``n`` scans (each after its odometry message) and collect the
    posteriors the node publishes."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Float32MultiArray

    posts: list[Any] = []
    peer.create_subscription(Float32MultiArray, "place/posterior", posts.append, 1000)
    pub = peer.create_publisher(LaserScan, "test_scan", 1000)
    odom = peer.create_publisher(Odometry, "odom", 1000)
    _wait(lambda: pub.get_subscription_count() > 0 and odom.get_subscription_count() > 0, 10)
    poses = np.asarray(scans.poses)
    for i in range(n):
        msg = _scan_msg(scans, i)
        if odometry:
            odom.publish(_odom_msg(msg.header.stamp, poses[i]))
            time.sleep(0.005)
        pub.publish(msg)
        time.sleep(0.01)  # keep order through the middleware
    _wait(lambda: len(posts) >= n)
    return posts


def test_node_publishes_label_and_posterior(model: PlaceClassifier, test_run: ScanSet) -> None:
    """The real node in rclpy: a publisher sends the run as LaserScan messages, the node's
    labels and posteriors come back on its topics and equal the batch result."""
    _rclpy()
    from std_msgs.msg import String

    n = min(len(test_run), 40)
    with _running(model, ["odom_topic:=''"]) as (node, peer):
        labels: list[str] = []
        peer.create_subscription(String, "place/label", lambda m: labels.append(m.data), 100)
        posts = _play(node, peer, test_run, n, odometry=False)
        _wait(lambda: len(labels) >= n)
    assert len(labels) == len(posts) == n
    names = posts[0].layout.dim[0].label.split(CLASS_SEPARATOR)
    assert names == model.classes_.tolist()
    # LaserScan carries float32 ranges: the batch side gets the same rounded ranges (a range
    # next to the model's range cap can fall on the other side of it once rounded)
    run = test_run.select(np.arange(n))
    wire = run.with_ranges(np.asarray(run.ranges, dtype=np.float32).astype(np.float64))
    want = model.predict_proba(wire)
    got = np.array([p.data for p in posts], dtype=float)
    np.testing.assert_allclose(got, want, atol=1e-5)  # float32 probabilities on the wire
    assert labels == model.decide(want).tolist()


def test_node_publishes_lagged_posteriors_with_their_scans_stamps(
    hmm_model: PlaceClassifier, test_run: ScanSet
) -> None:
    """lag > 0: the lagged topics carry each scan's fixed-lag posterior (equal to the batch
    one), each with the stamp of its own scan; the immediate posterior carries its stamp too."""
    _rclpy()
    from std_msgs.msg import Float32MultiArray, String

    n = min(len(test_run), 40)
    run = test_run.select(np.arange(n))
    with _running(hmm_model, ["lag:=1.0"]) as (node, peer):
        lagged: list[Any] = []
        labels: list[str] = []
        peer.create_subscription(Float32MultiArray, "place/posterior_lagged", lagged.append, 1000)
        peer.create_subscription(
            String, "place/label_lagged", lambda m: labels.append(m.data), 1000
        )
        posts = _play(node, peer, run, n, odometry=True)
        _wait(lambda: len(lagged) >= 1)
        time.sleep(0.5)

    def stamp_of(m: Any) -> str:
        return m.layout.dim[1].label

    stamps = [_scan_msg(run, i).header.stamp for i in range(n)]
    want_stamps = [f"stamp:{s.sec}.{s.nanosec:09d}" for s in stamps]
    assert [stamp_of(p) for p in posts] == want_stamps
    # the scans of the last metre are still waiting for their lag when the test stops
    assert 0 < len(lagged) < n and len(labels) == len(lagged)
    assert [stamp_of(m) for m in lagged] == want_stamps[: len(lagged)]
    want = hmm_model.predict_proba(run, lag_m=1.0)[: len(lagged)]
    np.testing.assert_allclose(np.array([m.data for m in lagged]), want, atol=1e-5)
    assert labels == hmm_model.decide(want).tolist()


def _write_bag(path: Path, scans: ScanSet) -> Path:
    """A ROS 2 bag of ``scans``: /scan (LaserScan) and /odom (Odometry at each scan's stamp)."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    lay = scans.layout
    with Writer(path, version=9) as w:
        cs = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        co = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        for t, r, p in zip(np.asarray(scans.timestamps), np.asarray(scans.ranges),
                           np.asarray(scans.poses), strict=True):  # fmt: skip
            sec = math.floor(t)
            stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9))
            hdr = T["std_msgs/msg/Header"](stamp=stamp, frame_id="laser")
            scan = T["sensor_msgs/msg/LaserScan"](
                header=hdr, angle_min=lay.angle_min,
                angle_max=lay.angle_min + (lay.n_beams - 1) * lay.angle_increment,
                angle_increment=lay.angle_increment, time_increment=0.0, scan_time=0.1,
                range_min=scans.range_min, range_max=scans.range_max,
                ranges=np.asarray(r, dtype=np.float32), intensities=np.zeros(0, np.float32),
            )  # fmt: skip
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(p[2] / 2), w=math.cos(p[2] / 2)
                ),
            )
            v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            odom = T["nav_msgs/msg/Odometry"](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="odom"),
                child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v),
                    covariance=np.zeros(36),
                ),
            )
            ns = round(t * 1e9)
            w.write(co, ns, ts.serialize_cdr(odom, co.msgtype))
            w.write(cs, ns + 1, ts.serialize_cdr(scan, cs.msgtype))
    return path


def test_node_with_odometry_equals_placelab_classify_on_the_bag(
    hmm_model: PlaceClassifier, test_run: ScanSet, tmp_path: Path
) -> None:
    """Odometry in: the node's posteriors equal those of ``placelab classify`` on a ROS 2 bag
    of the same scans and odometry (a model whose transitions follow the metres driven)."""
    _rclpy()
    from placelab.cli.app import main as placelab

    n = min(len(test_run), 60)
    run = test_run.select(np.arange(n))
    bag = _write_bag(tmp_path / "bag", run)
    model_path = hmm_model.save(tmp_path / "m.skops")
    out = tmp_path / "pred.csv"
    assert placelab(["classify", str(bag), "--model", str(model_path), "-o", str(out)]) == 0
    import csv

    with out.open() as f:
        rows = list(csv.DictReader(f))
    want = np.array([[float(r[f"p_{c}"]) for c in hmm_model.classes_] for r in rows])
    with _running(hmm_model, []) as (node, peer):
        posts = _play(node, peer, run, n, odometry=True)
        sources = node.step_source
    got = np.array([p.data for p in posts], dtype=float)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, atol=1e-5)  # float32 on the wire
    assert sources == "pose"
    # without odometry the same scans are filtered by time x speed: not what classify says
    with _running(hmm_model, ["odom_topic:=''"]) as (node, peer):
        blind = np.array([p.data for p in _play(node, peer, run, n, odometry=False)])
    assert np.abs(blind - want).max() > 1e-3


def test_node_publishes_a_latched_semantic_map_and_diagnostics(
    hmm_model: PlaceClassifier, test_run: ScanSet
) -> None:
    """With odometry poses: one OccupancyGrid per class equal to the library's map of the
    same poses and posteriors, received by a subscriber that comes after it was published
    (transient-local), and a DiagnosticArray with the rate, latency and model."""
    _rclpy()
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import OccupancyGrid
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from placelab.mapping import SemanticMapAccumulator

    n = min(len(test_run), 40)
    run = test_run.select(np.arange(n))
    with _running(hmm_model, ["map_rate:=20.0", "diagnostics_rate:=10.0"]) as (node, peer):
        diags: list[Any] = []
        peer.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
        posts = _play(node, peer, run, n, odometry=True)
        _wait(lambda: node.map is not None and node.map.n_scans == n)
        time.sleep(0.2)  # one more map period after the last scan
        grids: dict[str, Any] = {}
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)  # fmt: skip
        for c in hmm_model.classes_:  # late subscribers
            peer.create_subscription(
                OccupancyGrid, f"place/map/{c}", lambda m, c=c: grids.__setitem__(c, m), latched
            )
        _wait(lambda: len(grids) == len(hmm_model.classes_) and len(diags) > 0, 10)
        values = {kv.key: kv.value for kv in diags[-1].status[0].values}
    acc = SemanticMapAccumulator(list(hmm_model.classes_))
    acc.add_many(np.asarray(run.poses), np.array([p.data for p in posts], dtype=np.float32))
    want = acc.snapshot()
    for k, c in enumerate(hmm_model.classes_):
        g = grids[c]
        assert (g.info.height, g.info.width) == want.shape
        assert g.header.frame_id == "odom"
        np.testing.assert_allclose([g.info.origin.position.x, g.info.origin.position.y],
                                   want.origin)  # fmt: skip
        cells = np.asarray(g.data, dtype=np.int64).reshape(want.shape)
        expect = np.where(want.weight > 0, np.rint(100 * want.belief[k]), -1)
        assert np.abs(cells - expect).max() <= 1  # float32 posteriors on the wire
        assert (cells >= 0).sum() == (want.weight > 0).sum()
    assert values["model"] == "hmm" and values["step source"] == "pose"
    assert values["scans"] == str(n) and float(values["latency median (ms)"] or 0) > 0
    assert "scan rate (Hz)" in values and values["errors"] == "0"


def test_a_scan_of_another_layout_gets_an_error_that_says_what_to_do(
    model: PlaceClassifier, test_run: ScanSet
) -> None:
    stream = ScanStream(model)
    lay = test_run.layout
    with pytest.raises(ClassifierError) as info:
        stream.update(0.0, np.ones(lay.n_beams + 9), angle_min=-1.5, angle_increment=0.01)
    msg = str(info.value)
    assert lay.describe() in msg and "placelab simulate --angle-min" in msg
    assert f"--beams {lay.n_beams + 9}" in msg and "placelab train" in msg


# ------------------------------------------------------------------ the node as a ROS tool


def _node_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "placelab.ros", *args]


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_prints_every_parameter(flag: str) -> None:
    from placelab.ros import PARAMETERS

    res = subprocess.run(_node_cmd(flag), capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    for p in PARAMETERS:
        assert f"  {p.name} " in res.stdout
    assert "--params-file" in res.stdout and "placelab.launch.py" in res.stdout
    assert res.stderr == ""


def test_the_packaged_parameters_file_and_launch_file_match_the_node() -> None:
    import yaml

    from placelab.ros import NODE_NAME, PARAMETERS, share_path

    doc = yaml.safe_load(share_path("placelab.yaml").read_text())
    assert doc[NODE_NAME]["ros__parameters"] == {p.name: p.default for p in PARAMETERS}
    launch = share_path("placelab.launch.py")
    tree = ast.parse(launch.read_text())
    (args,) = [
        n.value for n in ast.walk(tree)
        if isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "ARGUMENTS" for t in n.targets)
    ]  # fmt: skip
    names = {p.name for p in PARAMETERS}
    assert {ast.literal_eval(k) for k in args.keys} <= names  # type: ignore[attr-defined]
    assert "placelab-ros-node" in launch.read_text() and "--params-file" in launch.read_text()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_stop_the_node_cleanly_within_2_s(
    model: PlaceClassifier, tmp_path: Path, sig: signal.Signals
) -> None:
    """The real entry point with the packaged parameters file: a signal stops it within 2 s,
    exit status 0, no traceback."""
    _rclpy()
    from placelab.ros import share_path

    path = model.save(tmp_path / "m.skops")
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_LOCALHOST_ONLY": "1"}
    proc = subprocess.Popen(
        _node_cmd("--ros-args", "--params-file", str(share_path("placelab.yaml")),
                  "-p", f"model:={path}", "-p", "scan_topic:=sig_test_scan"),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )  # fmt: skip
    assert proc.stdout is not None
    lines: list[str] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if "classifying" in line:
            break
    assert any("classifying" in line for line in lines), "".join(lines)
    t0 = time.monotonic()
    proc.send_signal(sig)
    try:
        rest, _ = proc.communicate(timeout=10)
    finally:
        proc.kill()
    took = time.monotonic() - t0
    out = "".join(lines) + rest
    assert proc.returncode == 0, out
    assert took < 2.0, f"took {took:.2f} s"
    assert "Traceback" not in out and "Exception" not in out


def test_without_a_model_the_node_waits_for_a_scan_to_choose_a_ready_one() -> None:
    """No ``model`` parameter: the node starts, says it will choose a ready model by the
    first scan's layout (tests/test_ros_ready_align.py feeds it scans), and stops cleanly."""
    _rclpy()
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_LOCALHOST_ONLY": "1"}
    proc = subprocess.Popen(
        _node_cmd("--ros-args", "-p", "scan_topic:=no_model_scan"),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )  # fmt: skip
    assert proc.stdout is not None
    lines: list[str] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if "no model parameter" in line:
            break
    proc.send_signal(signal.SIGINT)
    try:
        rest, _ = proc.communicate(timeout=10)
    finally:
        proc.kill()
    out = "".join(lines) + rest
    assert "a ready model is chosen by the first scan's beam layout" in out, out
    assert proc.returncode == 0, out


def test_node_with_a_class_set_equals_placelab_classify_with_it_on_the_bag(
    hmm_model: PlaceClassifier, test_run: ScanSet, tmp_path: Path
) -> None:
    """``classes``: the node classifies with the given classes only, and its posteriors equal
    those of ``placelab classify --classes`` on a bag of the same scans and odometry."""
    _rclpy()
    import csv

    from placelab.cli.app import main as placelab

    keep = [c for c in hmm_model.classes_.tolist() if c != "doorway"]
    assert len(keep) >= 2 and len(keep) < len(hmm_model.classes_)
    n = min(len(test_run), 40)
    run = test_run.select(np.arange(n))
    bag = _write_bag(tmp_path / "bag", run)
    model_path = hmm_model.save(tmp_path / "m.skops")
    out = tmp_path / "pred.csv"
    args = ["classify", str(bag), "--model", str(model_path), "-o", str(out)]
    assert placelab([*args, "--classes", ",".join(keep)]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    want = np.array([[float(r[f"p_{c}"]) for c in sorted(keep)] for r in rows])
    with _running(hmm_model, [f"classes:={','.join(keep)}"]) as (node, peer):
        posts = _play(node, peer, run, n, odometry=True)
    assert posts[0].layout.dim[0].label.split(CLASS_SEPARATOR) == sorted(keep)
    got = np.array([p.data for p in posts], dtype=float)
    np.testing.assert_allclose(got, want, atol=1e-5)


@pytest.mark.parametrize("value", ["auto", "corridor,all"])
def test_a_whole_log_class_choice_is_refused_by_the_node(value: str) -> None:
    _rclpy()
    res = subprocess.run(
        _node_cmd("--ros-args", "-p", f"classes:={value}"), capture_output=True, text=True,
        timeout=120,
    )  # fmt: skip
    assert res.returncode == 2
    assert "parameter 'classes'" in res.stderr and "one scan at a time" in res.stderr


def test_a_bad_align_parameter_says_what_it_takes() -> None:
    _rclpy()
    res = subprocess.run(
        _node_cmd("--ros-args", "-p", "align:=coral"), capture_output=True, text=True,
        timeout=120,
    )  # fmt: skip
    assert res.returncode == 2
    assert "parameter 'align'" in res.stderr and "standardise" in res.stderr


def test_stream_with_an_svm_budget_uses_the_reduced_set(
    model: PlaceClassifier, test_run: ScanSet
) -> None:
    from placelab.models import reduced_set

    stamps = np.arange(len(test_run), dtype=float)
    exact = _feed(ScanStream(model, reset_gap=1e9), test_run, stamps)
    small = _feed(ScanStream(model, reset_gap=1e9, svm_budget=8), test_run, stamps)
    with reduced_set(8):
        want = model.predict_proba(test_run)
    np.testing.assert_allclose(small, want, atol=1e-9)
    assert np.abs(small - exact).max() > 1e-6
    with pytest.raises(ClassifierError, match="svm_budget"):
        ScanStream(model, svm_budget=0)
