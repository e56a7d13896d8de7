"""Damping forces Q_d = -D(q) qd: the paper's step 3, "optimal stabilisation".

Two modes:

``diagonal``
    D = diag(gains), constant per-joint gains (what the paper's example would have used).

``critical`` (default)
    D = 2 zeta A^1/2 (A^-1/2 K A^-1/2)^1/2 A^1/2, recomputed at every control step from the
    inertia A(q) and the Gauss-Newton Hessian K = J^T W J of U (potential.py).

Optimality criterion.  Linearised about the current configuration, the closed loop is
A ddq + D dq + K dq = 0.  With D of the form above, D is diagonal in the modal coordinates of
(A, K) (classical damping): with the modes K phi_i = omega_i^2 A phi_i, Phi^T A Phi = I,
D = A Phi diag(2 zeta omega) Phi^T A, so mode i obeys ddx + 2 zeta omega_i dx + omega_i^2 x = 0.
For each mode, zeta = 1 is the damping that minimises the spectral abscissa (the largest real
part of the closed-loop eigenvalues, -zeta omega + omega sqrt(zeta^2 - 1)): the fastest
guaranteed exponential decay of that mode, reached without oscillation.  zeta < 1 trades a small
overshoot (4.6 % at 0.7, 0.63 % at 0.85 for a single mode) for a faster rise.  No per-robot
tuning: the gains follow A(q) and the task weights.

Null-space modes.  Where K is singular (a redundant arm: directions that change no task, or
a task Jacobian losing rank) the corresponding omega_i are 0 and the formula gives them no
damping, so D would only be semi-definite.  We damp them as if they had a floor stiffness:
omega_i <- max(omega_i, omega_floor) with omega_floor = floor_ratio * max_i omega_i (the
fastest mode of the current configuration sets the scale; floor_ratio = 0.1 by default), and
omega_floor = floor_frequency (rad/s) when K = 0 altogether.  A floor mode's velocity then
decays with time constant 1 / (2 zeta omega_floor) and D is always positive definite: its
eigenvalues are bounded below by 2 zeta omega_floor lambda_min(A).  The floor does not change
the other modes, and only changes D where the undamped formula leaves a mode without damping.

Any positive semi-definite D keeps W = T + U non-increasing along the closed loop with exact
gravity compensation: dW/dt = -qd^T D qd <= 0 (tested).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpotrf, dsyevd, dsygv, dtrtri

DAMPING_MODES = ("diagonal", "critical")


def diagonal_damping(gains: np.ndarray) -> np.ndarray:
    """D = diag(gains)."""
    return np.diag(gains)


def critical_damping(
    inertia: np.ndarray,
    stiffness: np.ndarray,
    zeta: float,
    floor_ratio: float,
    floor_frequency: float,
) -> np.ndarray:
    """D = 2 zeta A^1/2 (A^-1/2 K A^-1/2)^1/2 A^1/2 with the null-space floor (module docstring).

    Computed from the generalised symmetric eigenproblem K phi = omega^2 A phi (LAPACK dsygv,
    what scipy.linalg.eigh(K, A) calls, without its Python overhead): with Phi^T A Phi = I,
    D = A Phi diag(2 zeta omega) Phi^T A, which equals the formula above (A (A^-1 K)^1/2 does not
    depend on the square-root factor of A; tested against scipy.linalg.sqrtm).
    """
    eigenvalues, modes, info = dsygv(stiffness, inertia)
    if info != 0:
        raise np.linalg.LinAlgError(
            f"critical damping: generalised eigenproblem failed "
            f"(dsygv info {info}); is A(q) positive definite?"
        )
    frequencies = np.sqrt(np.maximum(eigenvalues, 0.0))
    highest = frequencies[-1]
    floor = floor_ratio * highest if highest > 0.0 else floor_frequency
    frequencies = np.maximum(frequencies, floor)
    shape = inertia @ modes
    return (shape * (2.0 * zeta * frequencies)) @ shape.T


def inertia_factor(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(L, L^-1) with A = L L^T (LAPACK dpotrf, dtrtri; both lower triangular), or None where
    A(q) is not positive definite: the one factorisation a control step's critical damping and
    prioritized projection share (critical_damping_fast, prioritized_force_fast)."""
    factor, info = dpotrf(inertia, 1)
    if info != 0:
        return None
    inverse, info = dtrtri(factor, 1)
    return (factor, inverse) if info == 0 else None


def critical_damping_fast(
    factor: tuple[np.ndarray, np.ndarray],
    jacobian: np.ndarray,
    weights2: np.ndarray,
    zeta: float,
    floor_ratio: float,
    floor_frequency: float,
) -> np.ndarray:
    """critical_damping for K = J^T diag(w) J (the Gauss-Newton Hessian, potential.py) from
    A's Cholesky factor (inertia_factor): the control step's path, the same D to rounding
    (tested).

    With A = L L^T the generalised problem K phi = omega^2 A phi is the ordinary one of
    C = L^-1 K L^-T = Y^T diag(w) Y, Y = J L^-T (exactly symmetric, K never formed),
    C = V diag(omega^2) V^T (LAPACK dsyevd, divide and conquer), Phi = L^-T V, A Phi = L V:

        D = (L V) diag(2 zeta omega) (L V)^T

    the floor applied to the eigenvalues: omega_i = sqrt(max(lambda_i, omega_floor^2)), the
    same as max(sqrt(max(lambda_i, 0)), omega_floor) for omega_floor >= 0.  It costs about
    what dsygv does (which factors A itself: ~8 us for the Panda's 8 x 8 at load 9,
    docs/PERFORMANCE.md); the gain is the factor, shared with the prioritized projection
    (prioritized_force_fast), and K's products saved.
    """
    lower, inverse = factor
    reduced = jacobian.dot(inverse.T)  # Y = J L^-T, (m, n)
    eigenvalues, vectors, info = dsyevd(
        (reduced.T * weights2).dot(reduced), compute_v=1, lower=1, overwrite_a=1
    )
    if info != 0:
        raise np.linalg.LinAlgError(
            f"critical damping: symmetric eigenproblem failed (dsyevd info {info})"
        )
    highest = float(eigenvalues[-1])
    if highest > 0.0:
        floor2 = floor_ratio * floor_ratio * highest
    else:
        floor2 = floor_frequency * floor_frequency
    gains = np.sqrt(np.maximum(eigenvalues, floor2))
    gains *= 2.0 * zeta
    shape = lower.dot(vectors)
    return (shape * gains).dot(shape.T)


def modal_damping_ratios(
    inertia: np.ndarray, stiffness: np.ndarray, damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(omega_i, zeta_i) of the modes of (A, K) and the ratio D gives each: a diagnostic.

    zeta_i = (phi_i^T D phi_i) / (2 omega_i) for A-orthonormal mode shapes phi_i; inf where
    omega_i = 0.
    """
    factor_inverse = np.linalg.inv(np.linalg.cholesky(inertia))
    normalized = factor_inverse @ stiffness @ factor_inverse.T
    eigenvalues, modes = np.linalg.eigh(0.5 * (normalized + normalized.T))
    shapes = factor_inverse.T @ modes
    frequencies = np.sqrt(np.maximum(eigenvalues, 0.0))
    modal = np.einsum("ji,jk,ki->i", shapes, damping, shapes)
    with np.errstate(divide="ignore"):
        ratios = np.where(
            frequencies > 0.0, modal / (2.0 * np.maximum(frequencies, 1e-300)), np.inf
        )
    return frequencies, ratios
