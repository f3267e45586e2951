"""The node's parameters, in one table: what the node declares, what ``--help`` prints, what the
packaged parameters YAML (``config/placelab.yaml``) and launch file set.

No ROS import here, so ``placelab-ros-node --help`` works before (and without) ``rclpy.init``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

#: Node name (and the key of the parameters YAML).
NODE_NAME = "placelab"


@dataclass(frozen=True)
class Parameter:
    """One ROS parameter of the node: its name, default (its type is the default's type) and
    what it means (units included).

    Parameters
    ----------
    name : str
        The ROS parameter name.
    default : str, float, int or bool
        Its default; its type is the parameter's type.
    help : str
        What it means (units included).
    """

    name: str
    default: str | float | int | bool
    help: str


PARAMETERS: tuple[Parameter, ...] = (
    Parameter(
        "model",
        "",
        "path of a model file written by `placelab train` ('': the ready model for the first "
        "scan's beam layout, as `placelab classify` without --model)",
    ),
    Parameter("scan_topic", "scan", "sensor_msgs/LaserScan input (sensor-data QoS)"),
    Parameter("label_topic", "place/label", "std_msgs/String output: the class of each scan"),
    Parameter(
        "posterior_topic",
        "place/posterior",
        "std_msgs/Float32MultiArray output: the K class probabilities of each scan",
    ),
    Parameter(
        "lag",
        0.0,
        "m; also publish each scan's fixed-lag posterior, conditioned on the next lag metres of "
        "its run (0: none)",
    ),
    Parameter(
        "lagged_label_topic",
        "place/label_lagged",
        "std_msgs/String output (with lag > 0): the class of each scan after the lag",
    ),
    Parameter(
        "lagged_posterior_topic",
        "place/posterior_lagged",
        "std_msgs/Float32MultiArray output (with lag > 0): each scan's posterior after the lag",
    ),
    Parameter(
        "align",
        "none",
        "'standardise': align each scan's features onto the model's training statistics with "
        "running statistics of the scans seen so far (label-free; 'none': off)",
    ),
    Parameter(
        "classes",
        "",
        "comma-separated classes of the model to classify with, e.g. corridor,room,doorway for "
        "a building without halls: the others are conditioned away at every scan, the filter "
        "included, as `placelab classify --classes` ('': every class)",
    ),
    Parameter(
        "reset_gap", 2.0, "s; a longer pause between two scans starts a new run of the filter"
    ),
    Parameter(
        "odom_topic",
        "odom",
        "nav_msgs/Odometry input: the metres driven between scans ('': none)",
    ),
    Parameter(
        "pose_hold",
        0.2,
        "s; a scan stamped up to this much after the newest pose takes that pose",
    ),
    Parameter(
        "map_pose_topic",
        "amcl_pose",
        "geometry_msgs/PoseWithCovarianceStamped input: the robot in the map frame for the live "
        "semantic map ('' or silent: the odometry poses)",
    ),
    Parameter("map_topic", "place/map", "nav_msgs/OccupancyGrid per class: <map_topic>/<class>"),
    Parameter("map_rate", 1.0, "Hz the live semantic map is published at (0: no map)"),
    Parameter("map_resolution", 0.1, "m; cell side of the live semantic map"),
    Parameter("map_radius", 0.5, "m; cells this close to the robot get each scan's posterior"),
    Parameter(
        "svm_budget",
        0,
        "kernel centres per SVM of a reduced-set approximation (faster; posteriors then differ "
        "from placelab classify; 0: exact)",
    ),
    Parameter("diagnostics_rate", 1.0, "Hz of the diagnostic_msgs/DiagnosticArray on /diagnostics"),
)


def defaults() -> dict[str, str | float | int | bool]:
    """``{name: default}`` of every parameter."""
    return {p.name: p.default for p in PARAMETERS}


def share_path(name: str) -> Path:
    """Path of a file shipped with the node: ``"placelab.launch.py"`` (launch file) or
    ``"placelab.yaml"`` (parameters).

    Parameters
    ----------
    name : str
        ``"placelab.launch.py"`` (launch file) or ``"placelab.yaml"`` (parameters).
    """
    sub = "launch" if name.endswith(".launch.py") else "config"
    return Path(str(files("placelab.ros").joinpath(sub, name)))


def help_text(prog: str = "placelab-ros-node") -> str:
    """What ``--help`` / ``-h`` print: the usage, every parameter with its default, the files.

    Parameters
    ----------
    prog : str, default='placelab-ros-node'
        The program name the usage line shows.
    """
    width = max(len(p.name) for p in PARAMETERS)
    lines = [
        f"usage: {prog} --ros-args [-p model:=MODEL.skops] [-p NAME:=VALUE ...]",
        f"       {prog} --ros-args --params-file {share_path('placelab.yaml')}",
        "",
        "Classify every sensor_msgs/LaserScan into a place class (corridor, room, doorway, ...)",
        "and publish the label, the posterior, a live semantic map and diagnostics.",
        "",
        "parameters (ROS 2, set with -p NAME:=VALUE):",
    ]
    for p in PARAMETERS:
        default = f'"{p.default}"' if isinstance(p.default, str) else repr(p.default)
        lines.append(f"  {p.name:<{width}}  {p.help} (default {default})")
    lines += [
        "",
        "also: ~/reset (std_msgs/Empty) starts a new run; /diagnostics (diagnostic_msgs/",
        "DiagnosticArray) says the scan rate, latency and model once a second.",
        f"launch file: {share_path('placelab.launch.py')}",
        "Ctrl-C or SIGTERM stop the node.",
    ]
    return "\n".join(lines)


def wants_help(argv: list[str]) -> bool:
    """True when ``-h`` or ``--help`` is among the arguments before ``--ros-args``."""
    for a in argv[1:]:
        if a == "--ros-args":
            return False
        if a in ("-h", "--help"):
            return True
    return False
