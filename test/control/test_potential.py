"""Task values, Jacobians, Q_p = -dU/dq and the Gauss-Newton Hessian K."""

import math

import numpy as np
import pytest
from rhothetaphi_control.potential import Potential
from rhothetaphi_control.tasks import TaskSet, parse_task

from rhothetaphi_control import ControllerParameters

MIXED = {
    "y_tasks": ["point telescope y 0.0 0.29 0.0", "point elevation z 0.1 0.2 0.3"],
    "z_tasks": ["joint alpha2", "limit_margin x3", "point telescope x", "limit_margin alpha1"],
    "y_goal": [0.3, 0.05],
    "z_goal": [0.5, 0.2, -0.2, 1.0],
    "y_weights": [10.0, 3.0],
    "z_weights": [10.0, 50.0, 7.0, 2.0],
}


def _potential(robot, p, q):
    return Potential.from_parameters(p).evaluate(robot, q)


def test_paper_goal_variable_is_eq_11(robot):
    tasks = TaskSet((parse_task(robot, "point telescope y 0.0 0.29 0.0"),))
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(robot.lower_limits, robot.upper_limits)
        values, _ = tasks.evaluate(robot, q)
        assert values[0] == pytest.approx(
            (q[2] + 0.29) * math.cos(q[0]) * math.cos(q[1]), abs=1e-12
        )


def test_potential_force_is_minus_gradient_of_u(robot):
    p = ControllerParameters.from_dict(robot, MIXED)
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(robot.lower_limits + 0.1, robot.upper_limits - 0.1)
        terms = _potential(robot, p, q)
        gradient = np.array(
            [
                (
                    _potential(robot, p, q + h * e).potential
                    - _potential(robot, p, q - h * e).potential
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(terms.force, -gradient, rtol=1e-7, atol=1e-7)


def test_task_jacobians_match_finite_differences(robot):
    p = ControllerParameters.from_dict(robot, MIXED)
    tasks = TaskSet(p.y_tasks.tasks + p.z_tasks.tasks)
    q = np.array([0.3, -0.4, 0.7])
    _, jacobian = tasks.evaluate(robot, q)
    h = 1e-6
    numeric = np.column_stack(
        [
            (tasks.evaluate(robot, q + h * e)[0] - tasks.evaluate(robot, q - h * e)[0]) / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(jacobian, numeric, atol=1e-8)


def test_gauss_newton_hessian_is_exact_hessian_at_a_met_goal(robot, paper_parameters):
    """Where every task error is zero the second-derivative terms vanish: K = d2U/dq2."""
    p = paper_parameters
    a1 = -math.acos(0.5 / ((0.634 + 0.29) * math.cos(math.pi / 4)))
    q = np.array([a1, math.pi / 4, 0.634])
    terms = _potential(robot, p, q)
    assert terms.potential < 1e-20
    h = 1e-6
    hessian = np.column_stack(
        [
            -(_potential(robot, p, q + h * e).force - _potential(robot, p, q - h * e).force)
            / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(terms.gauss_newton_hessian(), hessian, atol=1e-6)


def test_gauss_newton_hessian_is_positive_semidefinite(robot):
    p = ControllerParameters.from_dict(robot, MIXED)
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(robot.lower_limits, robot.upper_limits)
        K = _potential(robot, p, q).gauss_newton_hessian()
        np.testing.assert_allclose(K, K.T, atol=1e-12)
        assert np.linalg.eigvalsh(K).min() > -1e-9


def test_limit_margin_is_zero_at_limits_and_quarter_range_in_the_middle(robot):
    task = parse_task(robot, "limit_margin x3")
    lower, upper = robot.lower_limits[2], robot.upper_limits[2]
    for x3, expected in ((lower, 0.0), (upper, 0.0), ((lower + upper) / 2, (upper - lower) / 4)):
        assert task.value(robot, np.array([0.0, 0.0, x3])) == pytest.approx(expected, abs=1e-15)
    assert task.reach == pytest.approx((0.0, (upper - lower) / 4))
    # near a limit the margin is about the distance to it
    assert task.value(robot, np.array([0.0, 0.0, lower + 1e-3])) == pytest.approx(1e-3, rel=1e-3)


def test_point_reach_is_the_coordinate_range_over_the_joint_box(robot):
    """End point y = (x3 + l') cos a1 cos a2: range +-(1.268 + 0.29); z of the gimbal point 0."""
    end_y = parse_task(robot, "point telescope y 0.0 0.29 0.0")
    assert end_y.reach == pytest.approx((-1.558, 1.558), abs=1e-6)
    end_z = parse_task(robot, "point telescope z 0.0 0.29 0.0")
    assert end_z.reach == pytest.approx((-1.558, 1.558), abs=1e-6)
    telescope_origin_x = parse_task(robot, "point telescope x")
    assert telescope_origin_x.reach == pytest.approx((-1.268, 1.268), abs=1e-6)
