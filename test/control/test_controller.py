"""Controller.compute: the control law's parts, clamping, purity; the paper's experiment and
the prioritized mode on a conflicting goal."""

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER, PAPER_SIM
from rhothetaphi_bringup.offline import run_closed_loop

from rhothetaphi_control import Controller, ControllerParameters

# The minimum on the starting side: (0.634 + 0.29) cos(a1) cos(pi/4) = 0.5, a1 < 0.
ALPHA1_STARTING_SIDE = -math.acos(0.5 / ((0.634 + 0.29) * math.cos(math.pi / 4)))


def test_alpha1_minimum_is_minus_0_699():
    assert pytest.approx(-0.699, abs=5e-4) == ALPHA1_STARTING_SIDE


def test_effort_is_sum_of_parts_and_parts_follow_the_law(robot, paper_parameters):
    controller = Controller(robot, paper_parameters)
    q, qd = np.array([-1.2, 0.3, 0.55]), np.array([0.2, -0.1, 0.05])
    out = controller.compute(q, qd)
    np.testing.assert_allclose(out.effort_damping, -out.damping_matrix @ qd, atol=1e-14)
    np.testing.assert_allclose(out.effort_gravity, robot.gravity(q), atol=1e-14)
    np.testing.assert_allclose(
        out.effort, out.effort_potential + out.effort_damping + out.effort_gravity, atol=1e-14
    )
    assert out.kinetic_energy == pytest.approx(robot.kinetic_energy(q, qd), rel=1e-12)
    assert not out.any_saturated


def test_compute_is_pure(robot, paper_parameters):
    controller = Controller(robot, paper_parameters)
    q, qd = np.array([-1.2, 0.3, 0.55]), np.array([0.2, -0.1, 0.05])
    first = controller.compute(q, qd)
    controller.compute(np.zeros(3), np.ones(3))
    second = Controller(robot, paper_parameters).compute(q.copy(), qd.copy())
    for name in ("effort", "effort_potential", "effort_damping", "y", "z"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


def test_no_gravity_compensation_gives_zero_gravity_part(robot, paper_parameters):
    p = paper_parameters.with_updates(robot, {"gravity_compensation": False})
    out = Controller(robot, p).compute(np.array([-1.2, 0.3, 0.55]), np.zeros(3))
    np.testing.assert_array_equal(out.effort_gravity, np.zeros(3))


def test_effort_is_clamped_and_saturation_reported(robot, paper_parameters):
    p = paper_parameters.with_updates(robot, {"z_weights": [10.0, 5000.0]})
    out = Controller(robot, p).compute(np.array([-1.2, 0.3, 0.0]), np.array([0.0, 0.0, -3.0]))
    limits = robot.effort_limits
    assert out.saturated.tolist() == [False, False, True]
    assert out.effort[2] == pytest.approx(limits[2])
    assert abs(out.effort_potential[2] + out.effort_damping[2] + out.effort_gravity[2]) > limits[2]


def test_bad_state_is_rejected(robot, paper_parameters):
    controller = Controller(robot, paper_parameters)
    with pytest.raises(ValueError, match="q must have shape"):
        controller.compute(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="qd must be finite"):
        controller.compute(np.zeros(3), np.array([0.0, math.nan, 0.0]))


def test_paper_experiment_converges_to_the_starting_side_minimum(robot, paper_parameters):
    trajectory = run_closed_loop(robot, paper_parameters, PAPER_SIM, 20.0)
    final_q = trajectory.q[-1]
    assert abs(trajectory.y[-1, 0] - 0.5) < 1e-4
    assert abs(final_q[1] - math.pi / 4) < 1e-4
    assert abs(final_q[2] - 0.634) < 1e-4
    assert final_q[0] == pytest.approx(ALPHA1_STARTING_SIDE, abs=1e-4)
    assert trajectory.converged[-1]


CONFLICT = {"z_goal": [math.pi / 4, 0.2]}


def test_prioritized_meets_a_conflicting_goal_exactly_weighted_sum_misses(robot, paper_parameters):
    weighted = paper_parameters.with_updates(robot, CONFLICT)
    prioritized = weighted.with_updates(robot, {"task_mode": "prioritized"})
    missed = run_closed_loop(robot, weighted, PAPER_SIM, 20.0)
    met = run_closed_loop(robot, prioritized, PAPER_SIM, 20.0)
    assert abs(met.y[-1, 0] - 0.5) < 1e-6
    assert np.abs(met.qd[-1]).max() < 1e-4
    assert abs(missed.y[-1, 0] - 0.5) > 1e-2
    # at rest on the goal manifold with the projected potential force stationary
    assert met.converged[-1]


def test_generic_robot_description_gives_the_same_control(robot, paper_parameters):
    """The node loads the YAML TreeRobot; the control law must not depend on the model class."""
    from rhothetaphi_model import default_robot_file, load_robot

    generic = load_robot(default_robot_file())
    parameters = ControllerParameters.from_dict(generic, paper_parameters.as_dict())
    rng = np.random.default_rng(8)
    for mode in ("critical", "diagonal"):
        for task_mode in ("weighted_sum", "prioritized"):
            change = {"damping.mode": mode, "task_mode": task_mode}
            closed = Controller(robot, paper_parameters.with_updates(robot, change))
            tree = Controller(generic, parameters.with_updates(generic, change))
            for _ in range(10):
                q = rng.uniform(robot.lower_limits, robot.upper_limits)
                qd = rng.normal(size=3)
                np.testing.assert_allclose(
                    tree.compute(q, qd).effort, closed.compute(q, qd).effort, rtol=1e-9, atol=1e-9
                )


def test_parameters_validated_for_another_robot_are_rejected(paper_parameters):
    """Task reaches and joint indices belong to the robot they were parsed for: a robot whose
    telescope stops at 0.6 must not run with z_goal 0.634 checked against x3 <= 1.268."""
    from rhothetaphi_model.closed_form import RhothetaphiClosedForm

    short = RhothetaphiClosedForm(upper_limits=(math.pi, math.pi, 0.6))
    with pytest.raises(ValueError, match="validated for another robot"):
        Controller(short, paper_parameters)
    controller = Controller(
        short, ControllerParameters.from_dict(short, {**PAPER, "z_goal": [0.7, 0.5]})
    )
    with pytest.raises(ValueError, match="validated for another robot"):
        controller.set_parameters(paper_parameters)
    assert controller.parameters.z_goal.tolist() == [0.7, 0.5]


def test_null_space_projector_is_dynamically_consistent(robot):
    """prioritized.py's claims: J_y A^-1 N^T = 0 (no y acceleration from rest), N^T is a
    projector that removes every goal force J_y^T f and keeps forces with J_y A^-1 f = 0."""
    from rhothetaphi_control.prioritized import null_space_projector

    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(robot.lower_limits + 0.2, robot.upper_limits - 0.2)
        A = robot.inertia(q)
        J = robot.point_jacobian(q, "telescope", np.array([0.0, 0.29, 0.0]))[:2]  # x and y
        N_T = null_space_projector(J, A)
        # the 1e-9 relative Tikhonov term leaves residuals of order 1e-9 cond(J A^-1 J^T)
        tolerance = 1e-8 * np.linalg.cond(J @ np.linalg.solve(A, J.T))
        np.testing.assert_allclose(J @ np.linalg.solve(A, N_T), 0.0, atol=tolerance)
        np.testing.assert_allclose(N_T @ N_T, N_T, atol=tolerance)
        np.testing.assert_allclose(N_T @ J.T, 0.0, atol=tolerance)
        kept = A @ np.cross(J[0], J[1])  # J A^-1 kept = 0
        np.testing.assert_allclose(N_T @ kept, kept, atol=tolerance * np.abs(kept).max())
    np.testing.assert_array_equal(null_space_projector(np.zeros((0, 3)), A), np.eye(3))


SLIDER = (Path(__file__).resolve().parents[1] / "robots" / "slider.yaml").read_text()
#: Slider parameters: A(q) = diag(m j2^2, m) is singular at j2 = 0, outside the joint range
#: (a finite state the reader accepts, where the critical damping's eigenproblem fails).
SLIDER_PARAMETERS = {
    "y_tasks": ["joint j2"],
    "z_tasks": ["joint j1"],
    "y_goal": [0.5],
    "z_goal": [0.0],
    "y_weights": [10.0],
    "z_weights": [10.0],
    "damping.gains": [1.0, 2.0],
}


def test_fallback_effort_brakes_against_gravity_and_is_always_finite(
    robot, unlimited_robot, paper_parameters
):
    controller = Controller(robot, paper_parameters)
    q, qd = np.array([-1.2, 0.3, 0.55]), np.array([0.2, -0.1, 0.05])
    expected = robot.gravity(q) - paper_parameters.damping_gains * qd
    np.testing.assert_allclose(controller.fallback_effort(q, qd), expected, atol=1e-14)
    huge = controller.fallback_effort(q, np.array([1e308, -1e308, 1e308]))
    assert huge.tolist() == [-60.0, 80.0, -80.0]  # clamped to the effort limits
    free = Controller(
        unlimited_robot, ControllerParameters.from_dict(unlimited_robot, paper_parameters.as_dict())
    )
    effort = free.fallback_effort(q, np.array([1e308, 0.0, 0.0]))  # -4e308: inf, unclamped
    assert effort[0] == 0.0 and np.isfinite(effort).all()


def test_a_control_law_failure_raises_and_the_fallback_holds(tmp_path):
    from rhothetaphi_model import load_robot

    path = tmp_path / "slider.yaml"
    path.write_text(SLIDER)
    slider = load_robot(path)
    controller = Controller(slider, ControllerParameters.from_dict(slider, SLIDER_PARAMETERS))
    controller.compute(np.array([0.0, 0.5]), np.zeros(2))
    with pytest.raises(np.linalg.LinAlgError):
        controller.compute(np.array([0.0, 0.0]), np.array([0.5, 0.0]))
    assert controller.fallback_effort(np.zeros(2), np.array([0.5, 0.0])).tolist() == [-0.5, 0.0]


def test_a_non_finite_effort_is_a_control_law_error(robot, paper_parameters, monkeypatch):
    from rhothetaphi_control.controller import ControlLawError

    controller = Controller(robot, paper_parameters)
    monkeypatch.setattr(robot, "gravity", lambda q: np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ControlLawError, match="not finite"):
        controller.compute(np.array([-1.2, 0.3, 0.55]), np.zeros(3))
