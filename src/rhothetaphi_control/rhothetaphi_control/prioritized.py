"""Prioritized potential forces: Z acts only in the dynamically consistent null space of Y.

Beyond the paper.  In the weighted sum of eq. (8) a secondary variable z that conflicts with the
goal pulls y off Y^f.  Here the goal force is applied as is and the secondary force is
projected so that it cannot accelerate the goal variables:

    Lambda = (J_y A^-1 J_y^T)^-1                    task-space inertia of the goal
    Jbar   = A^-1 J_y^T Lambda                      dynamically consistent inverse of J_y
    N^T    = I - J_y^T Jbar^T                       null-space projector (acts on forces)
    Q_p    = Q_p,y + N^T Q_p,z

N^T Q is a force that produces no acceleration of y from rest (J_y A^-1 N^T = 0), and
Jbar^T N^T = 0.  At an equilibrium at rest, Q_p = 0, so Jbar^T Q_p,y = -2 alpha (Y - Y^f) = 0:
the goal is met exactly whenever J_y has full row rank, and Z is as near Z^f as the goal
allows (N^T Q_p,z = 0 is the stationarity of U_z on the manifold Y = Y^f).

Lambda is always computed with a damped inverse (Tikhonov term SINGULARITY_DAMPING times the
largest entry of J_y A^-1 J_y^T), which keeps Q_p bounded near a goal singularity; elsewhere the
identities above then hold up to about SINGULARITY_DAMPING cond(J_y A^-1 J_y^T) (tested).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dposv

SINGULARITY_DAMPING = 1e-9


def null_space_projector(jacobian_y: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """N^T = I - J_y^T Jbar^T, Jbar = A^-1 J_y^T (J_y A^-1 J_y^T)^-1 (dynamically consistent)."""
    n = inertia.shape[0]
    if jacobian_y.shape[0] == 0:
        return np.eye(n)
    inverse_inertia_jt = np.linalg.solve(inertia, jacobian_y.T)  # A^-1 J_y^T
    operational = jacobian_y @ inverse_inertia_jt  # J_y A^-1 J_y^T
    scale = max(float(np.max(np.abs(operational))), 1e-300)
    regularized = operational + SINGULARITY_DAMPING * scale * np.eye(operational.shape[0])
    lambda_y = np.linalg.inv(regularized)  # Lambda
    jbar = inverse_inertia_jt @ lambda_y  # Jbar (n, m)
    return np.eye(n) - jacobian_y.T @ jbar.T


def prioritized_force(
    force_y: np.ndarray, force_z: np.ndarray, jacobian_y: np.ndarray, inertia: np.ndarray
) -> np.ndarray:
    """Q_p = Q_p,y + N^T Q_p,z (module docstring)."""
    return force_y + null_space_projector(jacobian_y, inertia) @ force_z


def prioritized_force_fast(
    force: np.ndarray,
    force_z: np.ndarray,
    jacobian_y: np.ndarray,
    factor: tuple[np.ndarray, np.ndarray],
) -> np.ndarray:
    """prioritized_force from the weighted sum's Q_p = Q_p,y + Q_p,z (``force``, which the
    potential computes anyway), Q_p,z and A's Cholesky factor (damping.inertia_factor:
    A = L L^T), the control step's path: the same Q_p to rounding (tested) without forming
    N^T, A^-1 or Lambda:

        X = L^-1 J_y^T,  x = L^-1 Q_p,z            (so J_y A^-1 J_y^T = X^T X, symmetric)
        s = (X^T X + delta I)^-1 X^T x             (= Jbar^T Q_p,z; LAPACK dposv)
        Q_p = (Q_p,y + Q_p,z) - J_y^T s            (= Q_p,y + N^T Q_p,z)

    delta = SINGULARITY_DAMPING max|J_y A^-1 J_y^T| as in null_space_projector.
    """
    m, n = jacobian_y.shape
    if m == 0:
        return force.copy()
    inverse = factor[1]
    reduced = inverse.dot(jacobian_y.T)  # X = L^-1 J_y^T, (n, m)
    operational = reduced.T.dot(reduced)  # J_y A^-1 J_y^T
    scale = max(float(np.abs(operational).max()), 1e-300)
    operational.flat[:: m + 1] += SINGULARITY_DAMPING * scale
    _, step, info = dposv(operational, reduced.T.dot(inverse.dot(force_z)), 0, 1, 1)
    if info != 0:  # not reached for a finite state: delta I makes it positive definite
        raise np.linalg.LinAlgError(f"prioritized: operational matrix singular (dposv {info})")
    return force - jacobian_y.T.dot(step)
