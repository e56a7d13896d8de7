"""Fixtures of the control tests: RHOTHETAPHI as the closed-form model (fast, exact)."""

import math

import numpy as np
import pytest
from rhothetaphi_model.closed_form import RhothetaphiClosedForm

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

    return ControllerParameters.from_dict(robot, {})
