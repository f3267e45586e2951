"""ROS bags -> :class:`~placelab.scan.ScanSet`, without a ROS install (the ``rosbags`` library).

Inputs: ROS 1 ``.bag`` files, ROS 2 bag folders (``metadata.yaml`` + storage files), and bare
ROS 2 storage files ``.db3`` (SQLite) and ``.mcap``.

* Scans: the ``sensor_msgs/LaserScan`` messages of ``topic`` (default: the only LaserScan topic;
  with none or several, the error lists the topics and their types). Scan time = the header
  stamp (the bag's receive time when the stamp is zero). Layout from ``angle_min`` /
  ``angle_increment`` and the number of ranges (a negative increment is turned around); the
  layout most messages have is kept (others are bad messages). Range limits: each message's
  own; the set's are the smallest ``range_min`` and largest ``range_max``, and readings of a
  message outside its own limits become ``-inf`` / ``+inf``. REP 117 values go through
  unchanged: ``-inf`` (too close), ``+inf`` (no return) and NaN (invalid) are invalid readings
  for the feature extractor.
* Poses ``(x, y, yaw)``: from a ``nav_msgs/Odometry`` topic (``odom_topic``, default: the only
  one), else from ``/tf`` (+ ``/tf_static``): the chain of transforms from the root frame down
  to ``tf_frame`` (default: the scans' ``frame_id``, else ``base_link`` / ``base_footprint``),
  projected to the plane. Both are interpolated linearly to the scan times; scans more than
  1 s from a pose, or outside the poses' time span, get NaN poses.
* Bad messages (undecodable, a layout other than the majority's, negative finite ranges,
  range limits that are not ``0 <= range_min < range_max``) raise
  :class:`InputError` with their ``index`` (0-based position among the topic's messages), or
  with ``skip_bad`` are listed in ``meta["skipped"]``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io._records import SkipLog, interpolate_poses, quote
from placelab.io.errors import InputError
from placelab.scan import BeamLayout, ScanError, ScanSet, SetInfo, fmt_number

LASERSCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
#: tf message types: tf2 (ROS 2, newer ROS 1) and the old ROS 1 ``tf/tfMessage``.
TFMESSAGES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
_BASE_FRAMES = ("base_link", "base_footprint")


def _kind(path: Path, format: str | None) -> str:
    if format in ("ros1", "ros2"):
        return format
    return "ros1" if path.suffix.lower() == ".bag" else "ros2"


@contextmanager
def _open(path: str | Path, format: str | None = None) -> Iterator[Any]:
    """An open rosbags ``AnyReader`` for ``path``; opening problems become :class:`InputError`."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise InputError("no such file or folder (expected a ROS bag)", path=path)
    kind = _kind(path, format)
    if kind == "ros1" and path.suffix.lower() != ".bag":
        raise InputError("a ROS 1 bag must be a .bag file", path=path)
    store = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    try:
        reader = AnyReader([path], default_typestore=store)
        reader.open()
    except Exception as exc:  # rosbags raises many types on a broken file
        expected = {
            "ros1": "a ROS 1 .bag",
            "ros2": "a ROS 2 bag folder, .db3 or .mcap",
        }[kind]
        raise InputError(
            f"cannot open as {expected} ({type(exc).__name__}: {exc})", path=path
        ) from None
    try:
        yield reader
    finally:
        reader.close()


def list_topics(path: str | Path, *, format: str | None = None) -> list[tuple[str, str, int]]:
    """``(topic, message type, message count)`` of every topic in a bag, sorted by topic.

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag`` or a ROS 2 bag (folder, ``.db3``, ``.mcap``).
    format : str or None, default=None
        ``"ros1"`` or ``"ros2"`` (None: from the path).

    Returns
    -------
    list of (str, str, int)
        ``(topic, message type, message count)``, sorted by topic.
    """
    with _open(path, format) as reader:
        return _topics(reader)


def _topics(reader: Any) -> list[tuple[str, str, int]]:
    out: dict[str, tuple[str, int]] = {}
    for c in reader.connections:
        mt, n = out.get(c.topic, (c.msgtype, 0))
        out[c.topic] = (mt, n + c.msgcount)
    return sorted((t, mt, n) for t, (mt, n) in out.items())


def _describe(topics: list[tuple[str, str, int]]) -> str:
    return ", ".join(f"{t} ({mt}, {n} msgs)" for t, mt, n in topics) or "none"


def _choose(
    topics: list[tuple[str, str, int]], msgtype: str, wanted: str | None, what: str, path: Path
) -> str | None:
    """The topic to read: ``wanted`` (checked) or the only one of ``msgtype`` (None if none)."""
    if wanted is not None:
        found = [t for t in topics if t[0] == wanted]
        if not found:
            raise InputError(
                f"bag has no topic {wanted!r}; expected a {msgtype} topic; its topics: "
                f"{_describe(topics)}",
                path=path,
            )
        if found[0][1] != msgtype:
            raise InputError(
                f"topic {wanted!r} carries {found[0][1]}, expected {msgtype}", path=path
            )
        return wanted
    candidates = [t[0] for t in topics if t[1] == msgtype]
    if len(candidates) == 1:
        return candidates[0]
    if len(candidates) > 1:
        raise InputError(
            f"bag has several {msgtype} topics {candidates}; choose one with --{what}; "
            f"its topics: {_describe(topics)}",
            path=path,
        )
    return None


def _raw_messages(
    reader: Any, topics: set[str], path: Path
) -> Iterator[tuple[int, Any, int, bytes]]:
    """``(index, connection, bag time ns, raw bytes)`` of ``topics``, index counted over them.

    A bag that breaks while being read raises :class:`InputError` naming the message index.
    """
    conns = [c for c in reader.connections if c.topic in topics]
    it = iter(reader.messages(connections=conns))
    index = 0
    while True:
        try:
            conn, t_ns, raw = next(it)
        except StopIteration:
            return
        except Exception as exc:  # rosbags raises many types on a damaged file
            raise InputError(
                f"damaged bag: cannot read message {index} of {sorted(topics)} "
                f"({type(exc).__name__}: {exc})",
                path=path,
                index=index,
            ) from None
        yield index, conn, t_ns, raw
        index += 1


def _messages(reader: Any, topics: set[str], path: Path) -> Iterator[tuple[Any, int, Any]]:
    """``(connection, bag time ns, decoded message)`` of ``topics``; errors as InputError."""
    for index, conn, t_ns, raw in _raw_messages(reader, topics, path):
        yield conn, t_ns, _decode(reader, conn, raw, index, path)


def _decode(reader: Any, conn: Any, raw: bytes, index: int, path: Path) -> Any:
    try:
        return reader.deserialize(raw, conn.msgtype)
    except Exception as exc:  # any decoding failure is a bad message
        raise InputError(
            f"cannot decode {conn.msgtype} on {conn.topic} ({type(exc).__name__}: {exc})",
            path=path,
            index=index,
        ) from None


def _stamp(header: Any, fallback_ns: int) -> float:
    t = float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)
    return t if t > 0 else fallback_ns * 1e-9


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def read_rosbag(
    path: str | Path,
    *,
    topic: str | None = None,
    odom_topic: str | None = None,
    tf_frame: str | None = None,
    skip_bad: bool = False,
    run: str | None = None,
    format: str | None = None,
) -> ScanSet:
    """Read the LaserScan messages of a ROS 1 / ROS 2 / MCAP bag (see the module docstring).

    Parameters
    ----------
    path : str or Path
        ``.bag``, ROS 2 bag folder, ``.db3`` or ``.mcap``.
    topic : str or None
        LaserScan topic (default: the only one).
    odom_topic : str or None
        Odometry topic for poses (default: the only one; else ``/tf``).
    tf_frame : str or None
        Frame whose pose is taken from ``/tf`` (default: the scans' frame).
    skip_bad : bool
        Skip bad messages (listed in ``meta["skipped"]``) instead of raising.
    run : str or None
        Run id (default: the bag's name without suffix).
    format : str or None
        ``"ros1"`` / ``"ros2"`` (default: by suffix).

    Returns
    -------
    ScanSet
        ``M`` scans in message order; ``meta`` has ``source``, ``format``, ``topic``,
        ``topics`` (name, type, count), ``pose_source``, ``frame_id``, ``skipped``.
    """
    path = Path(path)
    log = SkipLog(path, skip_bad=skip_bad, where="index")
    with _open(path, format) as reader:
        topics = _topics(reader)
        scan_topic = _choose(topics, LASERSCAN, topic, "topic", path)
        if scan_topic is None:
            raise InputError(
                f"bag has no {LASERSCAN} topic; its topics: {_describe(topics)}", path=path
            )
        odom = _choose(topics, ODOMETRY, odom_topic, "odom-topic", path)
        got = _read_scans(reader, scan_topic, log)
        frame = got.frame if got is not None else ""
        if odom is not None:
            pt, pp = _read_odometry(reader, odom, path)
            pose_src = f"{odom} (nav_msgs/Odometry, interpolated)"
        elif any(t[1] in TFMESSAGES for t in topics):
            target = tf_frame or frame
            pt, pp, target = _read_tf(reader, topics, target, path)
            pose_src = f"/tf: {target} (interpolated)" if pt.size else "none"
        else:
            pt, pp, pose_src = np.empty(0), np.empty((0, 3)), "none"
    if got is None:
        raise InputError(
            f"topic {scan_topic!r} has no usable {LASERSCAN} messages "
            f"({len(log.items)} skipped)",
            path=path,
        )
    poses = interpolate_poses(pt, pp, got.times) if pt.size else None
    if poses is not None and not np.isfinite(poses).any():
        pose_src += " - no pose overlaps the scan times"
    info = SetInfo(
        source=str(path),
        format=_kind(path, format),
        topic=scan_topic,
        pose_source=pose_src,
    )
    meta: dict[str, Any] = {
        **info.to_meta(),
        "topics": [list(t) for t in topics],
        "frame_id": frame,
        "range_limits": got.limits,
        **log.to_meta(),
    }
    try:
        return ScanSet(
            got.ranges,
            got.layout,
            range_min=got.range_min,
            range_max=got.range_max,
            timestamps=got.times,
            poses=poses,
            runs=np.full(len(got.times), run or path.stem or "run-0"),
            meta=meta,
            record_index=got.record_index,
            n_records=got.n_records,
        )
    except ScanError as exc:
        raise InputError(f"cannot build scans: {exc}", path=path) from None


@dataclass
class _BagScans:
    """The usable scans of a topic, columns in message order."""

    ranges: np.ndarray  # (M, N) m
    times: np.ndarray  # (M,) s
    record_index: np.ndarray  # (M,) message index among the topic's messages
    n_records: int  # messages on the topic (kept and skipped)
    layout: BeamLayout
    range_min: float
    range_max: float
    frame: str
    limits: list[list[float]]  # [range_min, range_max, number of scans] per distinct pair


def _read_scans(reader: Any, topic: str, log: SkipLog) -> _BagScans | None:
    """Decode and check every message; keep the majority beam layout (as the CARMEN reader does).

    Each message's own ``range_min``/``range_max`` are honoured: where they differ from the
    limits of the set (the smallest range_min, the largest range_max of the kept scans), the
    message's readings below its range_min become ``-inf`` and those above its range_max
    ``+inf`` (REP 117), so no reading changes meaning.
    """
    kept: list[tuple[int, np.ndarray, float, BeamLayout, float, float, str]] = []
    n_records = 0
    for index, conn, t_ns, raw in _raw_messages(reader, {topic}, log.path):
        n_records = index + 1
        try:
            msg = _decode(reader, conn, raw, index, log.path)
        except InputError as bad:
            log.bad(index, bad.reason)
            continue
        try:
            with np.errstate(invalid="ignore"):  # damaged data may not be float32 at all
                r = np.asarray(msg.ranges, dtype=np.float64).ravel()
            inc = float(msg.angle_increment)
            a0 = float(msg.angle_min)
            rmin, rmax = float(msg.range_min), float(msg.range_max)
        except (TypeError, ValueError, AttributeError) as exc:
            log.bad(index, f"unusable LaserScan fields ({type(exc).__name__}: {quote(exc)})")
            continue
        if inc < 0:  # a scanner that turns clockwise: put the beams in increasing angle
            r = r[::-1]
            a0 = a0 + (r.shape[0] - 1) * inc
            inc = -inc
        try:
            lay = BeamLayout(a0, inc, r.shape[0])
        except ScanError as exc:
            log.bad(index, f"bad beam layout: {exc}")
            continue
        if not (math.isfinite(rmin) and math.isfinite(rmax) and 0.0 <= rmin < rmax):
            log.bad(
                index,
                f"range limits range_min={fmt_number(rmin)} m, range_max={fmt_number(rmax)} m; "
                "expected finite values with 0 <= range_min < range_max",
            )
            continue
        neg = np.isfinite(r) & (r < 0)
        if neg.any():
            k = int(np.flatnonzero(neg)[0])
            log.bad(
                index,
                f"negative range {fmt_number(r[k])} m at beam {k}; expected >= 0 or +-inf/NaN",
            )
            continue
        frame = str(msg.header.frame_id)
        kept.append((index, r, _stamp(msg.header, t_ns), lay, rmin, rmax, frame))
    if not kept:
        return None
    # one layout: group the messages by layout (within the stored precision), keep the largest
    groups: list[tuple[BeamLayout, list[int]]] = []
    for k, item in enumerate(kept):
        for lay, members in groups:
            if item[3].matches(lay):
                members.append(k)
                break
        else:
            groups.append((item[3], [k]))
    if len(groups) > 1:
        first_lay = groups[0][0]
        if not log.skip_bad:
            odd = next(item for item in kept if not item[3].matches(first_lay))
            log.bad(
                odd[0],
                f"beam layout {odd[3].describe()}, but message {kept[0][0]} has "
                f"{first_lay.describe()} ({odd[3].mismatch(first_lay)}); expected the same "
                "beams in every scan",
            )
        best_lay, best = max(groups, key=lambda g: len(g[1]))
        ref = kept[best[0]]
        keep = set(best)
        for k, item in enumerate(kept):
            if k not in keep:
                log.bad(
                    item[0],
                    f"beam layout {item[3].describe()}; most messages ({len(best)}) have "
                    f"{best_lay.describe()} like message {ref[0]} ({item[3].mismatch(best_lay)})",
                )
        log.sort()
        kept = [kept[k] for k in sorted(keep)]
    rmins = np.array([item[4] for item in kept])
    rmaxs = np.array([item[5] for item in kept])
    set_min, set_max = float(rmins.min()), float(rmaxs.max())
    ranges = np.stack([item[1] for item in kept])
    own = (rmins != set_min) | (rmaxs != set_max)
    if own.any():
        rows = np.flatnonzero(own)
        sub = ranges[rows]
        sub[sub < rmins[rows, None]] = -np.inf
        sub[sub > rmaxs[rows, None]] = np.inf
        ranges[rows] = sub
    pairs, counts = np.unique(np.stack([rmins, rmaxs], axis=1), axis=0, return_counts=True)
    order = np.argsort(-counts, kind="stable")[:10]
    return _BagScans(
        ranges=ranges,
        times=np.array([item[2] for item in kept]),
        record_index=np.array([item[0] for item in kept], dtype=np.int64),
        n_records=n_records,
        layout=kept[0][3],
        range_min=set_min,
        range_max=set_max,
        frame=kept[0][6],
        limits=[[float(pairs[i, 0]), float(pairs[i, 1]), int(counts[i])] for i in order],
    )


def _read_odometry(reader: Any, topic: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    t, p = [], []
    for _conn, t_ns, msg in _messages(reader, {topic}, path):
        pose = msg.pose.pose
        t.append(_stamp(msg.header, t_ns))
        p.append((pose.position.x, pose.position.y, _yaw(pose.orientation)))
    return np.array(t, dtype=np.float64), np.array(p, dtype=np.float64).reshape(-1, 3)


def _read_tf(
    reader: Any, topics: list[tuple[str, str, int]], target: str, path: Path
) -> tuple[np.ndarray, np.ndarray, str]:
    """Planar pose of ``target`` in the root frame of the tf tree over time."""
    series: dict[str, tuple[str, list[float], list[tuple[float, float, float]]]] = {}
    names = {t[0] for t in topics if t[1] in TFMESSAGES}
    for conn, t_ns, msg in _messages(reader, names, path):
        static = conn.topic.endswith("tf_static")
        for tr in msg.transforms:
            child = str(tr.child_frame_id).lstrip("/")
            parent = str(tr.header.frame_id).lstrip("/")
            v = tr.transform.translation
            xyt = (float(v.x), float(v.y), _yaw(tr.transform.rotation))
            entry = series.setdefault(child, (parent, [], []))
            entry[1].append(-math.inf if static else _stamp(tr.header, t_ns))
            entry[2].append(xyt)
    target = target.lstrip("/")
    if target not in series:
        target = next((f for f in _BASE_FRAMES if f in series), target)
    if target not in series:
        return np.empty(0), np.empty((0, 3)), target
    chain: list[tuple[str, list[float], list[tuple[float, float, float]]]] = []
    frame = target
    while frame in series and len(chain) < 32:
        chain.append(series[frame])
        frame = series[frame][0]
    # the times of the moving links; static links hold at all times
    times = np.unique(np.concatenate([[t for t in c[1] if math.isfinite(t)] for c in chain]))
    if times.size == 0:
        times = np.array([0.0])
    pose = np.zeros((times.size, 3))
    for parent_link in reversed(chain):  # root first: pose = T_root..p1 * T_p1..p2 * ...
        t = np.array(parent_link[1])
        link_xyt = np.array(parent_link[2])
        if not np.isfinite(t).any():
            link = np.repeat(link_xyt[-1:], times.size, axis=0)
        else:
            ok = np.isfinite(t)
            link = interpolate_poses(t[ok], link_xyt[ok], times, max_gap=math.inf)
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        pose = np.stack(
            [
                pose[:, 0] + c * link[:, 0] - s * link[:, 1],
                pose[:, 1] + s * link[:, 0] + c * link[:, 1],
                np.arctan2(np.sin(pose[:, 2] + link[:, 2]), np.cos(pose[:, 2] + link[:, 2])),
            ],
            axis=1,
        )
    ok = np.isfinite(pose).all(axis=1)
    return times[ok], pose[ok], target
