"""The launch file compiles everywhere and builds its description where `launch` exists.

Where `launch` is absent (these wheels), its description is built against stand-ins of the
launch classes it uses, which record their arguments: which nodes it starts, with which
parameters, with and without robot_state_publisher installed.
"""

import importlib.util
import py_compile
import sys
import types
from pathlib import Path

import pytest

LAUNCH_FILE = (
    Path(__file__).resolve().parents[2]
    / "src"
    / "rhothetaphi_bringup"
    / "launch"
    / "paper_experiment.launch.py"
)


def load_launch_module():
    spec = importlib.util.spec_from_file_location("paper_experiment_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_launch_file_compiles():
    py_compile.compile(str(LAUNCH_FILE), doraise=True)


def test_launch_description_starts_both_nodes():
    pytest.importorskip("launch")
    pytest.importorskip("launch_ros")
    module = load_launch_module()
    description = module.generate_launch_description()
    from launch_ros.actions import Node

    nodes = [entity for entity in description.entities if isinstance(entity, Node)]
    executables = sorted(node.node_executable for node in nodes)
    assert {"composed", "controller", "simulator"} <= set(executables)
    assert ("robot_state_publisher" in executables) == module.package_available(
        "robot_state_publisher"
    )


class Recorded:
    """A stand-in launch class: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs

    def __eq__(self, other):
        return type(self) is type(other) and (self.args, self.kwargs) == (other.args, other.kwargs)

    def __repr__(self):
        return f"{type(self).__name__}{self.args}{self.kwargs}"


@pytest.fixture
def stand_in_launch(monkeypatch):
    """Modules launch, launch_ros and their submodules made of Recorded classes."""
    classes = {}
    layout = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument"],
        "launch.conditions": ["IfCondition", "UnlessCondition"],
        "launch.substitutions": ["Command", "LaunchConfiguration", "PathJoinSubstitution"],
        "launch_ros": [],
        "launch_ros.actions": ["Node"],
        "launch_ros.parameter_descriptions": ["ParameterValue"],
        "launch_ros.substitutions": ["FindPackageShare"],
    }
    for name, members in layout.items():
        module = types.ModuleType(name)
        for member in members:
            classes[member] = type(member, (Recorded,), {})
            setattr(module, member, classes[member])
        monkeypatch.setitem(sys.modules, name, module)
    return types.SimpleNamespace(**classes)


def built(stand_in_launch, installed):
    module = load_launch_module()
    module.package_available = lambda name: name in installed
    description = module.generate_launch_description()
    (entities,) = description.args
    nodes = {
        e.kwargs["executable"]: e.kwargs
        for e in entities
        if isinstance(e, Recorded) and type(e).__name__ == "Node"
    }
    arguments = {
        e.args[0]: e.kwargs["default_value"]
        for e in entities
        if type(e).__name__ == "DeclareLaunchArgument"
    }
    return nodes, arguments


def test_robot_state_publisher_gets_the_urdf_and_sim_time_and_feeds_the_controller(
    stand_in_launch,
):
    s = stand_in_launch
    nodes, arguments = built(s, {"robot_state_publisher", "rviz2"})
    assert set(nodes) == {"simulator", "controller", "composed", "robot_state_publisher", "rviz2"}
    from rhothetaphi_description import RVIZ_FILE, URDF_FILE

    share = s.FindPackageShare("rhothetaphi_description")
    assert arguments["urdf"] == s.PathJoinSubstitution([share, *URDF_FILE.parts])
    urdf_text = s.ParameterValue(s.Command(["cat ", s.LaunchConfiguration("urdf")]), value_type=str)
    (publisher,) = nodes["robot_state_publisher"]["parameters"]
    assert publisher == {"robot_description": urdf_text, "use_sim_time": True}
    simulator = nodes["simulator"]["parameters"][1]
    assert simulator["robot_description"] == urdf_text and simulator["robot_description_file"] == ""
    controller = nodes["controller"]["parameters"][1]
    assert controller == {
        "robot_description_source": "topic",
        "robot_description": "",
        "robot_description_file": "",
    }
    rviz = nodes["rviz2"]
    assert rviz["arguments"] == [
        "-d",
        s.PathJoinSubstitution([share, *RVIZ_FILE.parts]),
    ]
    assert rviz["condition"] == s.IfCondition(s.LaunchConfiguration("rviz"))
    assert arguments["rviz"] == "false"


def test_without_robot_state_publisher_the_controller_takes_the_urdf_as_a_parameter(
    stand_in_launch,
):
    s = stand_in_launch
    nodes, _ = built(s, set())
    assert set(nodes) == {"simulator", "controller", "composed"}
    urdf_text = s.ParameterValue(s.Command(["cat ", s.LaunchConfiguration("urdf")]), value_type=str)
    controller = nodes["controller"]["parameters"][1]
    assert controller == {"robot_description": urdf_text, "robot_description_file": ""}


def test_composed_argument_starts_one_process_instead_of_two(stand_in_launch):
    """composed:=true starts the `composed` executable (both nodes, one process) with both
    parameter files, the URDF text for both nodes and the simulator's mode given to the
    simulator alone; the default starts the two executables as before."""
    s = stand_in_launch
    nodes, arguments = built(s, {"robot_state_publisher"})
    assert arguments["composed"] == "false"
    composed = nodes["composed"]
    assert composed["package"] == "rhothetaphi_bringup"
    assert "name" not in composed  # a name would rename both nodes
    switch = s.LaunchConfiguration("composed")
    assert composed["condition"] == s.IfCondition(switch)
    for separate in ("simulator", "controller"):
        assert nodes[separate]["condition"] == s.UnlessCondition(switch)
    urdf_text = s.ParameterValue(s.Command(["cat ", s.LaunchConfiguration("urdf")]), value_type=str)
    assert composed["parameters"] == [
        s.LaunchConfiguration("simulator_params"),
        s.LaunchConfiguration("controller_params"),
        {"robot_description": urdf_text, "robot_description_file": ""},
    ]
    assert composed["ros_arguments"] == ["-p", ["simulator:mode:=", s.LaunchConfiguration("mode")]]
