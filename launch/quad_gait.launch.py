"""Start the planner, plant and viewer nodes of quad_gait_planner (ROS 2 launch file).

    ros2 launch quad_gait_planner quad_gait.launch.py robot:=solo12 real_time:=true namespace:=q1

Each node gets its installed share/quad_gait_planner/config/<node>.yaml, then the launch
arguments on top.  Those files are keyed by node name (``planner: ros__parameters: ...``), a key
that matches only the un-namespaced node /planner; so their ``ros__parameters`` are read here
and handed to launch_ros as a dictionary, which it writes under ``/**`` and which therefore
also applies inside ``namespace``.
"""

import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = "quad_gait_planner"


def config_parameters(file_name: str, node_name: str) -> dict:
    """The ``ros__parameters`` of ``node_name`` in the installed config file ``file_name``."""
    path = os.path.join(get_package_share_directory(PACKAGE), "config", file_name)
    with open(path, encoding="utf-8") as stream:
        return yaml.safe_load(stream)[node_name]["ros__parameters"]


def generate_launch_description() -> LaunchDescription:
    namespace = LaunchConfiguration("namespace")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "robot",
                default_value="default",
                description="a shipped robot's name (default, solo12) or a robot file path",
            ),
            DeclareLaunchArgument(
                "real_time",
                default_value="true",
                description="plant: run trajectories at their header.stamp on the node clock "
                "(false: as fast as possible on simulated time, publishing clock)",
            ),
            DeclareLaunchArgument(
                "namespace",
                default_value="",
                description="namespace of the three nodes and their relative topics",
            ),
            Node(
                package=PACKAGE,
                executable="planner",
                name="planner",
                namespace=namespace,
                output="screen",
                parameters=[
                    config_parameters("planner.yaml", "planner"),
                    {"robot": ParameterValue(LaunchConfiguration("robot"), value_type=str)},
                ],
            ),
            Node(
                package=PACKAGE,
                executable="plant",
                name="plant",
                namespace=namespace,
                output="screen",
                parameters=[
                    config_parameters("plant.yaml", "plant"),
                    {
                        "robot": ParameterValue(LaunchConfiguration("robot"), value_type=str),
                        "real_time": ParameterValue(
                            LaunchConfiguration("real_time"), value_type=bool
                        ),
                    },
                ],
            ),
            Node(
                package=PACKAGE,
                executable="viewer",
                name="viewer",
                namespace=namespace,
                output="screen",
                parameters=[
                    config_parameters("viewer.yaml", "viewer"),
                    {"robot": ParameterValue(LaunchConfiguration("robot"), value_type=str)},
                ],
            ),
        ]
    )
