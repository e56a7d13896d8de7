"""Invariants of the generic TreeRobot on random trees and on RHOTHETAPHI."""

import dataclasses

import numpy as np
import pytest
from model_trees import random_tree
from rhothetaphi_model.integration import integrate_step

from rhothetaphi_model import TreeRobot, default_robot_file, load_robot

TREES = [(1, 20), (4, 21), (8, 22), (13, 23), (30, 24)]


def robots():
    for n, seed in TREES:
        yield random_tree(n, seed)
    yield load_robot(default_robot_file())


def random_q(robot, rng):
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    return rng.uniform(lower, upper)


def inertia_derivative_fd(robot, q, step=1e-6):
    """dA[l, j, k] = d A_lj / d q_k by central differences."""
    columns = []
    for k in range(robot.n):
        dq = np.zeros(robot.n)
        dq[k] = step
        columns.append((robot.inertia(q + dq) - robot.inertia(q - dq)) / (2 * step))
    return np.stack(columns, axis=2)


@pytest.mark.parametrize("robot", list(robots()), ids=lambda r: r.name)
def test_inertia_is_symmetric_positive_definite(robot):
    rng = np.random.default_rng(robot.n)
    for _ in range(5):
        A = robot.inertia(random_q(robot, rng))
        np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-14 * np.abs(A).max())
        assert np.linalg.eigvalsh(A).min() > 0.0


@pytest.mark.parametrize("robot", list(robots()), ids=lambda r: r.name)
def test_christoffel_against_finite_differences_of_inertia(robot):
    rng = np.random.default_rng(100 + robot.n)
    for _ in range(2):
        q = random_q(robot, rng)
        dA = inertia_derivative_fd(robot, q)
        expected = 0.5 * (dA + dA.transpose(0, 2, 1) - dA.transpose(2, 0, 1))
        b = robot.christoffel(q)
        scale = max(np.abs(expected).max(), 1e-3)
        np.testing.assert_allclose(b, expected, rtol=0, atol=1e-7 * scale)
        np.testing.assert_array_equal(b, b.transpose(0, 2, 1))
        np.testing.assert_allclose(robot.inertia_derivative(q), dA, atol=1e-7 * scale)
        qd = rng.normal(size=robot.n)
        np.testing.assert_allclose(
            robot.coriolis(q, qd), np.einsum("ljk,j,k->l", b, qd, qd), atol=1e-11 * scale
        )


@pytest.mark.parametrize("robot", list(robots()), ids=lambda r: r.name)
def test_inertia_rate_minus_twice_coriolis_matrix_is_skew(robot):
    rng = np.random.default_rng(200 + robot.n)
    q, qd = random_q(robot, rng), rng.normal(size=robot.n)
    step = 1e-6
    A_rate = (robot.inertia(q + step * qd) - robot.inertia(q - step * qd)) / (2 * step)
    C = np.einsum("ljk,k->lj", robot.christoffel(q), qd)
    N = A_rate - 2 * C
    scale = max(np.abs(A_rate).max(), 1e-3)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7 * scale)


@pytest.mark.parametrize("robot", list(robots()), ids=lambda r: r.name)
def test_gravity_and_point_jacobian_against_finite_differences(robot):
    rng = np.random.default_rng(300 + robot.n)
    q = random_q(robot, rng)
    step = 1e-6
    eye = np.eye(robot.n)
    gradient = [
        (robot.potential_energy(q + step * e) - robot.potential_energy(q - step * e)) / (2 * step)
        for e in eye
    ]
    np.testing.assert_allclose(
        robot.gravity(q), gradient, atol=1e-7 * max(1, np.abs(gradient).max())
    )
    body, offset = robot.n - 1, np.array([0.2, -0.1, 0.3])
    numeric = np.column_stack(
        [
            (robot.point(q + step * e, body, offset) - robot.point(q - step * e, body, offset))
            / (2 * step)
            for e in eye
        ]
    )
    np.testing.assert_allclose(robot.point_jacobian(q, body, offset), numeric, atol=1e-8)


def energy_drift(robot, q, qd, seconds, dt, enforce_limits):
    """max |T + U_g - E_0| / max(T + |U_g|) along an RK4 run with zero torque."""
    tau = np.zeros(robot.n)
    energy0 = robot.kinetic_energy(q, qd) + robot.potential_energy(q)
    scale, drift, inside = abs(energy0), 0.0, True
    for _ in range(round(seconds / dt)):
        q, qd = integrate_step(robot, q, qd, tau, dt, "rk4", enforce_limits=enforce_limits)
        T, U = robot.kinetic_energy(q, qd), robot.potential_energy(q)
        scale, drift = max(scale, T + abs(U)), max(drift, abs(T + U - energy0))
        inside &= bool(np.all(q > robot.lower_limits) and np.all(q < robot.upper_limits))
    return drift / scale, inside


def test_generic_rhothetaphi_conserves_energy_10s_zero_gravity():
    robot = load_robot(default_robot_file())
    robot_g0 = TreeRobot(dataclasses.replace(robot.description, gravity=np.zeros(3)))
    q, qd = np.array([-1.0, 0.3, 0.6]), np.array([0.05, 0.05, -0.02])
    drift, inside = energy_drift(robot_g0, q, qd, 10.0, 1e-3, enforce_limits=True)
    assert inside
    assert drift < 1e-8


@pytest.mark.parametrize("gravity", [(0.0, 0.0, 0.0), (0.0, 0.0, -9.81)])
def test_random_tree_conserves_energy(gravity):
    # revolute and prismatic joints without stops (infinite ranges: always inside)
    robot = random_tree(5, 25, gravity=gravity, prismatic_share=0.3)
    rng = np.random.default_rng(26)
    q, qd = rng.uniform(-1, 1, robot.n), rng.normal(size=robot.n) * 0.5
    drift, inside = energy_drift(robot, q, qd, 1.0, 1e-3, enforce_limits=True)
    assert inside
    assert drift < 1e-8
