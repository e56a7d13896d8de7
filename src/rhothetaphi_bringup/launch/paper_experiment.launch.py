"""The paper's experiment (§5): simulator and controller with the packaged parameter files.

    ros2 launch rhothetaphi_bringup paper_experiment.launch.py [mode:=lockstep] [composed:=true]

`composed:=true` runs both nodes in one process on one executor (the `composed` executable of
rhothetaphi_bringup: same parameters, topics and services, no inter-process hop).
Needs a full ROS 2 install (launch, launch_ros).  Without one, start the two nodes by hand
(docs/NODES.md), or `rtp_run rhothetaphi_bringup composed ...`.  Goals change live with
`ros2 param set /controller y_goal "[0.6]"`.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare("rhothetaphi_bringup"), "config"])
    mode = LaunchConfiguration("mode")
    simulator_params = LaunchConfiguration("simulator_params")
    controller_params = LaunchConfiguration("controller_params")
    composed = LaunchConfiguration("composed")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "mode", default_value="realtime", description="simulator mode: realtime or lockstep"
            ),
            DeclareLaunchArgument(
                "composed",
                default_value="false",
                description="true: simulator and controller in one process (`composed`)",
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
                parameters=[simulator_params, {"mode": mode}],
                condition=UnlessCondition(composed),
            ),
            Node(
                package="rhothetaphi_control",
                executable="controller",
                name="controller",
                output="screen",
                parameters=[controller_params],
                condition=UnlessCondition(composed),
            ),
            # No `name`: it would rename both nodes.  Each reads its own file section; the
            # mode goes to the simulator alone (a plain `-p mode:=` would reach both nodes).
            Node(
                package="rhothetaphi_bringup",
                executable="composed",
                output="screen",
                parameters=[simulator_params, controller_params],
                ros_arguments=["-p", ["simulator:mode:=", mode]],
                condition=IfCondition(composed),
            ),
        ]
    )
