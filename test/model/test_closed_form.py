"""RHOTHETAPHI closed form (eqs. 12-13 with errata): invariants, y1, kinematics, energy."""

import math

import numpy as np
import pytest
from rhothetaphi_model.integration import integrate_step

from rhothetaphi_model import L_PRIME, RhothetaphiClosedForm

RNG = np.random.default_rng(3)


def random_states(count, rng=RNG):
    lower = np.array([-math.pi, -math.pi, 0.0])
    upper = np.array([math.pi, math.pi, 1.268])
    for _ in range(count):
        yield rng.uniform(lower, upper), rng.normal(size=3), rng.normal(size=3) * 10


def finite_difference_inertia_derivative(model, q, step=1e-6):
    """dA[j, k, m] = d A_jk / d q_m by central differences."""
    derivative = np.zeros((3, 3, 3))
    for m in range(3):
        dq = np.zeros(3)
        dq[m] = step
        derivative[:, :, m] = (model.inertia(q + dq) - model.inertia(q - dq)) / (2 * step)
    return derivative


def test_paper_coefficients_and_diagonal_inertia():
    model = RhothetaphiClosedForm()
    q = np.array([0.4, 0.3, 0.7])
    A = model.inertia(q)
    c2 = math.cos(0.3)
    assert A[0, 0] == pytest.approx(0.068 + 0.636 * c2**2 + 0.772 * 0.49 * c2**2, rel=1e-15)
    assert A[1, 1] == pytest.approx(0.650 + 0.772 * 0.49, rel=1e-15)
    assert A[2, 2] == 0.772
    assert np.count_nonzero(A - np.diag(np.diag(A))) == 0
    assert model.telescope_mass == pytest.approx(0.772)


def test_inertia_symmetric_positive_definite():
    model = RhothetaphiClosedForm()
    for q, _, _ in random_states(50):
        A = model.inertia(q)
        np.testing.assert_array_equal(A, A.T)
        assert np.linalg.eigvalsh(A).min() > 0.0


def test_christoffel_matches_finite_differences_of_inertia():
    model = RhothetaphiClosedForm()
    for q, _, _ in random_states(20):
        dA = finite_difference_inertia_derivative(model, q)
        # expected[l, j, k] = 1/2 (dA_lj/dq_k + dA_lk/dq_j - dA_jk/dq_l)
        expected = 0.5 * (dA + dA.transpose(0, 2, 1) - dA.transpose(2, 0, 1))
        np.testing.assert_allclose(model.christoffel(q), expected, atol=1e-8)


def test_coriolis_is_christoffel_contraction_and_matches_eq13():
    model = RhothetaphiClosedForm()
    for q, qd, _ in random_states(20):
        b = model.christoffel(q)
        coriolis = model.coriolis(q, qd)
        np.testing.assert_allclose(coriolis, np.einsum("ljk,j,k->l", b, qd, qd), atol=1e-13)
        # eq. (13) with errata, S = -coriolis
        _, a2, x3 = q
        x4, x5, x6 = qd
        b112 = -(0.636 + 0.772 * x3**2) * math.sin(a2) * math.cos(a2)
        b113 = 0.772 * x3 * math.cos(a2) ** 2
        b223 = 0.772 * x3
        S = [
            -2 * b112 * x4 * x5 - 2 * b113 * x4 * x6,
            b112 * x4**2 - 2 * b223 * x5 * x6,
            b113 * x4**2 + b223 * x5**2,
        ]
        np.testing.assert_allclose(-coriolis, S, atol=1e-13)


def test_inertia_rate_minus_twice_coriolis_matrix_is_skew():
    model = RhothetaphiClosedForm()
    for q, qd, _ in random_states(20):
        step = 1e-6
        A_dot = (model.inertia(q + step * qd) - model.inertia(q - step * qd)) / (2 * step)
        C = np.einsum("ljk,k->lj", model.christoffel(q), qd)
        N = A_dot - 2 * C
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)
        assert np.abs(N).max() > 1e-3  # not trivially zero


def test_gravity_is_gradient_of_potential():
    model = RhothetaphiClosedForm()
    for q, _, _ in random_states(20):
        gradient = [
            (model.potential_energy(q + e * 1e-6) - model.potential_energy(q - e * 1e-6)) / 2e-6
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(model.gravity(q), gradient, atol=1e-8)
        _, a2, x3 = q
        assert model.potential_energy(q) == pytest.approx(0.772 * 9.81 * x3 * math.sin(a2))


def test_forward_and_inverse_dynamics_are_inverse():
    model = RhothetaphiClosedForm()
    for q, qd, tau in random_states(30):
        qdd = model.forward_dynamics(q, qd, tau)
        np.testing.assert_allclose(model.inverse_dynamics(q, qd, qdd), tau, atol=1e-12)
        lhs = model.inertia(q) @ qdd + model.coriolis(q, qd) + model.gravity(q)
        np.testing.assert_allclose(lhs, tau, atol=1e-12)


def test_end_point_y1_formula():
    model = RhothetaphiClosedForm()
    for q, _, _ in random_states(20):
        a1, a2, x3 = q
        point = model.point(q, "telescope", (0.0, L_PRIME, 0.0))
        assert point[1] == pytest.approx((x3 + 0.29) * math.cos(a1) * math.cos(a2), abs=1e-14)
        boom = np.array([-math.sin(a1) * math.cos(a2), math.cos(a1) * math.cos(a2), math.sin(a2)])
        np.testing.assert_allclose(point, (x3 + 0.29) * boom, atol=1e-14)


@pytest.mark.parametrize("body", ["azimuth", "elevation", "telescope", 2])
def test_point_jacobian_matches_finite_differences(body):
    model = RhothetaphiClosedForm()
    offset = np.array([0.1, -0.2, 0.3])
    for q, _, _ in random_states(10):
        numeric = np.column_stack(
            [
                (model.point(q + e * 1e-6, body, offset) - model.point(q - e * 1e-6, body, offset))
                / 2e-6
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(model.point_jacobian(q, body, offset), numeric, atol=1e-8)


def test_kinetic_energy_is_quadratic_form():
    model = RhothetaphiClosedForm()
    for q, qd, _ in random_states(10):
        assert model.kinetic_energy(q, qd) == pytest.approx(0.5 * qd @ model.inertia(q) @ qd)


def _max_relative_energy_drift(model, q, qd, seconds, dt, enforce_limits):
    tau = np.zeros(3)
    energy0 = model.kinetic_energy(q, qd) + model.potential_energy(q)
    scale = model.kinetic_energy(q, qd) + abs(model.potential_energy(q))
    drift = 0.0
    inside = True
    for _ in range(round(seconds / dt)):
        q, qd = integrate_step(model, q, qd, tau, dt, "rk4", enforce_limits=enforce_limits)
        T, U = model.kinetic_energy(q, qd), model.potential_energy(q)
        scale = max(scale, T + abs(U))
        drift = max(drift, abs(T + U - energy0))
        inside &= bool(np.all(q > model.lower_limits) and np.all(q < model.upper_limits))
    return drift / scale, inside


def test_energy_conserved_10s_rk4_zero_gravity_inside_ranges():
    model = RhothetaphiClosedForm(g=0.0)
    q, qd = np.array([-1.0, 0.3, 0.6]), np.array([0.05, 0.05, -0.02])
    drift, inside = _max_relative_energy_drift(model, q, qd, 10.0, 1e-3, enforce_limits=True)
    assert inside  # the hard stops never acted, so T + U_g must be conserved
    assert drift < 1e-8


def test_energy_conserved_10s_rk4_with_gravity():
    # With g = 9.81 and zero torque no state of this arm stays in x3 in [0, 1.268] for 10 s (the
    # telescope always slides out or in), and the inelastic stops dissipate by design; so the
    # bare equations of motion are integrated (relative to max(T + |U_g|) along the run).
    model = RhothetaphiClosedForm(g=9.81)
    q, qd = np.array([0.3, 0.4, 0.6]), np.array([0.3, -0.2, 0.1])
    drift, _ = _max_relative_energy_drift(model, q, qd, 10.0, 1e-3, enforce_limits=False)
    assert drift < 1e-8


def test_invalid_inputs_raise_clear_errors():
    model = RhothetaphiClosedForm()
    with pytest.raises(ValueError, match="q must have shape"):
        model.inertia(np.zeros(4))
    with pytest.raises(ValueError, match="qd must be finite"):
        model.coriolis(np.zeros(3), [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="tau must be finite"):
        model.forward_dynamics(np.zeros(3), np.zeros(3), np.array([np.inf, 0, 0]))
    with pytest.raises(ValueError, match="unknown body 'boom'"):
        model.point(np.zeros(3), "boom", np.zeros(3))
    with pytest.raises(ValueError, match="a1_22 must be >= 0"):
        RhothetaphiClosedForm(a1_22=-1.0)


def test_parameters_are_read_only():
    model = RhothetaphiClosedForm()
    with pytest.raises(ValueError):
        model.effort_limits[0] = 0.0


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"g": -9.81}, "g must be >= 0"),
        ({"lower_limits": (0.0, "a", 1.0)}, "lower_limits must be 3 numbers"),
        ({"effort_limits": None}, "effort_limits must be 3 numbers"),
        ({"upper_limits": (1.0, 2.0)}, "upper_limits must be 3 numbers"),
    ],
)
def test_bad_constructor_arguments_name_the_argument(arguments, message):
    with pytest.raises(ValueError, match=message):
        RhothetaphiClosedForm(**arguments)
