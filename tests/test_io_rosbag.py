"""ROS 1 / ROS 2 (.db3) / MCAP bags written here with rosbags round-trip to the same scans."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from placelab.io import InputError, detect_format, read_scans
from placelab.io.rosbag import list_topics, read_rosbag

N_SCANS, N_BEAMS = 12, 90
ANGLE_MIN, ANGLE_INC = -math.pi / 2, math.pi / N_BEAMS


def _ranges(k: int) -> np.ndarray:
    r = (1.0 + 0.1 * k + 0.01 * np.arange(N_BEAMS)).astype(np.float32)
    r[3] = np.inf  # REP 117: no return
    r[4] = -np.inf  # too close
    r[5] = np.nan  # invalid
    return r


def _scan_time(k: int) -> float:
    return 100.0 + 0.2 * k


def _odom_pose(t: float) -> tuple[float, float, float]:
    return (0.5 * (t - 100.0), 0.1 * (t - 100.0), 0.05 * (t - 100.0))


def _time(ts, t: float):
    sec = math.floor(t)
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9))


def _header(ts, t: float, frame: str, ros1: bool):
    kw = {"seq": 0} if ros1 else {}
    return ts.types["std_msgs/msg/Header"](stamp=_time(ts, t), frame_id=frame, **kw)


def _scan_msg(ts, k: int, ros1: bool, n_beams: int = N_BEAMS, t: float | None = None):
    r = _ranges(k)[:n_beams] if n_beams <= N_BEAMS else np.ones(n_beams, np.float32)
    return ts.types["sensor_msgs/msg/LaserScan"](
        header=_header(ts, _scan_time(k) if t is None else t, "laser", ros1),
        angle_min=ANGLE_MIN,
        angle_max=ANGLE_MIN + (n_beams - 1) * ANGLE_INC,
        angle_increment=ANGLE_INC,
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.05,
        range_max=30.0,
        ranges=r,
        intensities=np.zeros(0, np.float32),
    )


def _quat(ts, yaw: float):
    return ts.types["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
    )


def _odom_msg(ts, t: float, ros1: bool):
    x, y, yaw = _odom_pose(t)
    T = ts.types
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=_quat(ts, yaw)
    )
    twist = T["geometry_msgs/msg/Twist"](
        linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
    )
    return T["nav_msgs/msg/Odometry"](
        header=_header(ts, t, "odom", ros1),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def _tf_msg(ts, t: float, parent: str, child: str, xyt: tuple[float, float, float]):
    T = ts.types
    tr = T["geometry_msgs/msg/TransformStamped"](
        header=_header(ts, t, parent, False),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=xyt[0], y=xyt[1], z=0.0),
            rotation=_quat(ts, xyt[2]),
        ),
    )
    return T["tf2_msgs/msg/TFMessage"](transforms=[tr])


def _odom_times() -> np.ndarray:
    return np.arange(99.95, 102.6, 0.05)


def write_ros1(
    path: Path,
    *,
    odom: bool = True,
    bad_layout_at: int | None = None,
    times: list[float] | None = None,
) -> Path:
    """A ROS 1 bag of LaserScans on /scan (at ``times``, default ``_scan_time(k)``) + /odom."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    times = times if times is not None else [_scan_time(k) for k in range(N_SCANS)]
    with Writer1(path) as w:
        cs = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        co = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts) if odom else None
        events = [(t, "scan", k) for k, t in enumerate(times)]
        if co is not None:
            events += [(t, "odom", 0) for t in _odom_times()]
        for t, kind, k in sorted(events):
            if kind == "scan":
                n = N_BEAMS + 1 if k == bad_layout_at else N_BEAMS
                msg = ts.serialize_ros1(_scan_msg(ts, k, True, n, t), "sensor_msgs/msg/LaserScan")
                w.write(cs, round(t * 1e9), msg)
            else:
                msg = ts.serialize_ros1(_odom_msg(ts, t, True), "nav_msgs/msg/Odometry")
                w.write(co, round(t * 1e9), msg)
    return path


def write_ros2(path: Path, storage: StoragePlugin, *, tf: bool = False) -> Path:
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Writer2(path, version=9, storage_plugin=storage) as w:
        cs = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        if tf:
            ct = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts)
        else:
            co = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        w.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
        events = [(_scan_time(k), "scan", k) for k in range(N_SCANS)]
        events += [(t, "pose", 0) for t in _odom_times()]
        for t, kind, k in sorted(events):
            ns = round(t * 1e9)
            if kind == "scan":
                w.write(cs, ns, ts.serialize_cdr(_scan_msg(ts, k, False), cs.msgtype))
            elif tf:  # odom -> base_link moves, base_link -> laser is a fixed offset
                w.write(
                    ct,
                    ns,
                    ts.serialize_cdr(
                        _tf_msg(ts, t, "odom", "base_link", _odom_pose(t)), ct.msgtype
                    ),
                )
                w.write(
                    ct,
                    ns,
                    ts.serialize_cdr(
                        _tf_msg(ts, t, "base_link", "laser", (0.2, 0.0, 0.0)), ct.msgtype
                    ),
                )
            else:
                w.write(co, ns, ts.serialize_cdr(_odom_msg(ts, t, False), co.msgtype))
    return path


def _check_round_trip(scans, *, laser_offset: float = 0.0) -> None:
    assert len(scans) == N_SCANS and scans.n_beams == N_BEAMS
    expected = np.stack([_ranges(k).astype(np.float64) for k in range(N_SCANS)])
    np.testing.assert_array_equal(scans.ranges, expected)  # inf, -inf, NaN pass through
    assert np.isposinf(scans.ranges[:, 3]).all() and np.isneginf(scans.ranges[:, 4]).all()
    np.testing.assert_allclose(scans.timestamps, [_scan_time(k) for k in range(N_SCANS)])
    assert scans.layout.angle_min == pytest.approx(ANGLE_MIN)
    assert scans.layout.angle_increment == pytest.approx(ANGLE_INC, rel=1e-6)
    assert (scans.range_min, scans.range_max) == pytest.approx((0.05, 30.0))
    want = np.array([_odom_pose(_scan_time(k)) for k in range(N_SCANS)])
    want[:, 0] += laser_offset * np.cos(want[:, 2])
    want[:, 1] += laser_offset * np.sin(want[:, 2])
    np.testing.assert_allclose(scans.poses, want, atol=1e-6)


def test_ros1_round_trip(tmp_path: Path) -> None:
    p = write_ros1(tmp_path / "run.bag")
    assert detect_format(p) == "ros1"
    scans = read_scans(p)
    _check_round_trip(scans)
    assert scans.meta["topic"] == "/scan" and scans.meta["format"] == "ros1"
    assert "/odom" in scans.meta["pose_source"]


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_ros2_round_trip_folder_and_bare_file(tmp_path: Path, storage: StoragePlugin) -> None:
    folder = write_ros2(tmp_path / "bag2", storage)
    assert detect_format(folder) == "ros2"
    _check_round_trip(read_scans(folder))
    suffix = ".db3" if storage == StoragePlugin.SQLITE3 else ".mcap"
    (bare,) = folder.glob(f"*{suffix}")
    assert detect_format(bare) == "ros2"
    _check_round_trip(read_scans(bare))


def test_poses_from_tf_chain(tmp_path: Path) -> None:
    folder = write_ros2(tmp_path / "tfbag", StoragePlugin.SQLITE3, tf=True)
    scans = read_rosbag(folder)
    assert scans.meta["pose_source"].startswith("/tf: laser")
    _check_round_trip(scans, laser_offset=0.2)


def test_topics_listed_and_missing_topic(tmp_path: Path) -> None:
    folder = write_ros2(tmp_path / "bag2", StoragePlugin.SQLITE3)
    topics = list_topics(folder)
    assert [t[:2] for t in topics] == [
        ("/chatter", "std_msgs/msg/String"),
        ("/odom", "nav_msgs/msg/Odometry"),
        ("/scan", "sensor_msgs/msg/LaserScan"),
    ]
    assert topics[2][2] == N_SCANS
    with pytest.raises(InputError, match=r"no topic '/front_scan'.*/scan \(sensor_msgs"):
        read_rosbag(folder, topic="/front_scan")
    with pytest.raises(InputError, match="carries std_msgs/msg/String"):
        read_rosbag(folder, topic="/chatter")
    no_scans = tmp_path / "none.bag"
    ts = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(no_scans) as w:
        c = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        w.write(c, 1, ts.serialize_ros1(_odom_msg(ts, 1.0, True), c.msgtype))
    with pytest.raises(InputError, match="no sensor_msgs/msg/LaserScan topic; its topics: /odom"):
        read_rosbag(no_scans)


def test_layout_change_and_skip_bad(tmp_path: Path) -> None:
    p = write_ros1(tmp_path / "bad.bag", odom=False, bad_layout_at=4)
    with pytest.raises(InputError, match="message 4: beam layout 91 beams") as info:
        read_rosbag(p)
    assert info.value.index == 4
    scans = read_rosbag(p, skip_bad=True)
    assert len(scans) == N_SCANS - 1 and scans.poses is None
    assert scans.meta["skipped"][0]["index"] == 4 and scans.meta["n_skipped"] == 1


def test_broken_bag_files(tmp_path: Path) -> None:
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V2.0\nnot really")
    with pytest.raises(InputError, match=r"cannot open as a ROS 1 \.bag"):
        read_scans(junk)
    with pytest.raises(InputError, match="no such file"):
        read_scans(tmp_path / "missing.mcap")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(InputError, match="cannot open"):
        read_scans(empty)


def test_damaged_bag_bytes_raise_only_input_error(tmp_path: Path) -> None:
    data = bytearray(write_ros1(tmp_path / "a.bag", odom=False).read_bytes())
    rng = np.random.default_rng(0)
    outcomes = set()
    for trial in range(40):
        broken = bytearray(data)
        pos = int(rng.integers(200, len(broken) - 200))
        broken[pos : pos + 8] = rng.integers(0, 256, 8).astype(np.uint8).tobytes()
        p = tmp_path / f"broken{trial}.bag"
        p.write_bytes(bytes(broken))
        try:
            read_rosbag(p, skip_bad=True)
            outcomes.add("read")
        except InputError:
            outcomes.add("error")
    assert "error" in outcomes  # some damage is caught, none escapes as another exception


# ----------------------------------------------------------------- issue 12 regressions
def write_scan_bag(path: Path, specs: list[dict]) -> Path:
    """A ROS 1 bag with one LaserScan per spec on /scan, at t = 10 + 0.1 k s.

    A spec may set ``n`` (beams), ``angle_min``, ``angle_increment``, ``range_min``,
    ``range_max`` and ``ranges`` (default: 1 + k/100 + beam/1000 m); ``raw`` = bytes written
    as the message instead (an undecodable message).
    """
    ts = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(path) as w:
        c = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        for k, spec in enumerate(specs):
            t = 10.0 + 0.1 * k
            if "raw" in spec:
                w.write(c, round(t * 1e9), spec["raw"])
                continue
            n = spec.get("n", 90)
            inc = spec.get("angle_increment", math.pi / 90)
            a0 = spec.get("angle_min", -math.pi / 2)
            ranges = spec.get("ranges", 1.0 + k / 100 + np.arange(n) / 1000)
            msg = ts.types["sensor_msgs/msg/LaserScan"](
                header=_header(ts, t, "laser", True),
                angle_min=a0,
                angle_max=a0 + (n - 1) * inc,
                angle_increment=inc,
                time_increment=0.0,
                scan_time=0.1,
                range_min=spec.get("range_min", 0.05),
                range_max=spec.get("range_max", 30.0),
                ranges=np.asarray(ranges, np.float32),
                intensities=np.zeros(0, np.float32),
            )
            w.write(c, round(t * 1e9), ts.serialize_ros1(msg, c.msgtype))
    return path


def test_bag_layout_is_float32_and_matches_the_float64_layout(tmp_path: Path) -> None:
    from placelab.scan import BeamLayout

    spec = {"n": 720, "angle_min": -math.pi, "angle_increment": 2 * math.pi / 720}
    p = write_scan_bag(tmp_path / "f32.bag", [spec] * 3)
    scans = read_rosbag(p)
    want = BeamLayout.from_fov(360.0, 720)
    assert abs(scans.layout.angle_min - want.angle_min) > 1e-9  # float32 in the message
    assert scans.layout.matches(want) and scans.layout.mismatch(want) is None


def test_bag_keeps_the_majority_layout_when_the_first_message_is_odd(tmp_path: Path) -> None:
    p = write_scan_bag(tmp_path / "odd-first.bag", [{"n": 91}] + [{}] * 19)
    with pytest.raises(InputError, match="message 1: beam layout 90 beams"):
        read_rosbag(p)
    scans = read_rosbag(p, skip_bad=True)
    assert len(scans) == 19 and scans.n_beams == 90
    assert [d["index"] for d in scans.meta["skipped"]] == [0]
    np.testing.assert_array_equal(scans.record_index, np.arange(1, 20))
    np.testing.assert_allclose(scans.timestamps, 10.0 + 0.1 * np.arange(1, 20))


def test_bag_range_limits_per_message(tmp_path: Path) -> None:
    r = np.array([0.1, 0.5, 5.0, 12.0, 25.0])
    specs = [
        {"n": 5, "ranges": r, "range_min": 0.05, "range_max": 30.0},
        {"n": 5, "ranges": r, "range_min": 0.2, "range_max": 10.0},  # a tighter sensor mode
        {"n": 5, "ranges": r, "range_min": 0.05, "range_max": 30.0},
    ]
    scans = read_rosbag(write_scan_bag(tmp_path / "limits.bag", specs))
    assert (scans.range_min, scans.range_max) == pytest.approx((0.05, 30.0))
    np.testing.assert_allclose(scans.ranges[0], r.astype(np.float32))
    np.testing.assert_allclose(scans.ranges[1, 1:3], r[1:3].astype(np.float32))
    assert np.isneginf(scans.ranges[1, 0]) and np.isposinf(scans.ranges[1, 3:]).all()
    got = np.array(sorted(map(tuple, scans.meta["range_limits"])))
    np.testing.assert_allclose(got, [(0.05, 30.0, 2), (0.2, 10.0, 1)], rtol=1e-6)


def test_bag_with_inverted_limits_in_message_0_skips_only_that_message(tmp_path: Path) -> None:
    specs = [{"range_min": 5.0, "range_max": 1.0}] + [{}] * 4
    p = write_scan_bag(tmp_path / "inverted.bag", specs)
    with pytest.raises(InputError, match=r"message 0: range limits range_min=5 m, range_max=1 m"):
        read_rosbag(p)
    scans = read_rosbag(p, skip_bad=True)
    assert len(scans) == 4 and scans.meta["n_skipped"] == 1
    assert (scans.range_min, scans.range_max) == pytest.approx((0.05, 30.0))


def test_bag_record_index_counts_skipped_messages(tmp_path: Path) -> None:
    specs = [{}, {}, {"raw": b"\x00\x01"}, {}, {"n": 90, "ranges": -np.ones(90)}, {}]
    scans = read_rosbag(write_scan_bag(tmp_path / "skips.bag", specs), skip_bad=True)
    np.testing.assert_array_equal(scans.record_index, [0, 1, 3, 5])
    assert scans.n_records == 6
    assert [d["index"] for d in scans.meta["skipped"]] == [2, 4]
