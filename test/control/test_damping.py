"""Critical damping D(q): the formula, positive definiteness, modal ratios; W = T + U decreasing."""

import math

import numpy as np
import pytest
import scipy.linalg
from conftest import PAPER
from rhothetaphi_bringup.offline import run_closed_loop
from rhothetaphi_control.damping import critical_damping, modal_damping_ratios
from rhothetaphi_control.potential import Potential

from rhothetaphi_control import Controller, ControllerParameters


def _stiffness(robot, p, q):
    return Potential.from_parameters(p).evaluate(robot, q).gauss_newton_hessian()


def _random_spd(rng, n):
    m = rng.normal(size=(n, n))
    return m @ m.T + 0.1 * np.eye(n)


def test_critical_damping_equals_the_issue_formula_for_full_rank_k():
    rng = np.random.default_rng(3)
    for n in (2, 3, 6):
        A, K = _random_spd(rng, n), _random_spd(rng, n)
        half = np.real(scipy.linalg.sqrtm(A))
        inverse_half = np.linalg.inv(half)
        expected = (
            2 * 0.8 * half @ np.real(scipy.linalg.sqrtm(inverse_half @ K @ inverse_half)) @ half
        )
        floor_small = 1e-9  # far below every mode: no floor active
        np.testing.assert_allclose(
            critical_damping(A, K, 0.8, floor_small, 1.0), expected, rtol=1e-9, atol=1e-9
        )


def test_every_mode_gets_ratio_zeta_when_k_is_full_rank(robot, paper_parameters):
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(robot.lower_limits + 0.2, robot.upper_limits - 0.2)
        A, K = robot.inertia(q), _stiffness(robot, paper_parameters, q)
        D = critical_damping(A, K, 0.85, 1e-9, 1.0)
        frequencies, ratios = modal_damping_ratios(A, K, D)
        assert frequencies.min() > 0
        np.testing.assert_allclose(ratios, 0.85, rtol=1e-9)


def test_null_space_modes_are_damped_and_d_is_positive_definite(robot):
    """Only the goal task y1: K has rank 1, two null-space modes get the floor frequency."""
    p = ControllerParameters.from_dict(
        robot, {**PAPER, "z_tasks": [], "z_goal": [], "z_weights": []}
    )
    q = np.array([-1.0, 0.3, 0.6])
    A, K = robot.inertia(q), _stiffness(robot, p, q)
    assert np.linalg.matrix_rank(K, tol=1e-9) == 1
    zeta, ratio = 1.0, 0.1
    D = critical_damping(A, K, zeta, ratio, 0.1)
    frequencies, ratios = modal_damping_ratios(A, K, D)
    assert ratios[-1] == pytest.approx(zeta, rel=1e-9)  # the stiff mode
    omega_floor = ratio * frequencies[-1]
    eigenvalues = np.linalg.eigvalsh(D)
    assert eigenvalues.min() >= 2 * zeta * omega_floor * np.linalg.eigvalsh(A).min() * (1 - 1e-9)
    # the formula without floor would leave these modes undamped
    undamped = critical_damping(A, K, zeta, 1e-12, 1e-12)
    assert np.linalg.eigvalsh(undamped).min() < 1e-6 < eigenvalues.min()


def test_d_is_positive_definite_even_with_no_stiffness(robot):
    A = robot.inertia(np.array([0.0, 0.2, 0.4]))
    D = critical_damping(A, np.zeros((3, 3)), 1.0, 0.1, 0.5)
    np.testing.assert_allclose(D, 2 * 1.0 * 0.5 * A, rtol=1e-12)


def test_d_symmetric_positive_definite_on_random_states(robot, paper_parameters):
    controller = Controller(robot, paper_parameters)
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = rng.uniform(robot.lower_limits, robot.upper_limits)
        D = controller.compute(q, np.zeros(3)).damping_matrix
        np.testing.assert_allclose(D, D.T, atol=1e-12)
        assert np.linalg.eigvalsh(D).min() > 0


RANDOM_STARTS = 4


def _continuous_feedback_energy(robot, parameters, q, qd, dt, steps):
    """W = T + U along RK4 with the control law evaluated at every stage (no sample-and-hold)."""
    controller = Controller(robot, parameters)

    def acceleration(q, qd):
        return robot.forward_dynamics(q, qd, controller.compute(q, qd).effort)

    energies = []
    for _ in range(steps + 1):
        out = controller.compute(q, qd)
        energies.append(out.potential + out.kinetic_energy)
        k1 = acceleration(q, qd)
        k2 = acceleration(q + dt / 2 * qd, qd + dt / 2 * k1)
        k3 = acceleration(q + dt / 2 * (qd + dt / 2 * k1), qd + dt / 2 * k2)
        k4 = acceleration(q + dt * (qd + dt / 2 * k2), qd + dt * k3)
        q = q + dt / 6 * (qd + 2 * (qd + dt / 2 * k1) + 2 * (qd + dt / 2 * k2) + qd + dt * k3)
        qd = qd + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(energies)


@pytest.mark.parametrize("gains", [[0.0, 0.5, 0.0], [0.0, 0.0, 0.0]])
def test_w_never_increases_for_a_semi_definite_d(unlimited_robot, gains):
    """Any PSD D, even one leaving joints (or all of them) undamped: dW/dt = -qd^T D qd <= 0.
    Continuous feedback: sample-and-hold would add energy of order h K / 2 per mode."""
    robot = unlimited_robot
    p = ControllerParameters.from_dict(
        robot, {**PAPER, "damping.mode": "diagonal", "damping.gains": gains}
    )
    rng = np.random.default_rng(7)
    for _ in range(2):
        start = rng.uniform(
            robot.lower_limits + [0.5, 0.5, 0.2], robot.upper_limits - [0.5, 0.5, 0.2]
        )
        W = _continuous_feedback_energy(robot, p, start, rng.normal(scale=0.5, size=3), 2e-3, 500)
        assert np.diff(W).max() <= 1e-9 * W[0], (gains, start, np.diff(W).max())
        if any(gains):
            assert W[-1] < W[0] * (1 - 1e-3)


@pytest.mark.parametrize("mode", ["diagonal", "critical"])
def test_w_equals_t_plus_u_never_increases(unlimited_robot, mode):
    """dW/dt = -qd^T D qd <= 0 with exact gravity compensation (control at every plant step)."""
    robot = unlimited_robot
    p = ControllerParameters.from_dict(
        robot,
        {
            "damping.mode": mode,
            "control_rate": 1000.0,
            "damping.zeta": 0.7,
            "damping.gains": [0.5, 0.5, 1.0],
        },
    )
    rng = np.random.default_rng(6)
    for _ in range(RANDOM_STARTS):
        start = rng.uniform(
            robot.lower_limits + [0.5, 0.5, 0.2], robot.upper_limits - [0.5, 0.5, 0.2]
        )
        sim = {
            "dt": 0.001,
            "integrator": "rk4",
            "initial_positions": start.tolist(),
            "initial_velocities": rng.normal(scale=0.5, size=3).tolist(),
        }
        trajectory = run_closed_loop(robot, p, sim, 1.5)
        W = trajectory.potential + trajectory.kinetic_energy
        increase = np.diff(W)
        assert increase.max() <= 1e-9 * W[0], (mode, start, increase.max())
        assert W[-1] < W[0]


def test_w_increases_with_a_negative_damping_gain(unlimited_robot):
    """The invariant can fail: an indefinite D (forced past validation) pumps energy in."""
    robot = unlimited_robot
    p = ControllerParameters.from_dict(
        robot, {**PAPER, "damping.mode": "diagonal", "control_rate": 1000.0}
    )
    object.__setattr__(p, "damping_gains", np.array([-0.5, 0.5, 0.5]))
    sim = {
        "dt": 0.001,
        "integrator": "rk4",
        "initial_positions": [-math.pi / 2, 0.0, 0.5],
        "initial_velocities": [0.0, 0.0, 0.0],
    }
    trajectory = run_closed_loop(robot, p, sim, 1.5)
    W = trajectory.potential + trajectory.kinetic_energy
    assert np.diff(W).max() > 1e-6
