"""The paper's experiment (§5): simulator and controller with the packaged parameter files,
and the arm in RViz where robot_state_publisher is installed.

    ros2 launch rhothetaphi_bringup paper_experiment.launch.py [mode:=lockstep] [rviz:=true]
        [composed:=true]

`composed:=true` runs both nodes in one process on one executor (the `composed` executable of
rhothetaphi_bringup: same parameters, topics and services, no inter-process hop).
Needs a full ROS 2 install (launch, launch_ros).  Without one, start the two nodes by hand
(docs/NODES.md), or `rtp_run rhothetaphi_bringup composed ...`.  Goals change live with
`ros2 param set /controller y_goal "[0.6]"`.

The robot is the URDF `urdf:=` (default: rhothetaphi_description's urdf/rhothetaphi.urdf,
equal to the YAML description the parameter files name): the simulator takes its text as
`robot_description`.  Where robot_state_publisher is installed it runs too (use_sim_time: TF
follows the simulator's /clock) and publishes the URDF on /robot_description, where the
controller takes it (`robot_description_source: topic`, as the ros2_control controller
manager does) and RViz finds it (`rviz:=true` starts rviz2 with rhothetaphi_description's
rviz/rhothetaphi.rviz); without it the controller takes the text as a parameter too.  The
composed process gives the text to both nodes as a parameter (one process, no topic hop).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import Command, LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def package_available(name: str) -> bool:
    """True if the ROS package `name` is installed (ament index)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        get_package_share_directory(name)
    except PackageNotFoundError:
        return False
    return True


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare("rhothetaphi_bringup"), "config"])
    description = FindPackageShare("rhothetaphi_description")
    mode = LaunchConfiguration("mode")
    simulator_params = LaunchConfiguration("simulator_params")
    controller_params = LaunchConfiguration("controller_params")
    composed = LaunchConfiguration("composed")
    urdf = LaunchConfiguration("urdf")
    # The URDF text, read when the launch runs (as robot_state_publisher's launch files do).
    robot_description = ParameterValue(Command(["cat ", urdf]), value_type=str)
    state_publisher = package_available("robot_state_publisher")
    if state_publisher:
        controller_robot = {"robot_description_source": "topic", "robot_description": ""}
    else:
        controller_robot = {"robot_description": robot_description}
    entities = [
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
        DeclareLaunchArgument(
            "urdf",
            default_value=PathJoinSubstitution([description, "urdf", "rhothetaphi.urdf"]),
            description="URDF of the robot (simulator, controller, robot_state_publisher)",
        ),
        DeclareLaunchArgument(
            "rviz", default_value="false", description="start rviz2 with the arm (true/false)"
        ),
        Node(
            package="rhothetaphi_sim",
            executable="simulator",
            name="simulator",
            output="screen",
            parameters=[
                simulator_params,
                {
                    "mode": mode,
                    "robot_description": robot_description,
                    "robot_description_file": "",
                },
            ],
            condition=UnlessCondition(composed),
        ),
        Node(
            package="rhothetaphi_control",
            executable="controller",
            name="controller",
            output="screen",
            parameters=[controller_params, {**controller_robot, "robot_description_file": ""}],
            condition=UnlessCondition(composed),
        ),
        # No `name`: it would rename both nodes.  Each reads its own file section; the mode goes
        # to the simulator alone (a plain `-p mode:=` would reach both nodes); the URDF text
        # reaches both (both declare robot_description).
        Node(
            package="rhothetaphi_bringup",
            executable="composed",
            output="screen",
            parameters=[
                simulator_params,
                controller_params,
                {"robot_description": robot_description, "robot_description_file": ""},
            ],
            ros_arguments=["-p", ["simulator:mode:=", mode]],
            condition=IfCondition(composed),
        ),
    ]
    if state_publisher:
        entities.append(
            Node(
                package="robot_state_publisher",
                executable="robot_state_publisher",
                name="robot_state_publisher",
                output="screen",
                parameters=[{"robot_description": robot_description, "use_sim_time": True}],
            )
        )
    if package_available("rviz2"):
        entities.append(
            Node(
                package="rviz2",
                executable="rviz2",
                name="rviz2",
                arguments=["-d", PathJoinSubstitution([description, "rviz", "rhothetaphi.rviz"])],
                parameters=[{"use_sim_time": True}],
                condition=IfCondition(LaunchConfiguration("rviz")),
            )
        )
    return LaunchDescription(entities)
