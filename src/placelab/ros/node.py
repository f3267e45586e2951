"""The ROS 2 node: ``sensor_msgs/LaserScan`` in, the place class of every scan out.

Topics (names are parameters, :data:`placelab.ros.params.PARAMETERS`; ``--help`` lists them):

- subscribes ``scan`` (``sensor_msgs/LaserScan``, sensor-data QoS, so it also takes a
  ``ros2 bag play`` of a reliable recording), ``odom`` (``nav_msgs/Odometry``: the metres
  driven between scans), ``amcl_pose`` (``geometry_msgs/PoseWithCovarianceStamped``: the
  robot in the map, for the live map) and ``~/reset`` (``std_msgs/Empty``: the next scan
  starts a new run);
- publishes ``place/label`` (``std_msgs/String``), ``place/posterior``
  (``std_msgs/Float32MultiArray``: the K class probabilities; its one dimension is labelled
  with the class names joined by commas, e.g. ``"corridor,doorway,room"``), the live semantic
  map ``place/map/<class>`` (``nav_msgs/OccupancyGrid`` per class, the belief in percent, -1
  where no scan voted; transient-local QoS, so a late subscriber gets the latest map) and
  ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``: scan rate, latency, model).

Run it with ``placelab-ros-node --ros-args -p model:=model.skops``
(or ``python -m placelab.ros``); Ctrl-C and SIGTERM stop it within a fraction of a second.

Only this module imports ``rclpy``; it is an optional extra (``pip install "placelab[ros]"``).
"""

from __future__ import annotations

import array
import os
import signal
import sys
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from placelab.classifier import PlaceClassifier, ready_model_for, restrict_classes
from placelab.exceptions import PlacelabError
from placelab.mapping import SemanticMapAccumulator
from placelab.ros.params import NODE_NAME, PARAMETERS, help_text, wants_help
from placelab.ros.poses import PoseHistory, yaw_of
from placelab.ros.stream import PlaceEstimate, ScanStream
from placelab.scan import BeamLayout

#: Separator of the class names in the posterior's dimension label.
CLASS_SEPARATOR = ","

#: Latencies kept for the diagnostics and :attr:`latencies` (the last this many scans).
LATENCY_WINDOW = 100_000


def _require_rclpy() -> Any:
    try:
        import rclpy
    except ImportError as exc:  # the extra is not installed: say how to get it
        raise PlacelabError(
            'the ROS 2 node needs rclpy: pip install "placelab[ros]" (or source a ROS 2 '
            "installation)"
        ) from exc
    return rclpy


def _stamp(header: Any) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def make_node(classifier: PlaceClassifier | None = None, *, name: str = NODE_NAME) -> Any:
    """Build the node (``rclpy.init()`` must have been called). ``classifier`` overrides the
    ``model`` parameter (for tests and for programs that hold the model already).

    Parameters
    ----------
    classifier : PlaceClassifier or None, default=None
        Overrides the ``model`` parameter (for tests and for programs that hold the model
        already).
    name : str, default='placelab'
        The node name.
    """
    _require_rclpy()
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.node import Node
    from rclpy.qos import (
        DurabilityPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Empty, Float32MultiArray, MultiArrayDimension, String

    class PlaceNode(Node):
        def __init__(self) -> None:
            super().__init__(name)
            p: dict[str, Any] = {
                q.name: self.declare_parameter(q.name, q.default).value for q in PARAMETERS
            }
            self._p = p
            align = str(p["align"]) or "none"
            if align not in ("none", "standardise"):
                raise PlacelabError(
                    f"parameter 'align': expected 'none' or 'standardise' (running per-domain "
                    f"standardisation), got {align!r}"
                )
            self._align = align
            self._classes = [c.strip() for c in str(p["classes"]).split(",") if c.strip()]
            if any(c in ("auto", "all") for c in self._classes):
                raise PlacelabError(
                    f"parameter 'classes': expected the model's class names, comma separated "
                    f"('' for every class), got {p['classes']!r}; 'auto' is a whole-log "
                    f"choice of placelab classify, which the node, seeing one scan at a time, "
                    f"cannot make"
                )
            self.stream: ScanStream | None = None
            self.model_name = ""
            self.n_errors = 0
            self.last_error = ""
            self._warned_no_odometry = False
            #: scan in -> label out (s) of the last LATENCY_WINDOW scans, measured in the node
            self.latencies: deque[float] = deque(maxlen=LATENCY_WINDOW)
            self._scan_times: deque[float] = deque(maxlen=LATENCY_WINDOW)
            self.step_source = "none"
            self.map: SemanticMapAccumulator | None = None
            self._map_queue: deque[tuple[np.ndarray, np.ndarray]] = deque()
            self._map_pubs: list[Any] = []
            self._pending: dict[float, Any] = {}
            self._lag_label_pub: Any = None
            self._lag_post_pub: Any = None
            self._label_pub = self.create_publisher(String, p["label_topic"], 10)
            self._post_pub = self.create_publisher(Float32MultiArray, p["posterior_topic"], 10)
            hold = float(p["pose_hold"])
            self.odometry = PoseHistory(hold=hold)
            self.map_poses = PoseHistory(hold=hold)
            self._odom_frame = ""
            self._map_frame = ""
            if p["odom_topic"]:
                self.create_subscription(Odometry, p["odom_topic"], self._on_odom, 50)
            if p["map_pose_topic"]:
                self.create_subscription(
                    PoseWithCovarianceStamped, p["map_pose_topic"], self._on_map_pose, 10
                )
            self.create_subscription(
                LaserScan, p["scan_topic"], self._on_scan, qos_profile_sensor_data
            )
            self.create_subscription(Empty, "~/reset", self._on_reset, 10)
            self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
            diag_rate = float(p["diagnostics_rate"])
            if diag_rate > 0:
                self.create_timer(1.0 / diag_rate, self.publish_diagnostics)
            self._msgs = (OccupancyGrid, DiagnosticArray, DiagnosticStatus, KeyValue)
            if classifier is not None:
                self._start(classifier, resample=False)
            elif p["model"]:
                self._start(PlaceClassifier.load(p["model"]), resample=False)
            else:
                # like placelab classify without --model: the ready model is chosen by the
                # laser's layout, which the first scan tells
                self.get_logger().info(
                    f"no model parameter: a ready model is chosen by the first scan's beam "
                    f"layout on {p['scan_topic']} (placelab models lists them; -p "
                    f"model:=model.skops for your own)"
                )

        def _start(self, clf: PlaceClassifier, *, resample: bool) -> None:
            """The stream, the outputs that depend on the model's classes, and the log line."""
            p = self._p
            self.model_name = clf.model_name
            if self._classes:  # a ClassifierError names the model's classes when one is unknown
                clf = restrict_classes(clf, self._classes)
            budget = int(p["svm_budget"])
            lag = float(p["lag"])
            self.stream = ScanStream(
                clf, reset_gap=float(p["reset_gap"]), svm_budget=budget if budget > 0 else None,
                lag_m=lag if lag > 0 else None, align=self._align, resample=resample,
            )  # fmt: skip
            names = self.stream.class_names
            self._dim = MultiArrayDimension(
                label=CLASS_SEPARATOR.join(names), size=len(names), stride=len(names)
            )
            if self.stream.lag_m is not None:
                self._lag_label_pub = self.create_publisher(String, p["lagged_label_topic"], 10)
                self._lag_post_pub = self.create_publisher(
                    Float32MultiArray, p["lagged_posterior_topic"], 10
                )
            # live semantic map: scans are queued in the scan callback (after the label is
            # out) and voted onto the grid by the map timer, off the latency path
            rate = float(p["map_rate"])
            if rate > 0:
                self.map = SemanticMapAccumulator(
                    names, resolution=float(p["map_resolution"]), radius=float(p["map_radius"])
                )
                latched = QoSProfile(
                    depth=1,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL,
                    reliability=ReliabilityPolicy.RELIABLE,
                )
                self._map_pubs = [
                    self.create_publisher(OccupancyGrid, f"{p['map_topic']}/{c}", latched)
                    for c in names
                ]
                self.create_timer(1.0 / rate, self.publish_map)
            self.get_logger().info(
                f"classifying {p['scan_topic']} with {clf.model_name} ({', '.join(names)}; "
                f"{clf.layout.describe()}); odometry from "
                f"{p['odom_topic'] or 'nowhere'}; alignment {self._align}"
            )

        def _start_ready(self, msg: Any) -> bool:
            """Choose, load and start the ready model for the layout of scan ``msg``; False
            (error counted and logged) when there is none."""
            layout = BeamLayout(
                n_beams=len(msg.ranges), angle_min=float(msg.angle_min),
                angle_increment=float(msg.angle_increment),
            )  # fmt: skip
            try:
                clf, note = ready_model_for(layout)
            except PlacelabError as exc:
                self.n_errors += 1
                self.last_error = str(exc)
                self.get_logger().error(str(exc), throttle_duration_sec=5.0)
                return False
            self.get_logger().info(note.replace("no --model given", "no model parameter"))
            self._start(clf, resample=True)
            return True

        # ---------------------------------------------------------------- inputs
        def _on_reset(self, _msg: Any) -> None:
            if self.stream is not None:
                self.stream.reset()

        def _on_odom(self, msg: Any) -> None:
            q = msg.pose.pose.orientation
            pos = msg.pose.pose.position
            self.odometry.add(_stamp(msg.header), pos.x, pos.y, yaw_of(q.x, q.y, q.z, q.w))
            self._odom_frame = str(msg.header.frame_id)

        def _on_map_pose(self, msg: Any) -> None:
            q = msg.pose.pose.orientation
            pos = msg.pose.pose.position
            self.map_poses.add(_stamp(msg.header), pos.x, pos.y, yaw_of(q.x, q.y, q.z, q.w))
            self._map_frame = str(msg.header.frame_id)

        def _on_scan(self, msg: Any) -> None:
            t0 = time.perf_counter()
            if self.stream is None and not self._start_ready(msg):
                return
            assert self.stream is not None
            stamp = _stamp(msg.header)
            pose = self.odometry.at(stamp) if len(self.odometry) else None
            # one warning, once the odometry had time to arrive (the first scans may come
            # before the first odometry message)
            if pose is None and not self._warned_no_odometry and self.stream.n_scans >= 10:
                self._warned_no_odometry = True
                self.get_logger().warning(
                    "no odometry received: the metres between scans are estimated as the "
                    "seconds between them times the training speed "
                    f"({self.stream.classifier.metadata.speed} m/s); publish nav_msgs/Odometry "
                    "on the odom_topic parameter's topic for the real distance"
                )
            try:
                est: PlaceEstimate = self.stream.update(
                    stamp, msg.ranges, angle_min=msg.angle_min,
                    angle_increment=msg.angle_increment, pose=pose,
                    range_min=msg.range_min, range_max=msg.range_max,
                )  # fmt: skip
            except PlacelabError as exc:  # a wrong sensor must not kill the node silently
                self.n_errors += 1
                self.last_error = str(exc)
                self.get_logger().error(str(exc), throttle_duration_sec=5.0)
                return
            self._publish_estimate(msg.header, est)
            self.latencies.append(time.perf_counter() - t0)
            self._scan_times.append(time.monotonic())
            if est.step_source != "none":
                self.step_source = est.step_source
            if self.map is not None:
                map_pose = self.map_poses.at(stamp) if len(self.map_poses) else pose
                if map_pose is not None:
                    self._map_queue.append((map_pose, est.posterior))

        def _posterior_msg(self, posterior: np.ndarray, header: Any) -> Any:
            """The K probabilities; the layout's first dimension names the classes, a second
            one of size 1 carries the stamp of the scan they belong to (``stamp:SEC.NANOSEC``),
            as Float32MultiArray has no header."""
            post = Float32MultiArray()
            stamp = f"stamp:{header.stamp.sec}.{header.stamp.nanosec:09d}"
            post.layout.dim = [self._dim, MultiArrayDimension(label=stamp, size=1, stride=1)]
            # an array.array of the message's element type is taken as it is (a list would be
            # checked element by element)
            post.data = array.array("f", posterior.astype(np.float32).tobytes())
            return post

        def _publish_estimate(self, header: Any, est: PlaceEstimate) -> None:
            """Publish one scan's label and posterior, and the lagged posteriors this scan
            completed, each with the stamp of its own scan."""
            self._label_pub.publish(String(data=est.label))
            self._post_pub.publish(self._posterior_msg(est.posterior, header))
            if self._lag_post_pub is None or self._lag_label_pub is None:
                return
            self._pending[est.stamp] = header
            for lagged in est.lagged:
                own = self._pending.pop(lagged.stamp, header)
                self._lag_label_pub.publish(String(data=lagged.label))
                self._lag_post_pub.publish(self._posterior_msg(lagged.posterior, own))

        # ---------------------------------------------------------------- outputs
        def publish_map(self) -> None:
            """Vote the queued scans onto the live map and publish it (one grid per class)."""
            if self.map is None:
                return
            while self._map_queue:
                pose, post = self._map_queue.popleft()
                self.map.add(pose, post)
            if self.map.n_scans == 0:
                return
            grid_cls = self._msgs[0]
            smap = self.map.snapshot()
            h, w = smap.shape
            seen = smap.weight > 0
            frame = self._map_frame if len(self.map_poses) else self._odom_frame
            now = self.get_clock().now().to_msg()
            for k, pub in enumerate(self._map_pubs):
                g = grid_cls()
                g.header.stamp = now
                g.header.frame_id = frame or "map"
                g.info.resolution = float(smap.resolution)
                g.info.width, g.info.height = int(w), int(h)
                g.info.origin.position.x = float(smap.origin[0])
                g.info.origin.position.y = float(smap.origin[1])
                g.info.origin.orientation.w = 1.0
                cells = np.where(seen, np.rint(100.0 * smap.belief[k]), -1).astype(np.int8)
                g.data = array.array("b", cells.tobytes())  # row-major, row 0 at the origin
                pub.publish(g)

        def diagnostics(self) -> dict[str, str]:
            """The values of the diagnostics message: scan rate over the last second (Hz),
            latency (median and max over the last second, ms), model, counts."""
            now = time.monotonic()
            n_recent = sum(1 for t in self._scan_times if now - t <= 1.0)
            recent = list(self.latencies)[-n_recent:] if n_recent else []
            st = self.stream
            return {
                "model": self.model_name or "(a ready model, at the first scan)",
                "classes": "" if st is None else CLASS_SEPARATOR.join(st.class_names),
                "layout": "" if st is None else st.classifier.layout.describe(),
                "resampled from": ""
                if st is None or st.source_layout is None
                else st.source_layout.describe(),
                "alignment": self._align,
                "scan rate (Hz)": f"{n_recent:.1f}",
                "latency median (ms)": f"{1e3 * float(np.median(recent)):.3f}" if recent else "",
                "latency max (ms)": f"{1e3 * max(recent):.3f}" if recent else "",
                "scans": str(0 if st is None else st.n_scans),
                "runs": str(0 if st is None else st.n_resets),
                "errors": str(self.n_errors),
                "step source": self.step_source,
                "svm budget": str((st and st.svm_budget) or "exact"),
                "map scans": str(0 if self.map is None else self.map.n_scans),
            }

        def publish_diagnostics(self) -> None:
            _, array_cls, status_cls, kv_cls = self._msgs
            values = self.diagnostics()
            st = status_cls()
            st.name = f"{self.get_name()}: place classification"
            st.hardware_id = values["model"]
            if self.n_errors and self.last_error:
                st.level, st.message = status_cls.ERROR, self.last_error
            elif self.step_source == "time x speed":
                st.level, st.message = status_cls.WARN, "no odometry: steps from time x speed"
            else:
                st.level, st.message = status_cls.OK, "classifying"
            st.values = [kv_cls(key=k, value=v) for k, v in values.items()]
            msg = array_cls()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.status = [st]
            self._diag_pub.publish(msg)

    return PlaceNode()


def main(argv: list[str] | None = None, *, fast_exit: bool = True) -> int:
    """Console entry point ``placelab-ros-node``: spin the node until Ctrl-C or SIGTERM.

    ``fast_exit``: once the node, the executor and the ROS context are shut down and the
    output is flushed, end the process at once (``os._exit``) instead of letting the
    interpreter tear down the scientific stack, which takes seconds on a loaded machine
    (measured in docs/ros.md), so the node stops soon after the signal.

    Parameters
    ----------
    argv : list of str or None, default=None
        The command line (None: ``sys.argv``).
    fast_exit : bool, default=True
        Once the node, the executor and the ROS context are shut down and the output is
        flushed, end the process at once (``os._exit``) instead of letting the interpreter
        tear down the scientific stack, which takes seconds on a loaded machine (measured in
        docs/ros.md), so the node stops soon after the signal.

    Returns
    -------
    int
        The exit status.
    """
    args = sys.argv if argv is None else argv
    if wants_help(args):
        print(help_text())
        return 0
    rclpy = _require_rclpy()
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    # our own handlers: a signal only sets a flag that the spin loop checks every 0.1 s, so
    # the node stops promptly and without rclpy's ExternalShutdownException traceback
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        node = make_node()
    except PlacelabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        rclpy.shutdown()
        return 2
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    if fast_exit:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)
    return 0
