"""Weights of V from natural frequencies: alpha_g = omega^2 / (2 mean_q lambda_max(J_g A^-1 J_g^T)).

Beyond the paper, in its structure.  Near a goal the potential of eq. (8),

    V = sum_g alpha_g |e_g|^2,

gives the joint forces Q_p = -dU/dq ~ -K dq with K = sum_g 2 alpha_g J_g^T J_g, and with
gravity compensated the linearised arm is A dq'' + D dq' + K dq = 0: its modes have
omega^2 = the generalised eigenvalues of (K, A).  One group g alone (a point's three rows, an
orientation's three rows, one joint) has its fastest mode at

    omega_g^2 = 2 alpha_g lambda_max(J_g A^-1 J_g^T)      (1/s^2)

(J_g A^-1 J_g^T is the inverse of the group's operational-space inertia: 1/kg for a point,
1/(kg m^2) for an orientation or a joint).  Equal weights on an arm with a heavy shoulder and
a light wrist put the wrist's modes 10-100x above the shoulder's: the sampled loop's bound
(parameters._check_sampling, zeta omega T <= 0.5) then forces every weight down until the
shoulder crawls (the xArm7 at 500 Hz: weights 1/16 of the Panda's, 0 of 20 random poses
reached in 10 s).  Choosing

    alpha_g = omega_g^2 / (2 mean_q lambda_max(J_g(q) A(q)^-1 J_g(q)^T))

over seeded random configurations in the joint box gives every group the same typical
frequency instead, so no light link sets the pace of a heavy one.  Critical damping (damping.py)
then gives every mode the same decay.  The weights are still the user's parameters: this is
how study.py's generated configurations choose them, a recipe a user may run on an arm.
"""

from __future__ import annotations

import math

import numpy as np

from .tasks import task_groups

SAMPLES = 64  # random configurations the mean is taken over
SEED = 17  # their numpy Generator seed


def configurations(robot, samples: int = SAMPLES, seed: int = SEED) -> np.ndarray:
    """(samples, n) configurations uniform in the joint box (an unlimited revolute joint:
    [-pi, pi]; an unlimited prismatic one: [-1, 1] m), from a fixed seed."""
    lower = np.asarray(robot.lower_limits, dtype=float)
    upper = np.asarray(robot.upper_limits, dtype=float)
    revolute = np.asarray([t == "revolute" for t in robot.joint_types])
    lower = np.where(np.isfinite(lower), lower, np.where(revolute, -math.pi, -1.0))
    upper = np.where(np.isfinite(upper), upper, np.where(revolute, math.pi, 1.0))
    rng = np.random.default_rng(seed)
    return lower + (upper - lower) * rng.random((samples, robot.n))


def group_inverse_inertia(robot, tasks, samples: int = SAMPLES, seed: int = SEED) -> list[float]:
    """Per task group of `tasks` (a TaskSet; tasks.task_groups), the mean over `samples`
    configurations of lambda_max(J_g A^-1 J_g^T) (1/kg for point rows, 1/(kg m^2) for
    orientation or joint rows)."""
    groups = task_groups(tasks.tasks)
    totals = np.zeros(len(groups))
    qs = configurations(robot, samples, seed)
    for q in qs:
        _, jacobian = tasks.evaluate(robot, q)
        inverse = np.linalg.inv(np.asarray(robot.inertia(q), dtype=float))
        for g, rows in enumerate(groups):
            block = jacobian[rows]
            totals[g] += float(np.linalg.eigvalsh(block @ inverse @ block.T)[-1])
    return (totals / len(qs)).tolist()


def frequency_weights(robot, tasks, omega, samples: int = SAMPLES, seed: int = SEED):
    """Weights (one per task row) giving each task group of `tasks` the natural frequency
    omega (rad/s; a number, or one per group) on average over the joint box (module
    docstring): alpha_g = omega_g^2 / (2 mean lambda_max(J_g A^-1 J_g^T)), the same for every
    row of a group."""
    groups = task_groups(tasks.tasks)
    omegas = np.broadcast_to(np.asarray(omega, dtype=float), (len(groups),))
    inverse = group_inverse_inertia(robot, tasks, samples, seed)
    weights = np.empty(len(tasks))
    for rows, w, c in zip(groups, omegas, inverse, strict=True):
        weights[rows] = w * w / (2.0 * c)
    return weights.tolist()
