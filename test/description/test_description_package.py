"""rhothetaphi_description: the URDF equals the YAML description; its ros2_control block, the
controllers file and the RViz config say what ros2_control, its controllers and RViz read."""

import math
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
import yaml
from ros2_control_parser import Ros2ControlParseError, parse_control_resources_from_urdf

import rhothetaphi_description as description
from rhothetaphi_model import default_robot_file, load_robot, robot_from_urdf

BRINGUP_CONFIG = default_robot_file().parents[3] / "rhothetaphi_bringup" / "config"
URDF = description.urdf_file().read_text()


@pytest.fixture(scope="module")
def yaml_robot():
    return load_robot(default_robot_file())


def test_files_are_in_the_source_package():
    for path in (description.urdf_file(), description.controllers_file(), description.rviz_file()):
        assert path.is_file() and "src/rhothetaphi_description" in str(path)


def test_the_urdf_is_the_yaml_description(yaml_robot):
    """Same joints, limits, A(q), Christoffel symbols and gravity to 1e-12 at random states."""
    urdf = load_robot(description.urdf_file())
    assert urdf.joint_names == yaml_robot.joint_names
    assert urdf.body_names == yaml_robot.body_names
    assert urdf.joint_types == yaml_robot.joint_types
    for limits in ("lower_limits", "upper_limits", "velocity_limits", "effort_limits", "lengths"):
        np.testing.assert_array_equal(getattr(urdf, limits), getattr(yaml_robot, limits))
    assert not urdf.joint_damping.any() and not urdf.joint_friction.any()
    rng = np.random.default_rng(12)
    lower, upper = yaml_robot.lower_limits, yaml_robot.upper_limits
    for _ in range(20):
        q = rng.uniform(lower, upper)
        qd = rng.normal(size=3)
        for name in ("inertia", "christoffel", "gravity"):
            np.testing.assert_allclose(
                getattr(urdf, name)(q), getattr(yaml_robot, name)(q), rtol=1e-12, atol=1e-12
            )
        np.testing.assert_allclose(
            urdf.coriolis(q, qd), yaml_robot.coriolis(q, qd), rtol=1e-12, atol=1e-12
        )
        # the paper's end point y1: (0, 0.29, 0) on the telescope, in both
        np.testing.assert_allclose(
            urdf.point(q, "telescope", (0.0, 0.29, 0.0)),
            yaml_robot.point(q, "telescope", (0.0, 0.29, 0.0)),
            atol=1e-12,
        )


def test_the_controller_evaluates_the_urdf_in_closed_form():
    """Equal to the paper's arm, so the nodes use the closed form with it too."""
    from rhothetaphi_model.closed_form import RhothetaphiClosedForm, paper_closed_form

    assert isinstance(paper_closed_form(robot_from_urdf(URDF)), RhothetaphiClosedForm)


def test_a_urdf_with_a_tool_frame_keeps_the_generic_model_whose_tasks_may_name_it():
    """The same arm with a fixed `tip` link: the closed form knows no `tip`, so a controller
    swapping it in would refuse the task `point tip y` (it did: unknown body 'tip')."""
    from rhothetaphi_control.tasks import parse_task
    from rhothetaphi_model.closed_form import paper_closed_form

    tip = (
        '<link name="tip"/><joint name="tip_joint" type="fixed"><parent link="telescope"/>'
        '<child link="tip"/><origin xyz="0 0.29 0"/></joint></robot>'
    )
    robot = robot_from_urdf(URDF.replace("</robot>", tip))
    assert paper_closed_form(robot) is None
    parse_task(robot, "point tip y 0 0 0")


def moving_joints(text):
    root = ElementTree.fromstring(text)
    return [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]


def root_link(text):
    root = ElementTree.fromstring(text)
    children = {j.find("child").get("link") for j in root.findall("joint")}
    (name,) = [n for n in (link.get("name") for link in root.findall("link")) if n not in children]
    return name


def test_ros2_control_block_lists_every_joint_with_effort_in_position_velocity_out(yaml_robot):
    (hardware,) = parse_control_resources_from_urdf(URDF)
    assert hardware.type == "system"
    assert hardware.plugin == description.SHIPPED_PLUGIN == "gz_ros2_control/GazeboSimSystem"
    assert [j.name for j in hardware.joints] == moving_joints(URDF) == list(yaml_robot.joint_names)
    for joint in hardware.joints:
        assert [i.name for i in joint.command_interfaces] == ["effort"], joint.name
        assert [i.name for i in joint.state_interfaces] == ["position", "velocity"], joint.name


def test_ros2_control_initial_positions_are_the_simulators():
    """initial_value of each position state interface: simulator.yaml's paper start."""
    simulator = yaml.safe_load((BRINGUP_CONFIG / "simulator.yaml").read_text())
    expected = simulator["simulator"]["ros__parameters"]["initial_positions"]
    (hardware,) = parse_control_resources_from_urdf(URDF)
    initial = [float(j.state_interfaces[0].parameters["initial_value"]) for j in hardware.joints]
    assert initial == expected


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (('<joint name="x3">\n      <command', '<joint name="x9">\n      <command'), "'x9' not"),
        (("<hardware>", "<plugins/><hardware>"), "invalid tag name 'plugins'"),
        (('type="system"', ""), "no attribute 'type'"),
        (("<plugin>gz_ros2_control/GazeboSimSystem</plugin>", ""), "Missing <plugin>"),
        (('<state_interface name="velocity"/>', "<state_interface/>"), "'state_interface'"),
        (
            ('<joint name="x3" type="prismatic">', '<joint name="x3" type="fixed">'),
            "Fixed joints do not make sense",
        ),
        (
            ('<command_interface name="effort"/>', '<command_interface name="velocity"/>' * 2),
            "declared twice",
        ),
    ],
)
def test_the_parser_check_refuses_what_ros2_control_refuses(change, message):
    broken = URDF.replace(*change, 1)
    assert broken != URDF
    with pytest.raises(Ros2ControlParseError, match=message):
        parse_control_resources_from_urdf(broken)


def test_controllers_file_names_the_broadcaster_and_our_effort_controller(yaml_robot):
    config = yaml.safe_load(description.controllers_file().read_text())
    manager = config["controller_manager"]["ros__parameters"]
    assert manager["joint_state_broadcaster"]["type"] == (
        "joint_state_broadcaster/JointStateBroadcaster"
    )
    assert manager["effort_controller"]["type"] == "effort_controllers/JointGroupEffortController"
    joints = config["effort_controller"]["ros__parameters"]["joints"]
    assert joints == list(yaml_robot.joint_names)  # the order our controller sends the effort in
    controller = yaml.safe_load((BRINGUP_CONFIG / "controller.yaml").read_text())
    assert manager["update_rate"] == controller["controller"]["ros__parameters"]["control_rate"]
    # every interface the effort controller claims is declared by the hardware
    (hardware,) = parse_control_resources_from_urdf(URDF)
    commands = {(j.name, i.name) for j in hardware.joints for i in j.command_interfaces}
    assert {(joint, "effort") for joint in joints} <= commands


def test_our_controller_publishes_on_the_effort_controllers_command_topic():
    """The JointGroupEffortController subscribes to ~/commands: /effort_controller/commands."""
    controller_node = pytest.importorskip("rhothetaphi_control.controller_node")
    simulator_node = pytest.importorskip("rhothetaphi_sim.simulator_node")
    config = yaml.safe_load(description.controllers_file().read_text())
    (name,) = [
        key
        for key, value in config["controller_manager"]["ros__parameters"].items()
        if isinstance(value, dict) and value["type"].startswith("effort_controllers/")
    ]
    assert controller_node.COMMAND_TOPIC == simulator_node.COMMAND_TOPIC == f"/{name}/commands"


def test_rviz_config_shows_the_robot_description_in_the_urdf_root_frame():
    config = yaml.safe_load(description.rviz_file().read_text())
    manager = config["Visualization Manager"]
    displays = {d["Class"]: d for d in manager["Displays"]}
    model = displays["rviz_default_plugins/RobotModel"]
    assert model["Enabled"] is True and model["Description Source"] == "Topic"
    topic = model["Description Topic"]
    assert topic["Value"] == "/robot_description"
    # robot_state_publisher publishes it once, transient local: a volatile reader misses it
    assert topic["Durability Policy"] == "Transient Local"
    assert topic["Reliability Policy"] == "Reliable"
    assert displays["rviz_default_plugins/TF"]["Enabled"] is True
    assert manager["Global Options"]["Fixed Frame"] == root_link(URDF) == description.ROOT_LINK


@pytest.mark.parametrize("sim", description.SIMS)
def test_each_simulators_urdf_is_the_same_robot_with_its_plugin(sim, tmp_path, yaml_robot):
    model = str(tmp_path / "scene.xml") if sim == "mujoco" else None
    text = description.robot_description(sim, mujoco_model=model)
    (hardware,) = parse_control_resources_from_urdf(text)
    assert hardware.plugin == description.HARDWARE_PLUGINS[sim]
    assert [j.name for j in hardware.joints] == moving_joints(text)
    robot = robot_from_urdf(text)
    q = np.array([0.3, -0.4, 0.7])
    np.testing.assert_allclose(robot.inertia(q), yaml_robot.inertia(q), rtol=1e-12)
    np.testing.assert_allclose(robot.gravity(q), yaml_robot.gravity(q), rtol=1e-12)
    root = ElementTree.fromstring(text)
    if sim == "gz":
        assert root_link(text) == "world"  # fixed to the world, else Gazebo's base would fall
        (plugin,) = root.findall("gazebo/plugin")
        assert plugin.get("name") == "gz_ros2_control::GazeboSimROS2ControlPlugin"
        assert plugin.get("filename") == "gz_ros2_control-system"
        assert plugin.find("parameters").text == str(description.controllers_file())
    else:
        assert root.find("gazebo") is None and root_link(text) == "base"
    if sim == "mujoco":
        assert hardware.parameters == {"mujoco_model": model}
    if sim == "rhothetaphi":
        assert text == URDF


def test_robot_description_refuses_unknown_sims_and_a_stray_mujoco_model():
    with pytest.raises(ValueError, match="expected one of rhothetaphi, gz, mujoco, mock"):
        description.robot_description("gazebo")
    with pytest.raises(ValueError, match="mujoco_model"):
        description.robot_description("mujoco")
    with pytest.raises(ValueError, match="mujoco_model"):
        description.robot_description("gz", mujoco_model="scene.xml")


def test_limits_in_the_urdf_are_the_documented_ones():
    robot = robot_from_urdf(URDF)
    assert robot.effort_limits.tolist() == [60.0, 80.0, 80.0]
    assert robot.upper_limits.tolist() == [math.pi, math.pi, 1.268]


def test_the_urdf_command_prints_the_urdf_or_a_parameter_file(tmp_path, capsys):
    from rhothetaphi_description.urdf import main

    assert main(["--sim", "mock"]) == 0
    assert capsys.readouterr().out == description.robot_description("mock")
    out = tmp_path / "rsp.yaml"
    assert main(["--sim", "gz", "--params-for", "robot_state_publisher", "-o", str(out)]) == 0
    data = yaml.safe_load(out.read_text())
    assert data == {
        "robot_state_publisher": {
            "ros__parameters": {
                "robot_description": description.robot_description("gz"),
                "use_sim_time": True,
            }
        }
    }
    assert main(["--sim", "mujoco"]) == 2
    assert "mujoco_model (an MJCF scene file) is needed" in capsys.readouterr().err
