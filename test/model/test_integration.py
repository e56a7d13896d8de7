"""integrate_step: accuracy order, effort clamping, hard stops, finite-state guarantee."""

import dataclasses

import numpy as np
import pytest
from rhothetaphi_model.integration import INTEGRATORS, NonFiniteStateError, integrate_step

from rhothetaphi_model import (
    RhothetaphiClosedForm,
    TreeRobot,
    default_robot_file,
    read_robot_description,
)

MODEL = RhothetaphiClosedForm()
Q0 = np.array([0.2, 0.3, 0.6])
QD0 = np.array([0.4, -0.3, 0.2])


def run(method, dt, seconds=0.2, tau=(0.0, 0.0, 0.0)):
    q, qd = Q0, QD0
    for _ in range(round(seconds / dt)):
        q, qd = integrate_step(MODEL, q, qd, np.asarray(tau), dt, method)
    return q, qd


def test_method_names():
    assert INTEGRATORS == ("rk4", "semi_implicit_euler")


@pytest.mark.parametrize(("method", "order"), [("rk4", 4), ("semi_implicit_euler", 1)])
def test_convergence_order(method, order):
    reference, _ = run("rk4", 1e-4)
    error_coarse = np.abs(run(method, 4e-3)[0] - reference).max()
    error_fine = np.abs(run(method, 2e-3)[0] - reference).max()
    observed = np.log2(error_coarse / error_fine)
    assert observed == pytest.approx(order, abs=0.4)


def test_effort_is_clamped_to_limits():
    huge = np.array([1e6, -1e6, 1e6])
    clamped = np.array([60.0, -80.0, 80.0])
    assert np.array_equal(MODEL.effort_limits, [60.0, 80.0, 80.0])
    for method in INTEGRATORS:
        a = integrate_step(MODEL, Q0, QD0, huge, 1e-3, method)
        b = integrate_step(MODEL, Q0, QD0, clamped, 1e-3, method)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])


def test_hard_stop_clamps_position_and_removes_velocity_into_stop():
    q = np.array([0.0, 0.0, 1.2675])  # telescope almost fully out, moving out
    qd = np.array([0.0, 0.0, 1.0])
    q_next, qd_next = integrate_step(MODEL, q, qd, np.zeros(3), 1e-2)
    assert q_next[2] == 1.268
    assert qd_next[2] == 0.0
    # at the stop, a force pulling away from it is free to act
    q_next2, qd_next2 = integrate_step(MODEL, q_next, qd_next, np.array([0, 0, -10.0]), 1e-2)
    assert q_next2[2] < 1.268 and qd_next2[2] < 0.0
    # lower stop
    q_low, qd_low = integrate_step(MODEL, [0, 0, 0.001], [0, 0, -1.0], np.zeros(3), 1e-2)
    assert q_low[2] == 0.0 and qd_low[2] == 0.0


def test_inputs_are_not_mutated_and_outputs_are_fresh():
    q, qd, tau = Q0.copy(), QD0.copy(), np.array([1.0, 2.0, 3.0])
    q_next, qd_next = integrate_step(MODEL, q, qd, tau, 1e-3)
    np.testing.assert_array_equal(q, Q0)
    np.testing.assert_array_equal(qd, QD0)
    assert q_next is not q and qd_next is not qd


@pytest.mark.parametrize(
    ("argument", "value", "message"),
    [
        ("q", [np.nan, 0, 0], "q must be finite"),
        ("qd", [0, np.inf, 0], "qd must be finite"),
        ("tau", [0, 0], r"tau must have shape \(3,\)"),
        ("dt", 0.0, "dt must be a finite number > 0"),
        ("dt", float("nan"), "dt must be a finite number > 0"),
        ("method", "euler", "method must be one of"),
    ],
)
def test_bad_input_raises_value_error(argument, value, message):
    arguments = dict(q=Q0, qd=QD0, tau=np.zeros(3), dt=1e-3, method="rk4")
    arguments[argument] = value
    with pytest.raises(ValueError, match=message):
        integrate_step(MODEL, **arguments)


def test_non_finite_result_raises_instead_of_returning():
    with pytest.raises(NonFiniteStateError, match="non-finite state"):
        integrate_step(MODEL, Q0, np.array([1e200, 1e200, 1e200]), np.zeros(3), 1.0)
    with pytest.raises(ValueError):  # NonFiniteStateError is a ValueError
        integrate_step(MODEL, Q0, np.array([1e200, 1e200, 1e200]), np.zeros(3), 1.0)


def test_a_model_error_is_not_reported_as_a_non_finite_state():
    """A singular A (massless leaf body) is the model's LinAlgError, not 'reduce dt'."""
    description = read_robot_description(default_robot_file())
    bodies = list(description.bodies)
    bodies[2] = dataclasses.replace(bodies[2], mass=0.0, inertia=np.zeros((3, 3)))
    robot = TreeRobot(dataclasses.replace(description, bodies=tuple(bodies)))
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite") as raised:
        integrate_step(robot, Q0, QD0, np.zeros(3), 1e-3)
    assert not isinstance(raised.value, NonFiniteStateError)
