"""Fixtures of the control tests: RHOTHETAPHI as the closed-form model (fast, exact)."""

import importlib.metadata
import math

import numpy as np
import pytest
from rhothetaphi_model.closed_form import RhothetaphiClosedForm
from rhothetaphi_ros.parameter_files import packaged_config_file, read_ros_parameters

#: The paper's §5 experiment: the controller parameters of rhothetaphi_bringup's controller.yaml
#: (the built-in defaults name no robot: no tasks, gravity compensation and damping only).
PAPER = read_ros_parameters(packaged_config_file("controller.yaml"), "controller")
#: The Franka Panda of the example-robot-data package (7 revolute joints + mimic fingers).
PANDA_URDF = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
)
PAPER_START = np.array([-math.pi / 2, 0.0, 0.5])
PAPER_SIM = {
    "dt": 0.001,
    "integrator": "rk4",
    "initial_positions": PAPER_START.tolist(),
    "initial_velocities": [0.0, 0.0, 0.0],
}


@pytest.fixture(scope="session")
def robot():
    return RhothetaphiClosedForm()


@pytest.fixture(scope="session")
def unlimited_robot():
    """RHOTHETAPHI without effort limits: the control law is applied unclamped."""
    return RhothetaphiClosedForm(effort_limits=(math.inf, math.inf, math.inf))


@pytest.fixture(scope="session")
def paper_parameters(robot):
    from rhothetaphi_control import ControllerParameters

    return ControllerParameters.from_dict(robot, PAPER)


@pytest.fixture(scope="session")
def panda():
    from rhothetaphi_model import load_robot

    return load_robot(PANDA_URDF)
