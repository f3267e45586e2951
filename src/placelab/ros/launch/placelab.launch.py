"""Launch the placelab node beside a robot's laser driver (or ``ros2 bag play``).

    ros2 launch <this file> model:=/path/to/model.skops scan_topic:=/scan

(``placelab-ros-node --help`` prints this file's path.)

Every parameter comes from the parameters file (``params_file``, default: the ``placelab.yaml``
shipped beside this file); the launch arguments below override the ones a robot changes most.
placelab is a pip package, not a colcon package, so the node is started as a process (its
console script ``placelab-ros-node``) rather than as ``launch_ros.actions.Node(package=...)``.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

PARAMS_FILE = Path(__file__).resolve().parents[1] / "config" / "placelab.yaml"

#: launch argument -> default ("" keeps the parameters file's value)
ARGUMENTS = {
    "model": "model.skops",
    "scan_topic": "scan",
    "odom_topic": "odom",
    "map_pose_topic": "amcl_pose",
}


def generate_launch_description() -> LaunchDescription:
    params: list = ["--params-file", LaunchConfiguration("params_file")]
    for name in ARGUMENTS:
        params += ["-p", [f"{name}:=", LaunchConfiguration(name)]]
    return LaunchDescription(
        [DeclareLaunchArgument("params_file", default_value=str(PARAMS_FILE))]
        + [DeclareLaunchArgument(n, default_value=v) for n, v in ARGUMENTS.items()]
        + [
            ExecuteProcess(
                cmd=["placelab-ros-node", "--ros-args", *params],
                output="screen",
                # SIGINT first (the node stops at once, docs/ros.md), as ros2 launch does on Ctrl-C
                sigterm_timeout="2",
            )
        ]
    )
