"""The paper's experiment (§5): simulator and controller with the packaged parameter files.

    ros2 launch rhothetaphi_bringup paper_experiment.launch.py [mode:=lockstep]

Needs a full ROS 2 install (launch, launch_ros).  Without one, start the two nodes by hand
(docs/NODES.md).  Goals change live with `ros2 param set /controller y_goal "[0.6]"`.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare("rhothetaphi_bringup"), "config"])
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "mode", default_value="realtime", description="simulator mode: realtime or lockstep"
            ),
            DeclareLaunchArgument(
                "simulator_params",
                default_value=PathJoinSubstitution([config, "simulator.yaml"]),
                description="simulator parameter file",
            ),
            DeclareLaunchArgument(
                "controller_params",
                default_value=PathJoinSubstitution([config, "controller.yaml"]),
                description="controller parameter file",
            ),
            Node(
                package="rhothetaphi_sim",
                executable="simulator",
                name="simulator",
                output="screen",
                parameters=[
                    LaunchConfiguration("simulator_params"),
                    {"mode": LaunchConfiguration("mode")},
                ],
            ),
            Node(
                package="rhothetaphi_control",
                executable="controller",
                name="controller",
                output="screen",
                parameters=[LaunchConfiguration("controller_params")],
            ),
        ]
    )
