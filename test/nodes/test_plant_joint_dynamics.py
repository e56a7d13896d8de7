"""The simulated plant applies the description's joint damping and friction (joint_dynamics,
on by default), not at all when off, and the closed form (no <dynamics>) is unchanged."""

import importlib.metadata

import numpy as np
import pytest
from rhothetaphi_model.integration import integrate_step
from rhothetaphi_model.joint_dynamics import JointDynamics
from rhothetaphi_sim.parameters import (
    SIMULATOR_PARAMETERS,
    SimulatorParameterError,
    SimulatorSettings,
)
from rhothetaphi_sim.plant import Plant

from rhothetaphi_model import RhothetaphiClosedForm, load_robot

XARM7 = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/xarm_description/urdf/xarm7.urdf"
)


def test_joint_dynamics_is_a_read_only_bool_on_by_default():
    (schema,) = [p for p in SIMULATOR_PARAMETERS if p.name == "joint_dynamics"]
    assert schema.default is True and schema.type == "bool" and schema.read_only
    assert SimulatorSettings.from_dict(RhothetaphiClosedForm(), {}).joint_dynamics is True
    with pytest.raises(SimulatorParameterError) as error:
        SimulatorSettings.from_dict(RhothetaphiClosedForm(), {"joint_dynamics": "yes"})
    assert error.value.parameter == "joint_dynamics"


def run_plant(robot, joint_dynamics, steps=200):
    settings = SimulatorSettings.from_dict(
        robot,
        {
            "joint_dynamics": joint_dynamics,
            "initial_velocities": [0.5] * robot.n,
        },
    )
    plant = Plant(robot, settings)
    plant.hold(robot.gravity(plant.q) * 0.5)
    plant.advance(steps)
    return plant


def test_plant_applies_the_xarm7_urdf_damping_and_friction_and_none_when_off():
    robot = load_robot(XARM7)
    on = run_plant(robot, True)
    off = run_plant(robot, False)
    assert on.joint_dynamics.damping.tolist() == [10, 10, 5, 5, 5, 2, 2]
    assert off.joint_dynamics is None
    q, qd = np.zeros(7), np.full(7, 0.5)
    q_bare, qd_bare = q, qd
    tau = robot.gravity(q) * 0.5
    dynamics = JointDynamics.of(robot)
    for _ in range(200):
        q, qd = integrate_step(robot, q, qd, tau, 1e-3, joint_dynamics=dynamics)
        q_bare, qd_bare = integrate_step(robot, q_bare, qd_bare, tau, 1e-3)
    assert (on.q == q).all() and (on.qd == qd).all()
    assert (off.q == q_bare).all() and (off.qd == qd_bare).all()
    assert np.abs(on.qd).max() < np.abs(off.qd).max()


def test_closed_form_plant_is_unchanged_by_joint_dynamics():
    robot = RhothetaphiClosedForm()
    on, off = run_plant(robot, True), run_plant(robot, False)
    assert not on.joint_dynamics.active
    assert (on.q == off.q).all() and (on.qd == off.qd).all()


def test_the_simulator_node_declares_joint_dynamics_read_only():
    rclpy = pytest.importorskip("rclpy")
    from rhothetaphi_sim.simulator_node import SimulatorNode

    rclpy.init(args=["simulator", "--ros-args", "-p", "joint_dynamics:=false"])
    try:
        node = SimulatorNode()
        try:
            assert node.get_parameter("joint_dynamics").value is False
            (descriptor,) = node.describe_parameters(["joint_dynamics"])
            assert descriptor.read_only
            assert node.settings.joint_dynamics is False and node.plant.joint_dynamics is None
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
