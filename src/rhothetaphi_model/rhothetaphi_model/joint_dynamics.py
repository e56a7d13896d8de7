"""Joint damping and Coulomb friction (URDF ``<dynamics damping friction>``) over one step.

The rigid-body step (``integrate_step``: rk4 or semi-implicit Euler) integrates
A(q) qdd + c(q, qd) + g(q) = tau under the clamped command.  The joints' own forces are then
applied to that step's end state (q_f, v_f) as one implicit velocity step of length dt
(the discrete Coulomb/viscous model of fixed-step simulators, e.g. MuJoCo's frictionloss and
implicit damping):

    v+ = argmin_v  1/2 (v - v_f)^T A (v - v_f) + dt sum_i (1/2 d_i v_i^2 + f_i |v_i|),

with A = A(q_f), d_i >= 0 the viscous damping (N m s/rad revolute, N s/m prismatic) and
f_i >= 0 the Coulomb friction (N m revolute, N prismatic).  Its optimality condition is

    A (v+ - v_f) = dt (Q_d + Q_f),   Q_d = -D v+,
    Q_f,i = -f_i sign(v+_i) if v+_i != 0,   |Q_f,i| <= f_i if v+_i = 0,

i.e. viscous damping -d_i qd_i taken implicitly (implicit Euler: unconditionally stable, which
matters: the xArm7's joint 7 has d / A_77 ~ 1.4e4 1/s, dt d / A_77 ~ 14 at dt = 1 ms, far
outside explicit RK4's stability limit of 2.8) and Coulomb friction with stiction: a joint at
rest stays at rest, velocity exactly 0, while the force needed to hold it is at most f_i, and
otherwise slides against a friction force of exactly f_i (a single joint under a constant
tau > f accelerates at exactly (tau - f) / I).  No smoothing, no velocity epsilon, no chatter.
The problem is strictly convex (A > 0), so v+ is unique; it is found by an active-set
iteration (which joints stick, the others' sliding signs), with a bounded coordinate-descent
fallback that finds the pattern when the iteration does not settle, in a fixed order:
deterministic, bit-identical between runs.

Positions: the joint forces are taken constant over the step, so q+ = q_f + dt/2 (v+ - v_f);
a joint at rest at both ends of the step (qd_i = v+_i = 0: held by stiction) keeps q_i exactly.

Accuracy: the damping is first order in dt (free decay v_k = v_0 (1 + dt d/I)^-k against
exp(-d t / I): relative error ~ k (dt d / I)^2 / 2), exact in its terminal velocity tau / d;
friction is exact for constant forces.  The effort clamp applies to the command only: joint
damping and friction are the joint's physics, added after the clamp, as in a real joint.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .validation import read_only

ACTIVE_SET_ITERATIONS = 50
DESCENT_SWEEPS = 500  # bounded (a real-time step); the active set then finishes exactly
DESCENT_TOLERANCE = 1e-12  # optimality residual (relative) at which coordinate descent stops


@dataclass(frozen=True, eq=False)
class JointDynamics:
    """Per-joint viscous damping d (N m s/rad or N s/m) and Coulomb friction f (N m or N)."""

    damping: np.ndarray
    friction: np.ndarray

    @classmethod
    def of(cls, robot) -> JointDynamics:
        """The robot's joint_damping / joint_friction (zeros for a model without them, e.g.
        the closed form); ValueError naming the joint for a negative or non-finite value."""
        n = robot.n
        values = {}
        for field in ("damping", "friction"):
            array = np.array(getattr(robot, f"joint_{field}", np.zeros(n)), dtype=float)
            if array.shape != (n,):
                raise ValueError(f"joint_{field} must have one value per joint ({n})")
            bad = np.flatnonzero(~(np.isfinite(array) & (array >= 0.0)))
            if bad.size:
                i = int(bad[0])
                raise ValueError(
                    f"joint '{robot.joint_names[i]}': {field} = {array[i]} (expected a finite "
                    f"number >= 0)"
                )
            values[field] = read_only(array)
        return cls(values["damping"], values["friction"])

    @cached_property
    def active(self) -> bool:
        """Whether any joint has damping or friction (otherwise the step is left untouched)."""
        return bool(self.damping.any() or self.friction.any())

    @cached_property
    def _has_friction(self) -> bool:
        return bool(self.friction.any())

    @cached_property
    def _damping_matrix(self) -> np.ndarray:
        return read_only(np.diag(self.damping))

    def apply(self, robot, q, qd, q_free, qd_free, dt: float) -> tuple:
        """(q+, v+) from the rigid-body step (q, qd) -> (q_free, qd_free) of length dt."""
        if not self.active:
            return q_free, qd_free
        inertia = np.asarray(robot.inertia(q_free), dtype=float)
        hessian = inertia + dt * self._damping_matrix
        rhs = inertia @ qd_free
        if self._has_friction:
            v = _coulomb_velocity(hessian, rhs, dt * self.friction)
        else:
            v = np.linalg.solve(hessian, rhs)
        q_next = q_free + (0.5 * dt) * (v - qd_free)
        held = (v == 0.0) & (np.asarray(qd) == 0.0)
        if held.any():
            q_next = np.where(held, q, q_next)
        return q_next, v


def _coulomb_velocity(hessian, rhs, limit) -> np.ndarray:
    """argmin 1/2 v^T H v - rhs^T v + sum_i limit_i |v_i| (H symmetric positive definite).

    Optimality: r = rhs - H v; r_i = limit_i sign(v_i) where v_i != 0, |r_i| <= limit_i where
    v_i = 0.  Active set: solve for the sliding joints with the sticking ones at 0, move a joint
    whose sign flipped to sticking and a sticking joint needing more than its limit to sliding,
    until nothing changes (then the conditions hold: the unique optimum).  If it does not
    settle: coordinate descent (always convergent) to find the pattern, then the active set
    again from that pattern to finish exactly."""
    stuck = np.abs(rhs) <= limit  # start: stuck if its own friction could hold it alone
    sign = np.where(stuck, 0.0, np.sign(rhs))
    v = _active_set(hessian, rhs, limit, stuck, sign)
    if v is not None:
        return v
    v = _coordinate_descent(hessian, rhs, limit)
    stuck = v == 0.0
    polished = _active_set(hessian, rhs, limit, stuck, np.sign(v))
    return v if polished is None else polished


def _active_set(hessian, rhs, limit, stuck, sign):
    """The optimum from a guess of the sticking joints and the others' signs, or None if the
    pattern has not settled within ACTIVE_SET_ITERATIONS."""
    n = rhs.size
    for _ in range(ACTIVE_SET_ITERATIONS):
        slide = ~stuck
        v = np.zeros(n)
        if slide.all():
            v = np.linalg.solve(hessian, rhs - limit * sign)
        elif slide.any():
            h = hessian[slide][:, slide]
            v[slide] = np.linalg.solve(h, rhs[slide] - limit[slide] * sign[slide])
        residual = rhs - hessian @ v
        flipped = slide & (v * sign <= 0.0)
        released = stuck & (np.abs(residual) > limit)
        if not flipped.any() and not released.any():
            return v
        stuck = (stuck & ~released) | flipped
        sign = np.where(stuck, 0.0, np.where(released, np.sign(residual), sign))
    return None


def _coordinate_descent(hessian, rhs, limit) -> np.ndarray:
    """Cyclic coordinate descent with soft thresholding from v = 0 (converges for H > 0),
    until the optimality conditions hold to DESCENT_TOLERANCE (relative) or DESCENT_SWEEPS."""
    v = np.zeros(rhs.size)
    diagonal = np.diag(hessian)
    scale = float(np.abs(rhs).max() + limit.max()) or 1.0
    for _ in range(DESCENT_SWEEPS):
        for i in range(v.size):
            r = rhs[i] - hessian[i] @ v + diagonal[i] * v[i]
            v[i] = np.sign(r) * max(abs(r) - limit[i], 0.0) / diagonal[i]
        r = rhs - hessian @ v
        moving = v != 0.0
        error = max(
            np.abs(r[moving] - limit[moving] * np.sign(v[moving])).max(initial=0.0),
            (np.abs(r[~moving]) - limit[~moving]).max(initial=0.0),
        )
        if error <= DESCENT_TOLERANCE * scale:
            break
    return v
