"""Goal configuration: the bounded inverse kinematics of the goal, used as the posture Z^f.

Beyond the paper, in its structure.  With secondary variables z = q (joint tasks) the potential
of eq. (8) is

    V(y, z) = sum_j alpha_j (f_j(q) - Y^f_j)^2 + sum_k beta_k (q_k - Z^f_k)^2

and U(q) = V(f(q), q).  With any Z^f the two sums conflict and U may have local minima on
another branch of the inverse kinematics, or pressed against a hard stop (issue 16: 12 of 20
random Panda poses reached with Z^f = the middle of the ranges).  When the goal changes, this
module solves

    q* = argmin_q  sum_j alpha_j e_j(q)^2      subject to  lower + mu <= q <= upper - mu

(e = y - Y^f, orientation rows e = log(R_f^T R); scipy.optimize.least_squares, trust-region
reflective, the residual e (m, rad) and its Jacobian J_y from the tasks), first from the
current q (a solution from there is kept: its branch), else from seeded restarts drawn in the
joint box until ENOUGH of them meet the goal, keeping the one nearest the current q (Euclidean
in q).  mu = MARGIN_RATIO of each range keeps q* off the stops; a goal reachable only closer to
a stop is solved again with mu = 0.1 % of each range, then mu = 0 (MARGINS), each time from
the ENOUGH best configurations missed so far and EXTRA_RESTARTS new seeded starts.

Z^f = q* then makes U's minimum 0 at q*, where y and z both meet their goals: the weighted sum
is a joint-space PD towards q* (the straight line from q to q* stays in the convex joint box)
plus the task-space pull, and the prioritized mode's null-space motion has q* to go to.
Q_p = -dU/dq, gravity compensation and the optimal damping are unchanged, so W = T + U is
non-increasing between goal changes as before (tested).

A goal no configuration reaches: the best miss is polished on sum alpha_j e_j^2 (the closest
pose in V's metric, so V's gradient of the goal term vanishes at q* and the arm rests there),
reached = False, and the caller warns (message).

Built only on the RobotModel protocol methods the tasks use (point, point_jacobian,
frame_rotation, frame_angular_jacobian) and the joint limits.  The solve is deterministic (a
fixed seed): the offline loop, the lockstep run and a node compute the same q*.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

MARGIN_RATIO = 0.02  # of each joint range: q* stays this far from the stops when it can
#: the margins tried in turn: a goal reachable only nearer a stop is solved again with 0.1 %
#: of the range (seed 2026 Panda target 82: joint 7 0.054 rad from its stop; target 79:
#: joint 6 0.0082 rad from it, where the bound 0 put q* on the stop and the arm rested
#: pressed on it), and only then on the stop itself
MARGINS = (MARGIN_RATIO, MARGIN_RATIO / 20.0, 0.0)
RESTARTS = 12  # seeded random starts after the current q
#: further seeded starts of the pass without the margin (a goal the margin's box does not
#: reach: issue 16's seed 2026 target 82 needs joint 7 0.054 rad from its stop, and the 3 best
#: misses of the first pass led to none of its branches)
EXTRA_RESTARTS = 24
SEED = 16  # the restarts' numpy Generator seed (issue 16)
GOAL_TOLERANCE = 1e-7  # |e|_inf (m, rad) below which the goal is met by q*
MAX_EVALUATIONS = 200  # per start
ENOUGH = 3  # restarts stop after this many solutions (the nearest of them is kept)


@dataclass(frozen=True, eq=False)
class GoalConfiguration:
    """The result of solve_goal_configuration."""

    q: np.ndarray  # q*, (n,)
    error: np.ndarray  # e(q*) = y(q*) - Y^f, (m,)
    reached: bool  # |e|_inf <= GOAL_TOLERANCE
    starts: int  # starts tried
    margin: float  # the margin ratio the solution satisfies (one of MARGINS)

    @property
    def message(self) -> str:
        if self.reached:
            return f"goal configuration found ({self.starts} start(s))"
        return (
            f"goal unreachable within the joint limits: the closest configuration found "
            f"({self.starts} starts) leaves |y - Y^f| = {np.abs(self.error).max():.3g} "
            f"(error {np.round(self.error, 6).tolist()}); the arm goes to rest there"
        )


def _box(robot):
    lower = np.asarray(robot.lower_limits, dtype=float)
    upper = np.asarray(robot.upper_limits, dtype=float)
    revolute = np.asarray([t == "revolute" for t in robot.joint_types])
    # unlimited revolute joints are searched over [-pi, pi]; unlimited prismatic ones stay free
    sample_lower = np.where(np.isfinite(lower), lower, np.where(revolute, -math.pi, -1.0))
    sample_upper = np.where(np.isfinite(upper), upper, np.where(revolute, math.pi, 1.0))
    return lower, upper, sample_lower, sample_upper


def nearest_turn(q, q_ref, revolute, lower, upper) -> np.ndarray:
    """q with each revolute joint's angle moved by whole turns 2 pi n to the value nearest
    q_ref within [lower, upper] (where a turn fits: an unlimited joint, or one whose range
    spans more than a turn).  Every frame's pose is a function of the angles mod 2 pi, so the
    goal is met as before, and the posture does not send a joint around the long way (a
    continuous joint's solution -9.95 rad for an arm at 0)."""
    q = np.array(q, dtype=float)
    turn = 2.0 * math.pi
    with np.errstate(invalid="ignore"):  # inf - inf cannot occur: q is finite
        fewest = np.ceil((np.asarray(lower, dtype=float) - q) / turn)  # -inf if unlimited
        most = np.floor((np.asarray(upper, dtype=float) - q) / turn)
    turns = np.clip(np.round((np.asarray(q_ref, dtype=float) - q) / turn), fewest, most)
    return np.where(revolute & (fewest <= most), q + turn * turns, q)


def solve_goal_configuration(
    robot, tasks, goal, weights, q_start, yield_gil: bool = False
) -> GoalConfiguration:
    """q* for the goal `goal` of the TaskSet `tasks` with weights alpha (module docstring).

    yield_gil: release the GIL (time.sleep(0)) before every evaluation, so that a control
    thread beside this one (the node's) waits at most one evaluation (~0.1 ms), not Python's
    5 ms switch interval."""
    goal = np.asarray(goal, dtype=float)
    # the search runs on e itself (m, rad): with the weights' scales (sqrt(alpha): 14 and 4.5
    # on the shipped files) it stalled on 1 UR5 target in 10 that it solves from the current
    # q unweighted; the weights only choose the closest point of an unreachable goal (polish)
    alpha = np.sqrt(np.asarray(weights, dtype=float))
    sqrt_w = np.ones_like(alpha)
    q_start = np.asarray(q_start, dtype=float)
    lower, upper, sample_lower, sample_upper = _box(robot)
    revolute = np.asarray([t == "revolute" for t in robot.joint_types])
    rng = np.random.default_rng(SEED)
    starts = [q_start] + [rng.uniform(sample_lower, sample_upper) for _ in range(RESTARTS)]
    # only the joints the tasks move are solved for (a finger, say, stays where it is)
    _, _, jacobian = tasks.errors(robot, q_start, goal)
    active = np.flatnonzero(np.abs(jacobian).max(axis=0) > 0.0)
    if active.size == 0:
        active = np.arange(robot.n)

    def residual(x, base):
        if yield_gil:
            time.sleep(0)
        q = base.copy()
        q[active] = x
        _, error, _ = tasks.errors(robot, q, goal)
        return sqrt_w * error

    def residual_jacobian(x, base):
        if yield_gil:
            time.sleep(0)
        q = base.copy()
        q[active] = x
        _, _, jac = tasks.errors(robot, q, goal)
        return sqrt_w[:, None] * jac[:, active]

    misses = []  # (cost, q, error, margin) of the starts that did not meet the goal
    tried = 0
    span = np.where(np.isfinite(upper - lower), upper - lower, 0.0)
    for margin in MARGINS:
        lo = np.where(np.isfinite(lower), lower + margin * span, -np.inf)[active]
        hi = np.where(np.isfinite(upper), upper - margin * span, np.inf)[active]
        if margin < MARGIN_RATIO:  # again nearer the stops: the ENOUGH best misses, new starts
            misses.sort(key=lambda item: item[0])
            starts = [item[1] for item in misses[:ENOUGH]] + [
                rng.uniform(sample_lower, sample_upper) for _ in range(EXTRA_RESTARTS)
            ]
        found = []
        for k, start in enumerate(starts):
            with np.errstate(invalid="ignore"):  # inf - inf of an unlimited joint
                x0 = np.clip(start[active], lo + 1e-12 * (hi - lo), hi - 1e-12 * (hi - lo))
            x0 = np.where(np.isfinite(x0), x0, start[active])
            solution = least_squares(
                residual,
                x0,
                jac=residual_jacobian,
                bounds=(lo, hi),
                method="trf",
                xtol=1e-12,
                ftol=1e-14,
                gtol=1e-14,
                max_nfev=MAX_EVALUATIONS,
                args=(q_start,),
            )
            tried += 1
            q = q_start.copy()
            q[active] = solution.x
            full_lo, full_hi = lower.copy(), upper.copy()
            full_lo[active], full_hi[active] = lo, hi
            q = nearest_turn(q, q_start, revolute, full_lo, full_hi)
            _, error, _ = tasks.errors(robot, q, goal)
            if float(np.abs(error).max()) <= GOAL_TOLERANCE:
                found.append((float(np.linalg.norm(q - q_start)), q, error))
                if (k == 0 and margin > 0.0) or len(found) >= ENOUGH:
                    break  # reached from the current q (its branch), or enough to choose from
            else:
                misses.append((float(solution.cost), q, error, margin))
        if found:
            _, q, error = min(found, key=lambda item: item[0])
            return GoalConfiguration(q, error, True, tried, margin)
    _, q, error, margin = min(misses, key=lambda item: item[0])
    # unreachable: the closest point in the metric of V, sum alpha_j e_j^2, from the best miss
    sqrt_w = alpha
    solution = least_squares(
        residual,
        q[active],
        jac=residual_jacobian,
        bounds=(lo, hi),
        method="trf",
        xtol=1e-12,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=MAX_EVALUATIONS,
        args=(q_start,),
    )
    q = q_start.copy()
    q[active] = solution.x
    _, error, _ = tasks.errors(robot, q, goal)
    return GoalConfiguration(q, error, bool(np.abs(error).max() <= GOAL_TOLERANCE), tried + 1, 0.0)


def with_goal_posture(robot, parameters, q, yield_gil: bool = False):
    """(parameters with Z^f = q* on its joint z tasks, GoalConfiguration) for goal_posture
    'ik'; (parameters, None) for 'none'.  q: the configuration the arm is at."""
    if parameters.goal_posture != "ik":
        return parameters, None
    solution = solve_goal_configuration(
        robot, parameters.y_tasks, parameters.y_goal, parameters.y_weights, q, yield_gil
    )
    z_goal = [float(solution.q[task.index]) for task in parameters.z_tasks.tasks]
    return parameters.with_updates(robot, {"z_goal": z_goal}), solution


class GoalPostureSolver:
    """with_goal_posture off the control thread (the node's; the offline loop solves in line).

    request() starts the solve for a parameter set and the configuration the arm is at, in a
    daemon worker thread (blocking=True: in the caller's thread, before it returns); take()
    returns (base, solved, GoalConfiguration) once, when the newest request has finished, else
    None.  A newer request supersedes an unfinished one, whose result is dropped.  The caller
    puts `solved` in force only if `base` is still the set in force (a parameter change in the
    meantime makes a new request).  Nothing here blocks the caller unless blocking is True.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._generation = 0
        self._result = None
        self.failures = 0

    def request(self, robot, parameters, q, blocking: bool = False) -> None:
        with self._lock:
            self._generation += 1
            generation = self._generation
            self._result = None
        q = np.array(q, dtype=float)
        if blocking:
            self._solve(generation, robot, parameters, q)
        else:
            threading.Thread(
                target=self._solve,
                args=(generation, robot, parameters, q),
                name="goal_posture",
                daemon=True,
            ).start()

    def _solve(self, generation, robot, parameters, q) -> None:
        try:
            solved, solution = with_goal_posture(robot, parameters, q, yield_gil=True)
            result = (parameters, solved, solution)
        except Exception as error:  # noqa: BLE001 - reported by take(), never lost
            result = (parameters, None, error)
        with self._lock:
            if generation == self._generation:
                self._result = result

    def take(self):
        with self._lock:
            result, self._result = self._result, None
        return result
