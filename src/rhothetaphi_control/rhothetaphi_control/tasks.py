"""Task variables of §4: goal variables y_j = f_j(q) and secondary variables z_k = h_k(q).

Every task variable is a scalar function of the joint coordinates q with a Jacobian row
d(task)/dq taken from the model.  Three kinds are declared in configuration as ROS-friendly
strings (ROS parameters cannot hold dictionaries), one string per task variable:

    joint <joint>                        z = q_joint                        (eq. 11: z1 = x2)
    point <body> <x|y|z> [ox oy oz]      base-frame coordinate of the point at offset
                                         (ox, oy, oz) in <body>'s frame (default 0 0 0);
                                         <body>: any of robot.frame_names (a body, the
                                         root or a URDF link merged by a fixed joint)
                                         (eq. 11: y1 = (l x3 + l') cos a1 cos a2 is
                                         "point telescope y 0.0 0.29 0.0")
    limit_margin <joint>                 m = (q - lower)(upper - q) / (upper - lower):
                                         smooth, 0 at either limit, ~ the distance to the
                                         nearer limit close to it, (upper - lower) / 4 at the
                                         middle of the range (the paper's §1: keep the joints
                                         far from their limits)

Tokens are separated by white space; numbers are Python floats.  Each task also knows its
*reach*, the closed interval of values it can take over the joint ranges, so that a goal
outside it is rejected before it is used:
  - joint: [lower, upper] of the joint;
  - point: [min, max] of the coordinate over the joint box (found by sampling the box and
    polishing the extremes with a bounded quasi-Newton search; revolute joints without limits
    are taken over [-pi, pi], an unlimited prismatic joint makes the reach unbounded);
  - limit_margin: [0, (upper - lower) / 4].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

AXES = {"x": 0, "y": 1, "z": 2}
TASK_KINDS = ("joint", "point", "limit_margin")
REACH_SAMPLES = 2048
REACH_TOLERANCE = 1e-6
MAX_OFFSET = 1e6  # m, |ox|, |oy|, |oz| of a point task (larger ones overflow the potential)


class TaskDefinitionError(ValueError):
    """A task string that cannot be parsed or does not fit the robot."""


@dataclass(frozen=True)
class JointTask:
    """z = q_i: a joint coordinate."""

    joint: str
    index: int
    reach: tuple[float, float]

    kind = "joint"

    def value(self, robot, q: np.ndarray) -> float:
        return float(q[self.index])

    def jacobian(self, robot, q: np.ndarray) -> np.ndarray:
        row = np.zeros(robot.n)
        row[self.index] = 1.0
        return row

    def describe(self) -> str:
        return f"joint {self.joint}"


@dataclass(frozen=True)
class PointTask:
    """Base-frame coordinate (x, y or z) of a point fixed on a body."""

    body: str
    axis: int
    offset: tuple[float, float, float]
    reach: tuple[float, float]

    kind = "point"

    def value(self, robot, q: np.ndarray) -> float:
        return float(robot.point(q, self.body, np.asarray(self.offset))[self.axis])

    def jacobian(self, robot, q: np.ndarray) -> np.ndarray:
        return np.asarray(robot.point_jacobian(q, self.body, np.asarray(self.offset))[self.axis])

    def describe(self) -> str:
        axis = "xyz"[self.axis]
        return f"point {self.body} {axis} " + " ".join(repr(c) for c in self.offset)


@dataclass(frozen=True)
class LimitMarginTask:
    """m = (q_i - lower)(upper - q_i) / (upper - lower), a smooth margin to the joint limits."""

    joint: str
    index: int
    lower: float
    upper: float
    reach: tuple[float, float]

    kind = "limit_margin"

    def value(self, robot, q: np.ndarray) -> float:
        x = q[self.index]
        return float((x - self.lower) * (self.upper - x) / (self.upper - self.lower))

    def jacobian(self, robot, q: np.ndarray) -> np.ndarray:
        row = np.zeros(robot.n)
        x = q[self.index]
        row[self.index] = (self.upper + self.lower - 2.0 * x) / (self.upper - self.lower)
        return row

    def describe(self) -> str:
        return f"limit_margin {self.joint}"


Task = JointTask | PointTask | LimitMarginTask


def _joint_index(robot, name: str, entry: str) -> int:
    if name not in robot.joint_names:
        raise TaskDefinitionError(
            f"{entry!r}: unknown joint {name!r} (joints: {', '.join(robot.joint_names)})"
        )
    return robot.joint_names.index(name)


def _search_box(robot) -> tuple[np.ndarray, np.ndarray, bool]:
    """Joint box used to compute point reaches; bounded is False if a prismatic joint is free."""
    lower = np.array(robot.lower_limits, dtype=float)
    upper = np.array(robot.upper_limits, dtype=float)
    bounded = True
    for i, kind in enumerate(robot.joint_types):
        if kind == "revolute":
            lower[i] = max(lower[i], -math.pi) if np.isfinite(lower[i]) else -math.pi
            upper[i] = min(upper[i], math.pi) if np.isfinite(upper[i]) else math.pi
        elif not (np.isfinite(lower[i]) and np.isfinite(upper[i])):
            bounded = False
    return lower, upper, bounded


def point_coordinate_reach(robot, body, axis: int, offset) -> tuple[float, float]:
    """[min, max] of a point coordinate over the joint box (sampling, then bounded L-BFGS-B).

    Deterministic (fixed seed).  The extremes are polished with the model's point Jacobian, so
    the interval is the true range up to the optimiser's tolerance on well-behaved arms; the
    validation that uses it adds REACH_TOLERANCE.
    """
    from scipy.optimize import minimize

    lower, upper, bounded = _search_box(robot)
    if not bounded:
        return (-math.inf, math.inf)
    offset = np.asarray(offset, dtype=float)
    rng = np.random.default_rng(12345)
    corners = np.array(
        np.meshgrid(*[[lo, (lo + hi) / 2, hi] for lo, hi in zip(lower, upper, strict=True)])
    )
    corners = corners.reshape(robot.n, -1).T if robot.n <= 8 else np.empty((0, robot.n))
    samples = np.vstack([corners, lower + (upper - lower) * rng.random((REACH_SAMPLES, robot.n))])
    values = np.array([robot.point(q, body, offset)[axis] for q in samples])
    bounds = list(zip(lower, upper, strict=True))
    extremes = []
    for sign in (1.0, -1.0):
        best = sign * values
        start_indices = np.argsort(best)[:3]
        found = best[start_indices[0]]
        for index in start_indices:
            result = minimize(
                lambda q, s=sign: s * robot.point(q, body, offset)[axis],
                samples[index],
                jac=lambda q, s=sign: s * np.asarray(robot.point_jacobian(q, body, offset)[axis]),
                bounds=bounds,
                method="L-BFGS-B",
            )
            found = min(found, float(result.fun))
        extremes.append(sign * found)
    return (extremes[0], extremes[1])


def parse_task(robot, entry: str) -> Task:
    """Parse one task string (grammar in the module docstring); raises TaskDefinitionError."""
    if not isinstance(entry, str):
        raise TaskDefinitionError(f"{entry!r}: a task definition must be a string")
    tokens = entry.split()
    if not tokens:
        raise TaskDefinitionError(f"{entry!r}: empty task definition")
    kind, args = tokens[0], tokens[1:]
    if kind == "joint":
        if len(args) != 1:
            raise TaskDefinitionError(f"{entry!r}: expected 'joint <joint>'")
        index = _joint_index(robot, args[0], entry)
        reach = (float(robot.lower_limits[index]), float(robot.upper_limits[index]))
        return JointTask(args[0], index, reach)
    if kind == "limit_margin":
        if len(args) != 1:
            raise TaskDefinitionError(f"{entry!r}: expected 'limit_margin <joint>'")
        index = _joint_index(robot, args[0], entry)
        lower, upper = float(robot.lower_limits[index]), float(robot.upper_limits[index])
        if not (math.isfinite(lower) and math.isfinite(upper)) or upper <= lower:
            raise TaskDefinitionError(
                f"{entry!r}: joint {args[0]!r} needs finite limits with lower < upper for a "
                f"limit margin (has [{lower}, {upper}])"
            )
        return LimitMarginTask(args[0], index, lower, upper, (0.0, (upper - lower) / 4.0))
    if kind == "point":
        if len(args) not in (2, 5):
            raise TaskDefinitionError(f"{entry!r}: expected 'point <body> <x|y|z> [ox oy oz]'")
        body, axis_name = args[0], args[1]
        frames = getattr(robot, "frame_names", robot.body_names)  # bodies and fixed frames
        if body not in frames:
            raise TaskDefinitionError(
                f"{entry!r}: unknown body {body!r} (bodies and frames: {', '.join(frames)})"
            )
        if axis_name not in AXES:
            raise TaskDefinitionError(f"{entry!r}: axis must be x, y or z, not {axis_name!r}")
        try:
            offset = tuple(float(a) for a in args[2:]) if len(args) == 5 else (0.0, 0.0, 0.0)
        except ValueError as error:
            raise TaskDefinitionError(f"{entry!r}: offset must be three numbers") from error
        if not all(math.isfinite(c) for c in offset):
            raise TaskDefinitionError(f"{entry!r}: offset must be finite")
        if not all(abs(c) <= MAX_OFFSET for c in offset):
            raise TaskDefinitionError(
                f"{entry!r}: offset components must be at most {MAX_OFFSET:g} m in magnitude"
            )
        axis = AXES[axis_name]
        reach = point_coordinate_reach(robot, body, axis, offset)
        return PointTask(body, axis, offset, reach)
    raise TaskDefinitionError(
        f"{entry!r}: unknown task kind {kind!r} (expected one of {', '.join(TASK_KINDS)})"
    )


class TaskSet:
    """An ordered list of scalar tasks evaluated together: values (m,) and Jacobian (m, n)."""

    def __init__(self, tasks: tuple[Task, ...]):
        self.tasks = tuple(tasks)

    def __len__(self) -> int:
        return len(self.tasks)

    def evaluate(self, robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Task values and their Jacobian d(task)/dq at q.

        Point tasks on the same body and offset share one call of point / point_jacobian;
        joint tasks are read off q directly.
        """
        values = np.empty(len(self.tasks))
        jacobian = np.zeros((len(self.tasks), robot.n))
        cache: dict = {}
        for i, task in enumerate(self.tasks):
            kind = task.kind
            if kind == "joint":
                values[i] = q[task.index]
                jacobian[i, task.index] = 1.0
            elif kind == "point":
                key = (task.body, task.offset)
                if key not in cache:
                    offset = np.asarray(task.offset)
                    cache[key] = (
                        robot.point(q, task.body, offset),
                        robot.point_jacobian(q, task.body, offset),
                    )
                point, point_jacobian = cache[key]
                values[i] = point[task.axis]
                jacobian[i] = point_jacobian[task.axis]
            else:
                values[i] = task.value(robot, q)
                jacobian[i] = task.jacobian(robot, q)
        return values, jacobian
