"""The control law of the paper's §4: Q = Q_p + Q_d + gravity compensation, clamped.

    Q_p = -dU/dq                         (eq. 10; weighted sum, or prioritized: prioritized.py)
    Q_d = -D(q) qd                       (damping.py: diagonal or critical)
    Q_g = dU_g/dq                        (gravity compensation, the paper's -U_p)
    Q   = clamp(Q_p + Q_d + Q_g, -effort_limits, effort_limits)

Controller.compute is a pure function of (q, qd) and the parameter set in force: it keeps no
state between calls, so a node and the offline loop that feed it the same states get the same
efforts bit for bit.  If it fails for a valid state (e.g. A(q) singular: LinAlgError, or an
effort that is not finite: ControlLawError), Controller.fallback_effort is the effort to send
instead: gravity compensation and braking -diag(damping.gains) qd, clamped, always finite.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
from rhothetaphi_model.validation import fast_vector

from .damping import (
    critical_damping,
    critical_damping_fast,
    diagonal_damping,
    inertia_factor,
)
from .parameters import ControllerParameters
from .potential import Potential
from .prioritized import prioritized_force, prioritized_force_fast


def controller_model(description, backend: str = "auto") -> tuple[str, object]:
    """(backend name, model) the controller evaluates for the robot `description` (its native
    model, load_robot) with the model_backend parameter `backend`.

    The one choice of rhothetaphi_model.backends.build_model: 'auto' evaluates the paper's
    RHOTHETAPHI in closed form (eqs. (12)-(13), the same equations to ~1e-15, compute ~3x
    cheaper: docs/LOOP_COST.md), any other description, an edited RHOTHETAPHI included, by
    Pinocchio where it is installed, else by the native model.  The controller node and the
    offline loop both choose here.  ParameterError naming model_backend for a backend that is
    unknown, not installed or not exact for the description.
    """
    from rhothetaphi_model.backends import ModelBackendError, build_model

    from .parameters import ParameterError

    try:
        return build_model(description, backend)
    except ModelBackendError as error:
        raise ParameterError("model_backend", str(error)) from None


class ControlLawError(ArithmeticError):
    """The control law produced no usable effort for a valid state (the state is not to blame)."""


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """One control step.  Forces in joint units (N m revolute, N prismatic per unit of x)."""

    effort: np.ndarray  # Q after effort-limit clamping: what is applied
    effort_potential: np.ndarray  # Q_p
    effort_damping: np.ndarray  # Q_d = -D qd
    effort_gravity: np.ndarray  # dU_g/dq (zeros without gravity compensation)
    y: np.ndarray  # Y = f(q)
    z: np.ndarray  # Z = h(q)
    y_goal: np.ndarray  # Y^f
    z_goal: np.ndarray  # Z^f
    potential: float  # V (eq. 8)
    kinetic_energy: float  # T = 1/2 qd^T A qd
    converged: bool  # see Controller.compute
    saturated: np.ndarray  # per joint: the unclamped effort exceeded its limit
    damping_matrix: np.ndarray  # D(q)

    @property
    def any_saturated(self) -> bool:
        return bool(np.any(self.saturated))


class Controller:
    """Potential-field controller with optimal damping for a model `robot` (docs/MODEL.md)."""

    def __init__(self, robot, parameters: ControllerParameters):
        self.robot = robot
        self._effort_limits = np.asarray(robot.effort_limits, dtype=float)
        self._negative_limits = -self._effort_limits
        self.set_parameters(parameters)

    @property
    def parameters(self) -> ControllerParameters:
        return self._parameters

    def set_parameters(self, parameters: ControllerParameters) -> None:
        """Put a parameter set validated for this robot in force (ControllerParameters' job)."""
        if not isinstance(parameters, ControllerParameters):
            raise TypeError(f"expected ControllerParameters, got {type(parameters).__name__}")
        if parameters.robot_reference is not None and not parameters.parsed_for(self.robot):
            raise ValueError(
                "parameters were validated for another robot (task reaches and joint indices "
                "are the robot's): use ControllerParameters.from_dict(robot, "
                "parameters.as_dict())"
            )
        if parameters.damping_gains.size not in (0, self.robot.n):
            raise ValueError(
                f"parameters were validated for a robot with "
                f"{parameters.damping_gains.size} joints, this one has "
                f"{self.robot.n}"
            )
        self._parameters = parameters
        self._potential = Potential.from_parameters(parameters)
        gains = parameters.damping_gains
        self._brake_gains = gains if gains.size else np.zeros(self.robot.n)
        self._diagonal_damping = diagonal_damping(self._brake_gains)

    def _converged(self, terms, qd) -> bool:
        """Arrived: every |y_j - y_j^f| and every goal velocity |(J_y qd)_j| <= tolerance.

        Only the goal variables are tested: a null-space motion (z settling towards Z^f in
        prioritized mode, the posture of goal_posture 'ik') cannot change the goal error and
        does not hold the flag back (issue 16, item 2).  Without goal variables: at rest."""
        tolerance = self._parameters.convergence_tolerance
        if terms.m == 0:
            return bool(np.abs(qd).max(initial=0.0) <= tolerance)
        if np.abs(terms.error_y).max() > tolerance:
            return False
        return bool(np.abs(terms.jacobian_y @ qd).max() <= tolerance)

    def fallback_effort(self, q, qd) -> np.ndarray:
        """The effort to hold when compute fails for a valid state: gravity compensation (when
        enabled) and braking -diag(damping.gains) qd (none when damping.gains is empty),
        clamped to the effort limits; an entry that is still not finite (an unlimited joint)
        is 0.  Never raises for finite q, qd."""
        p = self._parameters
        with np.errstate(all="ignore"):
            effort = -(self._brake_gains * np.asarray(qd, dtype=float))
            # no gravity compensation if even that fails
            with contextlib.suppress(ValueError, ArithmeticError):
                if p.gravity_compensation:
                    effort = effort + np.asarray(self.robot.gravity(q), dtype=float)
            limits = self._effort_limits
            effort = np.minimum(np.maximum(effort, -limits), limits)
        effort[~np.isfinite(effort)] = 0.0
        return effort

    def compute(self, q, qd) -> ControlOutput:
        """Efforts and diagnostics at the state (q, qd).

        converged is True when every |y_j - y_j^f| and every goal velocity |(J_y qd)_j| are at
        most convergence_tolerance (the goal has arrived and stays: z need not reach a
        conflicting Z^f, and its null-space settling does not hold the flag back; with no goal
        variables: every |qd_i| at most the tolerance).

        The fast path of compute_reference: the tasks from one kinematics pass where the model
        offers it (TaskSet.errors), the prioritized force and the critical damping from one
        Cholesky factor of A (prioritized_force_fast, critical_damping_fast); every output
        equal to compute_reference's to rounding (test/control/test_fast_path.py).
        """
        return self._compute(q, qd, False)

    def compute_reference(self, q, qd) -> ControlOutput:
        """compute, step by step as the paper writes it: tasks one by one from the model's
        point and frame calls (TaskSet.errors_reference), N^T formed (prioritized_force), D by
        critical_damping.  The oracle compute is tested against."""
        return self._compute(q, qd, True)

    def _compute(self, q, qd, reference: bool) -> ControlOutput:
        q = fast_vector(q, self.robot.n, "q")
        qd = fast_vector(qd, self.robot.n, "qd")
        p = self._parameters
        robot = self.robot

        terms = self._potential.evaluate(robot, q, reference)
        inertia = robot.inertia(q)
        prioritized, critical = p.task_mode == "prioritized", p.damping_mode == "critical"
        # the fast path's one factorisation A = L L^T (None: not positive definite, where the
        # reference functions give their own answer or error)
        factor = None if reference or not (prioritized or critical) else inertia_factor(inertia)
        if prioritized:
            if factor is None:
                effort_potential = prioritized_force(
                    terms.force_y, terms.force_z, terms.jacobian_y, inertia
                )
            else:
                effort_potential = prioritized_force_fast(
                    terms.force, terms.force_z, terms.jacobian_y, factor
                )
        else:
            effort_potential = terms.force

        if critical:
            gains = (p.damping_zeta, p.damping_floor_ratio, p.damping_floor_frequency)
            if factor is None:
                damping = critical_damping(inertia, terms.gauss_newton_hessian(), *gains)
            else:
                damping = critical_damping_fast(factor, terms.jacobian, terms.weights2, *gains)
        else:
            damping = self._diagonal_damping
        effort_damping = -(damping @ qd)

        if p.gravity_compensation:
            effort_gravity = np.asarray(robot.gravity(q), dtype=float)
        else:
            effort_gravity = np.zeros(robot.n)

        total = effort_potential + effort_damping + effort_gravity
        # total @ total is finite for every finite total below ~1e154: one cheap test.
        if not (math.isfinite(total @ total) or np.isfinite(total).all()):
            raise ControlLawError(
                f"control law effort is not finite: {total.tolist()} (potential "
                f"{effort_potential.tolist()}, damping {effort_damping.tolist()}, gravity "
                f"{effort_gravity.tolist()})"
            )
        limits = self._effort_limits
        effort = np.minimum(np.maximum(total, self._negative_limits), limits)
        saturated = np.abs(total) > limits

        converged = self._converged(terms, qd)
        return ControlOutput(
            effort=effort,
            effort_potential=effort_potential,
            effort_damping=effort_damping,
            effort_gravity=effort_gravity,
            y=terms.y,
            z=terms.z,
            y_goal=p.y_goal,
            z_goal=p.z_goal,
            potential=terms.potential,
            kinetic_energy=0.5 * float(qd.dot(inertia.dot(qd))),
            converged=converged,
            saturated=saturated,
            damping_matrix=damping,
        )
