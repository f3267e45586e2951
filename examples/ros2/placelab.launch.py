"""Launch the placelab node beside a robot's laser driver (or ``ros2 bag play``).

    ros2 launch examples/ros2/placelab.launch.py model:=/path/to/model.skops scan_topic:=/scan

placelab is a pip package, not a colcon package, so the node is started as a process (its
console script ``placelab-ros-node``) rather than as ``launch_ros.actions.Node(package=...)``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration


def generate_launch_description() -> LaunchDescription:
    args = {
        "model": "model.skops",
        "scan_topic": "scan",
        "label_topic": "place/label",
        "posterior_topic": "place/posterior",
        "reset_gap": "2.0",
    }
    params: list = []
    for name in args:
        params += ["-p", [f"{name}:=", LaunchConfiguration(name)]]
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=value) for name, value in args.items()]
        + [
            ExecuteProcess(
                cmd=["placelab-ros-node", "--ros-args", *params],
                output="screen",
            )
        ]
    )
