"""The ROS 2 node: ``sensor_msgs/LaserScan`` in, the place class of every scan out.

Topics (names are parameters):

- subscribes ``scan`` (``sensor_msgs/LaserScan``, sensor-data QoS, so it also takes a
  ``ros2 bag play`` of a reliable recording) and ``~/reset`` (``std_msgs/Empty``: the next
  scan starts a new run);
- publishes ``place/label`` (``std_msgs/String``: the class name of each scan) and
  ``place/posterior`` (``std_msgs/Float32MultiArray``: the K class probabilities; its one
  dimension is labelled with the class names joined by commas, e.g.
  ``"corridor,doorway,room"``, so that a subscriber needs nothing else to read it).

Parameters: ``model`` (path of a ``placelab train`` model file, required), ``scan_topic``,
``label_topic``, ``posterior_topic``, ``reset_gap`` (s; a longer pause between scans starts a
new run). Run it with ``placelab-ros-node --ros-args -p model:=model.skops`` (or
``python -m placelab.ros``).

Only this module imports ``rclpy``; it is an optional extra (``pip install "placelab[ros]"``).
"""

from __future__ import annotations

import sys
from typing import Any

from placelab.classifier import PlaceClassifier
from placelab.exceptions import PlacelabError
from placelab.ros.stream import PlaceEstimate, ScanStream

#: Separator of the class names in the posterior's dimension label.
CLASS_SEPARATOR = ","


def _require_rclpy() -> Any:
    try:
        import rclpy
    except ImportError as exc:  # the extra is not installed: say how to get it
        raise PlacelabError(
            'the ROS 2 node needs rclpy: pip install "placelab[ros]" (or source a ROS 2 '
            "installation)"
        ) from exc
    return rclpy


def make_node(classifier: PlaceClassifier | None = None, *, name: str = "placelab") -> Any:
    """Build the node (``rclpy.init()`` must have been called). ``classifier`` overrides the
    ``model`` parameter (for tests and for programs that hold the model already)."""
    _require_rclpy()
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Empty, Float32MultiArray, MultiArrayDimension, String

    class PlaceNode(Node):
        def __init__(self) -> None:
            super().__init__(name)
            model = self.declare_parameter("model", "").value
            scan_topic = self.declare_parameter("scan_topic", "scan").value
            label_topic = self.declare_parameter("label_topic", "place/label").value
            post_topic = self.declare_parameter("posterior_topic", "place/posterior").value
            reset_gap = float(self.declare_parameter("reset_gap", 2.0).value)
            if classifier is None:
                if not model:
                    raise PlacelabError("parameter 'model': expected the path of a model file")
                clf = PlaceClassifier.load(model)
            else:
                clf = classifier
            self.stream = ScanStream(clf, reset_gap=reset_gap)
            self._label_pub = self.create_publisher(String, label_topic, 10)
            self._post_pub = self.create_publisher(Float32MultiArray, post_topic, 10)
            self._dim = MultiArrayDimension(
                label=CLASS_SEPARATOR.join(self.stream.class_names),
                size=len(self.stream.class_names),
                stride=len(self.stream.class_names),
            )
            self.create_subscription(LaserScan, scan_topic, self._on_scan, qos_profile_sensor_data)
            self.create_subscription(Empty, "~/reset", self._on_reset, 10)
            self.n_errors = 0
            self.get_logger().info(
                f"classifying {scan_topic} with {clf.model_name} "
                f"({', '.join(self.stream.class_names)})"
            )

        def _on_reset(self, _msg: Any) -> None:
            self.stream.reset()

        def _on_scan(self, msg: Any) -> None:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            try:
                est: PlaceEstimate = self.stream.update(
                    stamp, msg.ranges, angle_min=msg.angle_min,
                    angle_increment=msg.angle_increment,
                )  # fmt: skip
            except PlacelabError as exc:  # a wrong sensor must not kill the node silently
                self.n_errors += 1
                self.get_logger().error(str(exc), throttle_duration_sec=5.0)
                return
            self._label_pub.publish(String(data=est.label))
            post = Float32MultiArray()
            post.layout.dim = [self._dim]
            post.data = [float(p) for p in est.posterior]
            self._post_pub.publish(post)

    return PlaceNode()


def main(argv: list[str] | None = None) -> int:
    """Console entry point ``placelab-ros-node``: spin the node until interrupted."""
    rclpy = _require_rclpy()
    rclpy.init(args=sys.argv if argv is None else argv)
    try:
        node = make_node()
    except PlacelabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        rclpy.shutdown()
        return 2
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
