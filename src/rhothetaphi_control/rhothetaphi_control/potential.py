"""The potential of eq. (8) and its generalised forces (eq. 10).

    V(y, z) = sum_j alpha_j (y_j - y_j^f)^2 + sum_k beta_k (z_k - z_k^f)^2        (8)
    U(q)    = V(f(q), h(q))                                                       (10)
    Q_p     = -dU/dq = -2 (J_y^T diag(alpha) (y - Y^f) + J_z^T diag(beta) (z - Z^f))

with J_y = df/dq, J_z = dh/dq from the tasks.  The Gauss-Newton Hessian of U, used by the
optimal damping, is

    K = J^T W J,   J = [J_y; J_z],   W = 2 diag(alpha, beta)

(the exact Hessian adds sum_i 2 w_i e_i d^2(task_i)/dq^2, which vanishes at a goal that is met
and can make the exact Hessian indefinite away from it; K is positive semi-definite always).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PotentialTerms:
    """Everything the controller needs from the potential at one configuration q."""

    y: np.ndarray          # goal variables Y = f(q)
    z: np.ndarray          # secondary variables Z = h(q)
    jacobian_y: np.ndarray  # J_y (m, n)
    jacobian_z: np.ndarray  # J_z (p, n)
    error_y: np.ndarray    # Y - Y^f
    error_z: np.ndarray    # Z - Z^f
    potential: float       # V
    force_y: np.ndarray    # -J_y^T 2 alpha (Y - Y^f), the goal part of Q_p
    force_z: np.ndarray    # -J_z^T 2 beta (Z - Z^f), the secondary part of Q_p

    @property
    def force(self) -> np.ndarray:
        """Q_p = -dU/dq of the weighted-sum potential (eq. 10)."""
        return self.force_y + self.force_z


def evaluate_potential(robot, y_tasks, z_tasks, y_goal, z_goal, y_weights, z_weights,
                       q) -> PotentialTerms:
    """V, its parts and Q_p = -dU/dq at q for the given task sets, goals and weights."""
    y, jacobian_y = y_tasks.evaluate(robot, q)
    z, jacobian_z = z_tasks.evaluate(robot, q)
    error_y = y - y_goal
    error_z = z - z_goal
    potential = float(y_weights @ error_y**2 + z_weights @ error_z**2)
    force_y = -jacobian_y.T @ (2.0 * y_weights * error_y)
    force_z = -jacobian_z.T @ (2.0 * z_weights * error_z)
    return PotentialTerms(y, z, jacobian_y, jacobian_z, error_y, error_z, potential,
                          force_y, force_z)


def gauss_newton_hessian(terms: PotentialTerms, y_weights, z_weights) -> np.ndarray:
    """K = J^T W J with W = 2 diag(alpha, beta): the Gauss-Newton Hessian of U (PSD)."""
    weighted_y = terms.jacobian_y.T * (2.0 * y_weights)
    weighted_z = terms.jacobian_z.T * (2.0 * z_weights)
    return weighted_y @ terms.jacobian_y + weighted_z @ terms.jacobian_z
