"""The launch file compiles everywhere and builds its description where `launch` exists."""

import importlib.util
import py_compile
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
    assert sorted(node.node_executable for node in nodes) == ["controller", "simulator"]
