"""The launch file compiles everywhere and builds its description where `launch` exists."""

import importlib.util
import py_compile
import sys
from pathlib import Path

import pytest

LAUNCH_FILE = (
    Path(__file__).resolve().parents[2]
    / "src"
    / "rhothetaphi_bringup"
    / "launch"
    / "paper_experiment.launch.py"
)


def test_launch_file_compiles():
    py_compile.compile(str(LAUNCH_FILE), doraise=True)


def test_launch_description_starts_both_nodes():
    pytest.importorskip("launch")
    pytest.importorskip("launch_ros")
    spec = importlib.util.spec_from_file_location("paper_experiment_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    from launch_ros.actions import Node

    nodes = [entity for entity in description.entities if isinstance(entity, Node)]
    assert sorted(node.node_executable for node in nodes) == ["composed", "controller", "simulator"]


class _Recorded:
    """A stand-in for a launch / launch_ros class: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs

    def __repr__(self):
        return f"{type(self).__name__}{self.args}{self.kwargs}"


def _stub_launch_modules(monkeypatch):
    """Minimal `launch` and `launch_ros` (not installed here) whose classes record what the
    launch file builds, so its description is checked without a full ROS 2 install."""
    import types

    modules = {}
    for name, classes in {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument"],
        "launch.conditions": ["IfCondition", "UnlessCondition"],
        "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution"],
        "launch_ros": [],
        "launch_ros.actions": ["Node"],
        "launch_ros.substitutions": ["FindPackageShare"],
    }.items():
        module = types.ModuleType(name)
        for cls in classes:
            setattr(module, cls, type(cls, (_Recorded,), {}))
        modules[name] = module
        monkeypatch.setitem(sys.modules, name, module)
    return modules


def _load_launch_description(monkeypatch):
    _stub_launch_modules(monkeypatch)
    spec = importlib.util.spec_from_file_location("paper_experiment_launch_stubbed", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description().args[0]


def _config_name(substitution) -> str:
    return type(substitution).__name__ + ":" + str(substitution.args[0])


def test_composed_argument_starts_one_process_instead_of_two(monkeypatch):
    """composed:=true starts the `composed` executable (both nodes, one process) with both
    parameter files and the simulator's mode given to the simulator alone; the default
    starts the two executables as before."""
    entities = _load_launch_description(monkeypatch)
    arguments = {
        e.args[0]: e.kwargs["default_value"]
        for e in entities
        if type(e).__name__ == "DeclareLaunchArgument"
    }
    assert arguments["composed"] == "false"
    nodes = {e.kwargs["executable"]: e for e in entities if type(e).__name__ == "Node"}
    assert sorted(nodes) == ["composed", "controller", "simulator"]
    composed = nodes["composed"]
    assert composed.kwargs["package"] == "rhothetaphi_bringup"
    assert "name" not in composed.kwargs  # a name would rename both nodes
    condition = composed.kwargs["condition"]
    assert type(condition).__name__ == "IfCondition"
    assert _config_name(condition.args[0]) == "LaunchConfiguration:composed"
    for separate in ("simulator", "controller"):
        condition = nodes[separate].kwargs["condition"]
        assert type(condition).__name__ == "UnlessCondition"
        assert _config_name(condition.args[0]) == "LaunchConfiguration:composed"
    assert [_config_name(p) for p in composed.kwargs["parameters"]] == [
        "LaunchConfiguration:simulator_params",
        "LaunchConfiguration:controller_params",
    ]
    ros_arguments = composed.kwargs["ros_arguments"]
    assert ros_arguments[0] == "-p"
    prefix, mode = ros_arguments[1]
    assert prefix == "simulator:mode:=" and _config_name(mode) == "LaunchConfiguration:mode"
