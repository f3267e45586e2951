"""placelab on the robot: a ROS 2 node that classifies every ``sensor_msgs/LaserScan``.

:class:`ScanStream` (no ROS needed) turns one message's fields into a :class:`PlaceEstimate`;
:func:`make_node` / :func:`main` wrap it in an ``rclpy`` node (optional extra
``placelab[ros]``). Topics, parameters and message choices: ``docs/ros.md``.
"""

from placelab.ros.node import CLASS_SEPARATOR, main, make_node
from placelab.ros.stream import PlaceEstimate, ScanStream

__all__ = ["CLASS_SEPARATOR", "PlaceEstimate", "ScanStream", "main", "make_node"]
