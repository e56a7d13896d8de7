"""Fixed-step integrators of the state equations (eq. 4): x = (q, qd), xdot = (qd, qdd).

``integrate_step`` advances any model with the TreeRobot API by one step ``dt`` under a
constant generalised force ``tau`` (zero-order hold):

- ``"rk4"``: classical 4th-order Runge-Kutta, four forward_dynamics calls per step.
- ``"semi_implicit_euler"``: qd' = qd + dt qdd(q, qd, tau), q' = q + dt qd' (symplectic Euler),
  one forward_dynamics call per step, first order, bounded energy error for small dt.

Around the step: |tau| is clamped to ``robot.effort_limits``; after it, positions are clamped
to [lower_limits, upper_limits] (hard stops) and the velocity component pointing into a stop
that was hit is removed (a perfectly inelastic stop).  Velocity limits are not enforced here.
With ``joint_dynamics`` (a ``rhothetaphi_model.joint_dynamics.JointDynamics``: the joints'
viscous damping and Coulomb friction), those are applied to the step's result as one implicit
velocity step (after the effort clamp, before the hard stops; joint_dynamics.py gives the
equations); without it, or with all zeros, the step is exactly the bare rigid-body one.
Non-finite input raises ValueError; a step whose result would be non-finite raises
NonFiniteStateError (a ValueError) and nothing is returned: the state never becomes
non-finite.  The model's own errors (LinAlgError for a singular A) pass through unchanged.
"""

import math

import numpy as np

from .validation import as_vector

INTEGRATORS = ("rk4", "semi_implicit_euler")


class NonFiniteStateError(FloatingPointError, ValueError):
    """A step would have produced a non-finite state (caught by ``except ValueError`` too)."""


def _rk4(robot, q, qd, tau, dt):
    forward_dynamics = robot.forward_dynamics
    k1_q, k1_v = qd, forward_dynamics(q, qd, tau)
    half = 0.5 * dt
    q2, v2 = q + half * k1_q, qd + half * k1_v
    k2_v = forward_dynamics(q2, v2, tau)
    q3, v3 = q + half * v2, qd + half * k2_v
    k3_v = forward_dynamics(q3, v3, tau)
    q4, v4 = q + dt * v3, qd + dt * k3_v
    k4_v = forward_dynamics(q4, v4, tau)
    sixth = dt / 6.0
    q_next = q + sixth * (k1_q + 2.0 * (v2 + v3) + v4)
    qd_next = qd + sixth * (k1_v + 2.0 * (k2_v + k3_v) + k4_v)
    return q_next, qd_next


def _semi_implicit_euler(robot, q, qd, tau, dt):
    qd_next = qd + dt * robot.forward_dynamics(q, qd, tau)
    return q + dt * qd_next, qd_next


_STEPPERS = {"rk4": _rk4, "semi_implicit_euler": _semi_implicit_euler}


def clamp_effort(robot, tau: np.ndarray) -> np.ndarray:
    """tau with each |tau_i| limited to effort_limits[i] (inf = unlimited)."""
    limits = robot.effort_limits
    return np.clip(tau, -limits, limits)


def apply_hard_stops(robot, q: np.ndarray, qd: np.ndarray) -> tuple:
    """(q, qd) with q clamped to the joint range and the velocity into a hit stop removed."""
    lower, upper = robot.lower_limits, robot.upper_limits
    below, above = q < lower, q > upper
    if below.any() or above.any():
        q = np.clip(q, lower, upper)
    at_lower, at_upper = q <= lower, q >= upper
    into_stop = (at_lower & (qd < 0.0)) | (at_upper & (qd > 0.0))
    if into_stop.any():
        qd = np.where(into_stop, 0.0, qd)
    return q, qd


def integrate_step(
    robot,
    q,
    qd,
    tau,
    dt,
    method: str = "rk4",
    enforce_limits: bool = True,
    joint_dynamics=None,
):
    """Advance (q, qd) by ``dt`` seconds under the constant generalised force ``tau``
    (plus, with ``joint_dynamics``, the joints' damping and friction; module docstring).

    Returns fresh arrays (q_next, qd_next).  ``enforce_limits=False`` skips the effort clamp
    and the hard stops (the bare equations of motion, used by the energy-conservation tests).
    """
    try:
        integrator = _STEPPERS[method]
    except (KeyError, TypeError):
        raise ValueError(f"method must be one of {INTEGRATORS}, got {method!r}") from None
    if (
        not isinstance(dt, (int, float, np.floating, np.integer))
        or isinstance(dt, bool)
        or not math.isfinite(dt)
        or dt <= 0.0
    ):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    n = robot.n
    q = as_vector(q, n, "q")
    qd = as_vector(qd, n, "qd")
    tau = as_vector(tau, n, "tau")
    if enforce_limits:
        tau = clamp_effort(robot, tau)
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            q_next, qd_next = integrator(robot, q, qd, tau, float(dt))
            if joint_dynamics is not None and joint_dynamics.active:
                q_next, qd_next = joint_dynamics.apply(robot, q, qd, q_next, qd_next, float(dt))
        finite = np.isfinite(q_next).all() and np.isfinite(qd_next).all()
    except np.linalg.LinAlgError:  # the model's own error (e.g. A singular): not a step issue
        raise
    except ValueError:  # an intermediate stage was already non-finite
        finite = False
    if not finite:
        raise NonFiniteStateError(
            f"integrate_step ({method}, dt={dt}) produced a non-finite state from q={q.tolist()},"
            f" qd={qd.tolist()}, tau={tau.tolist()}; reduce dt or the velocities"
        )
    if enforce_limits:
        q_next, qd_next = apply_hard_stops(robot, q_next, qd_next)
    return q_next, qd_next
