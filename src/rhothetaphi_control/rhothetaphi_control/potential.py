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

from .tasks import TaskSet


@dataclass(eq=False, slots=True)
class PotentialTerms:
    """Everything the controller needs from the potential at one configuration q (read only)."""

    values: np.ndarray  # (Y, Z) stacked
    jacobian: np.ndarray  # J = [J_y; J_z], (m + p, n)
    error: np.ndarray  # (Y - Y^f, Z - Z^f)
    weights2: np.ndarray  # W's diagonal 2 (alpha, beta)
    m: int  # number of goal variables
    potential: float  # V
    force: np.ndarray  # Q_p = -dU/dq = -J^T W e of the weighted-sum potential (eq. 10)
    weighted: np.ndarray  # W e

    @property
    def y(self):
        return self.values[: self.m]

    @property
    def z(self):
        return self.values[self.m :]

    @property
    def jacobian_y(self):
        return self.jacobian[: self.m]

    @property
    def jacobian_z(self):
        return self.jacobian[self.m :]

    @property
    def error_y(self):
        return self.error[: self.m]

    @property
    def error_z(self):
        return self.error[self.m :]

    @property
    def force_y(self) -> np.ndarray:
        """-J_y^T 2 alpha (Y - Y^f): the goal part of Q_p."""
        return -(self.jacobian[: self.m].T @ self.weighted[: self.m])

    @property
    def force_z(self) -> np.ndarray:
        """-J_z^T 2 beta (Z - Z^f): the secondary part of Q_p."""
        return -(self.jacobian[self.m :].T @ self.weighted[self.m :])

    def gauss_newton_hessian(self) -> np.ndarray:
        """K = J^T W J with W = 2 diag(alpha, beta): the Gauss-Newton Hessian of U (PSD)."""
        return (self.jacobian.T * self.weights2) @ self.jacobian


class Potential:
    """U(q) = V(f(q), h(q)) for fixed tasks, goals and weights (eq. 8, 10)."""

    def __init__(self, y_tasks: TaskSet, z_tasks: TaskSet, y_goal, z_goal, y_weights, z_weights):
        self.m = len(y_tasks)
        self.tasks = TaskSet(y_tasks.tasks + z_tasks.tasks)
        self.goal = np.concatenate([y_goal, z_goal])
        self.weights2 = 2.0 * np.concatenate([y_weights, z_weights])

    @classmethod
    def from_parameters(cls, parameters) -> Potential:
        p = parameters
        return cls(p.y_tasks, p.z_tasks, p.y_goal, p.z_goal, p.y_weights, p.z_weights)

    def evaluate(self, robot, q, reference: bool = False) -> PotentialTerms:
        """V, its parts and Q_p = -dU/dq at q (reference: the tasks by
        TaskSet.errors_reference, the path the fast one is tested against)."""
        errors = self.tasks.errors_reference if reference else self.tasks.errors
        values, error, jacobian = errors(robot, q, self.goal)
        weighted = self.weights2 * error
        potential = 0.5 * float(weighted @ error)
        return PotentialTerms(
            values,
            jacobian,
            error,
            self.weights2,
            self.m,
            potential,
            -(jacobian.T @ weighted),
            weighted,
        )
