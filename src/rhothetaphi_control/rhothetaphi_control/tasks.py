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
    axis <frame> <x|y|z> [ux uy uz]      base-frame coordinate of the frame's unit vector
                                         u / |u| (frame axes, default 0 0 1: its z axis);
                                         three rows x, y, z with goals (dx, dy, dz) give
                                         V = alpha |R u - d|^2 = 2 alpha (1 - cos theta) for a
                                         unit d: the axis aligned with the base direction d
    orientation <frame> <x|y|z>          component of the orientation error
                                         e = log(R_f^T R) (rad) about the goal frame's x, y, z
                                         axis; the three rows x, y, z of a frame come together,
                                         consecutive, in one task list, and their three goal
                                         entries are the goal orientation R_f as roll, pitch,
                                         yaw (rad, the URDF / tf2 convention
                                         R_f = Rz(yaw) Ry(pitch) Rx(roll), base frame).  A row
                                         reports Y^f + e (so y - Y^f = e like every task);
                                         V = alpha |e|^2 = alpha theta^2 with equal weights

Tokens are separated by white space; numbers are Python floats.  Each task also knows its
*reach*, the closed interval of values it can take over the joint ranges, so that a goal
outside it is rejected before it is used:
  - joint: [lower, upper] of the joint;
  - point: [min, max] of the coordinate over the joint box (found by sampling the box and
    polishing the extremes with a bounded quasi-Newton search; revolute joints without limits
    are taken over [-pi, pi], an unlimited prismatic joint makes the reach unbounded);
  - limit_margin: [0, (upper - lower) / 4];
  - axis: [-1, 1] (a unit vector's coordinate);
  - orientation: roll, pitch, yaw in [-2 pi, 2 pi] (any orientation; a goal in degrees by
    mistake is refused).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from rhothetaphi_model.rotations import (
    log_rotation,
    matrix_rpy,
    right_jacobian_inverse,
    rpy_matrix,
)

AXES = {"x": 0, "y": 1, "z": 2}
TASK_KINDS = ("joint", "point", "limit_margin", "axis", "orientation")
ORIENTATION_REACH = (-2.0 * math.pi, 2.0 * math.pi)  # rad, roll, pitch or yaw of a goal
REACH_SAMPLES = 2048
REACH_TOLERANCE = 1e-6
REACH_METHOD = "TNC"  # bounded truncated Newton: no BLAS threads (L-BFGS-B stalled, below)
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


@dataclass(frozen=True)
class AxisTask:
    """Base-frame coordinate (x, y or z) of a unit vector u fixed in a frame: (R u)_axis."""

    frame: str
    axis: int
    vector: tuple[float, float, float]  # u, unit length, frame axes
    reach: tuple[float, float] = (-1.0, 1.0)

    kind = "axis"

    def value(self, robot, q: np.ndarray) -> float:
        return float(robot.frame_rotation(q, self.frame)[self.axis] @ np.asarray(self.vector))

    def jacobian(self, robot, q: np.ndarray) -> np.ndarray:
        """d(R u)/dq column j = w_j x (R u), w_j the frame's angular Jacobian column."""
        direction = robot.frame_rotation(q, self.frame) @ np.asarray(self.vector)
        angular = robot.frame_angular_jacobian(q, self.frame)
        return np.cross(angular.T, direction).T[self.axis]

    def describe(self) -> str:
        return f"axis {self.frame} {'xyz'[self.axis]} " + " ".join(repr(c) for c in self.vector)


@dataclass(frozen=True)
class OrientationTask:
    """Component (about the goal frame's x, y or z axis) of e = log(R_f^T R), rad.

    One of the three consecutive rows x, y, z of a frame; their goals are R_f's roll, pitch,
    yaw.  TaskSet evaluates the three together (``orientation_rows``): values Y^f + e and
    Jacobian de/dq = Jr^-1(e) R^T J_w (d(R_f^T R)/dt = (R_f^T R) [R^T w]x, rotations.py).
    """

    frame: str
    axis: int
    reach: tuple[float, float] = ORIENTATION_REACH

    kind = "orientation"

    def describe(self) -> str:
        return f"orientation {self.frame} {'xyz'[self.axis]}"


Task = JointTask | PointTask | LimitMarginTask | AxisTask | OrientationTask


def orientation_rows(robot, q, frame, rpy) -> tuple[np.ndarray, np.ndarray]:
    """e = log(R_f^T R) (3,) and de/dq = Jr^-1(e) R^T J_w (3, n) of a frame, R_f from rpy."""
    rotation = robot.frame_rotation(q, frame)
    error = log_rotation(rpy_matrix(rpy).T @ rotation)
    angular = robot.frame_angular_jacobian(q, frame)
    return error, right_jacobian_inverse(error) @ (rotation.T @ angular)


def pose_task_definitions(frame: str) -> list[str]:
    """The six task strings of a frame's pose: point x, y, z (m) and orientation x, y, z."""
    return [f"point {frame} {a}" for a in "xyz"] + [f"orientation {frame} {a}" for a in "xyz"]


def pose_goal(robot, q, frame: str) -> list[float]:
    """The goal of ``pose_task_definitions(frame)`` that the configuration q reaches: the
    frame's origin x, y, z (m) and roll, pitch, yaw (rad) in the base frame."""
    placement = robot.frame_transform(q, frame)
    return placement[:3, 3].tolist() + matrix_rpy(placement[:3, :3]).tolist()


def task_groups(tasks) -> list[list[int]]:
    """Indices of the task rows that measure one vector, in order of first appearance: point
    rows of one body and offset, axis rows of one frame and vector, the orientation rows of
    one frame; every other row is a group of its own (metrics measure a group as a vector)."""
    groups: dict = {}
    for i, task in enumerate(tasks):
        if task.kind == "point":
            key = ("point", task.body, task.offset)
        elif task.kind == "axis":
            key = ("axis", task.frame, task.vector)
        elif task.kind == "orientation":
            key = ("orientation", task.frame)
        else:
            key = ("row", i)
        groups.setdefault(key, []).append(i)
    return list(groups.values())


def stacked_task_groups(y_tasks, z_tasks) -> tuple[list[list[int]], list[list[int]]]:
    """task_groups of y and of z as columns of (y, z) stacked: z's shifted by len(y_tasks)."""
    m = len(y_tasks)
    return task_groups(y_tasks), [[m + i for i in group] for group in task_groups(z_tasks)]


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


#: Sampled points per (robot, body, offset): the x, y and z tasks of one point share them.
_SAMPLE_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _reach_samples(robot, body, offset, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """(samples (S, n), their points (S, 3)): the 3^n grid (n <= 8) and REACH_SAMPLES random
    configurations of the box (fixed seed), evaluated in one batch when the model can."""
    key = (body, tuple(offset.tolist()))
    try:
        cache = _SAMPLE_CACHE.setdefault(robot, {})
    except TypeError:  # a model that takes no weak references: no cache
        cache = {}
    if key in cache:
        return cache[key]
    rng = np.random.default_rng(12345)
    if robot.n <= 8:
        levels = [[lo, (lo + hi) / 2, hi] for lo, hi in zip(lower, upper, strict=True)]
        grid = np.stack(np.meshgrid(*levels, indexing="ij"), axis=-1).reshape(-1, robot.n)
    else:
        grid = np.empty((0, robot.n))
    samples = np.vstack([grid, lower + (upper - lower) * rng.random((REACH_SAMPLES, robot.n))])
    points = robot.points(samples, body, offset)
    cache[key] = (samples, points)
    return samples, points


def point_coordinate_reach(robot, body, axis: int, offset) -> tuple[float, float]:
    """[min, max] of a point coordinate over the joint box (sampling, then bounded L-BFGS-B).

    Deterministic (fixed seed).  The samples (the 3^n grid of lower / middle / upper values
    for n <= 8 and REACH_SAMPLES random configurations) are evaluated once per point, in one
    batch (``robot.points``), and shared by its x, y and z tasks; the three best samples of
    each extreme are polished with the model's point Jacobian, so the interval is the true
    range up to the optimiser's tolerance on well-behaved arms; the validation that uses it
    adds REACH_TOLERANCE.  7-DOF Panda: ~0.1 s per point on an idle machine (docs/CONTROL.md).
    """
    from scipy.optimize import minimize

    lower, upper, bounded = _search_box(robot)
    if not bounded:
        return (-math.inf, math.inf)
    offset = np.asarray(offset, dtype=float)
    samples, points = _reach_samples(robot, body, offset, lower, upper)
    values = points[:, axis]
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
                method=REACH_METHOD,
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
    if kind in ("axis", "orientation"):
        usage = (
            "'axis <frame> <x|y|z> [ux uy uz]'"
            if kind == "axis"
            else "'orientation <frame> <x|y|z>'"
        )
        if len(args) not in ((2, 5) if kind == "axis" else (2,)):
            raise TaskDefinitionError(f"{entry!r}: expected {usage}")
        frame, axis_name = args[0], args[1]
        _check_frame(robot, frame, entry)
        if axis_name not in AXES:
            raise TaskDefinitionError(f"{entry!r}: axis must be x, y or z, not {axis_name!r}")
        if kind == "orientation":
            return OrientationTask(frame, AXES[axis_name])
        try:
            vector = np.array([float(a) for a in args[2:]]) if len(args) == 5 else np.eye(3)[2]
        except ValueError as error:
            raise TaskDefinitionError(f"{entry!r}: vector must be three numbers") from error
        norm = float(np.linalg.norm(vector)) if np.isfinite(vector).all() else math.nan
        if not (math.isfinite(norm) and 1e-9 < norm <= MAX_OFFSET):
            raise TaskDefinitionError(
                f"{entry!r}: vector must be finite and not zero (|u| = {norm:g})"
            )
        return AxisTask(frame, AXES[axis_name], tuple(float(c) for c in vector / norm))
    raise TaskDefinitionError(
        f"{entry!r}: unknown task kind {kind!r} (expected one of {', '.join(TASK_KINDS)})"
    )


def _check_frame(robot, frame, entry):
    frames = getattr(robot, "frame_names", robot.body_names)
    if frame not in frames:
        raise TaskDefinitionError(
            f"{entry!r}: unknown frame {frame!r} (bodies and frames: {', '.join(frames)})"
        )
    if not hasattr(robot, "frame_angular_jacobian"):
        raise TaskDefinitionError(
            f"{entry!r}: the model {type(robot).__name__} has no frame orientations"
        )


def orientation_group_problem(tasks) -> tuple[int, str] | None:
    """(entry, problem) if the orientation rows are not complete consecutive x, y, z triples
    of one frame, else None."""
    i = 0
    while i < len(tasks):
        task = tasks[i]
        if task.kind != "orientation":
            i += 1
            continue
        if task.axis != 0:
            return i, (
                f"'{task.describe()}' must follow 'orientation {task.frame} x' (an orientation "
                f"is the three consecutive rows x, y, z of a frame)"
            )
        for k in (1, 2):
            expected = f"orientation {task.frame} {'xyz'[k]}"
            if i + k >= len(tasks) or tasks[i + k].describe() != expected:
                found = repr(tasks[i + k].describe()) if i + k < len(tasks) else "the end"
                return i + k, (
                    f"expected {expected!r}, found {found} (an orientation is the three "
                    f"consecutive rows x, y, z of a frame)"
                )
        i += 3
    return None


class TaskSet:
    """An ordered list of scalar tasks evaluated together: values (m,) and Jacobian (m, n).

    Orientation rows need their goal (R_f): ``evaluate`` and ``errors`` take the goal vector
    of the whole set (None: the zero goal).
    """

    def __init__(self, tasks: tuple[Task, ...]):
        self.tasks = tuple(tasks)
        problem = orientation_group_problem(self.tasks)
        if problem is not None:
            raise TaskDefinitionError(f"entry {problem[0]}: {problem[1]}")
        self._orientation_starts = tuple(
            i for i, t in enumerate(self.tasks) if t.kind == "orientation" and t.axis == 0
        )
        self._plan = _FramePlan(self.tasks)

    def __len__(self) -> int:
        return len(self.tasks)

    def evaluate(self, robot, q: np.ndarray, goal=None) -> tuple[np.ndarray, np.ndarray]:
        """Task values and their Jacobian d(task)/dq at q (orientation rows: Y^f + e)."""
        values, _, jacobian = self.errors(robot, q, goal)
        return values, jacobian

    def errors(self, robot, q: np.ndarray, goal=None):
        """(values, values - goal, Jacobian) at q; orientation errors e computed directly.

        Every row from one ``robot.frame_jacobians`` call (_FramePlan.errors) where the
        model places all the frames in one pass (``frames_in_one_pass``: the pinocchio
        backend); else (the native models, whose point calls are cheaper one by one)
        ``errors_reference``.  Both give the same values to rounding
        (test/control/test_fast_path.py).
        """
        if getattr(robot, "frames_in_one_pass", False):
            return self._plan.errors(robot, q, goal)
        return self.errors_reference(robot, q, goal)

    def errors_reference(self, robot, q: np.ndarray, goal=None):
        """``errors`` task by task from the model's point / frame calls: the reference.

        Point tasks on the same body and offset share one call of point / point_jacobian;
        joint tasks are read off q directly.
        """
        goal = np.zeros(len(self.tasks)) if goal is None else goal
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
            elif kind != "orientation":
                values[i] = task.value(robot, q)
                jacobian[i] = task.jacobian(robot, q)
        error = values - goal
        for i in self._orientation_starts:
            e, rows = orientation_rows(robot, q, self.tasks[i].frame, goal[i : i + 3])
            error[i : i + 3] = e
            values[i : i + 3] = goal[i : i + 3] + e
            jacobian[i : i + 3] = rows
        return values, error, jacobian


def _index(indices):
    """A list of indices as the slice it is when consecutive (cheaper to index), else an array."""
    if indices and indices == list(range(indices[0], indices[0] + len(indices))):
        return slice(indices[0], indices[0] + len(indices))
    return np.array(indices, dtype=int)


class _FramePlan:
    """The rows of a task list grouped for one ``robot.frame_jacobians`` pass (fast path).

    The frames the point, axis and orientation rows use are placed once per q with their
    stacked Jacobians [J_v; J_w] (origin velocity, base axes); then, per row group:

        point at offset u:  p = o_f + R_f u,        dp/dq = J_v - [R_f u]x J_w
        axis u:             d = R_f u,              dd/dq = -[d]x J_w
        orientation:        e = log(R_goal^T R_f),  de/dq = Jr^-1(e) R_f^T J_w
        joint / limit margin: read off q (vectorised)

    the formulas of PointTask, AxisTask, orientation_rows and the joint tasks, evaluated
    together (TaskSet.errors_reference is the reference it is tested against).
    """

    def __init__(self, tasks):
        frames: dict = {}
        points: dict = {}
        axes: dict = {}
        joints, margins = [], []
        self.orientations = []
        for i, task in enumerate(tasks):
            kind = task.kind
            if kind == "joint":
                joints.append((i, task.index))
                continue
            if kind == "limit_margin":
                margins.append((i, task.index, task.lower, task.upper))
                continue
            name = task.body if kind == "point" else task.frame
            k = frames.setdefault(name, len(frames))
            if kind == "point":
                points.setdefault((k, task.offset), []).append((i, task.axis))
            elif kind == "axis":
                axes.setdefault((k, task.vector), []).append((i, task.axis))
            elif task.axis == 0:  # orientation: the x row starts its frame's three
                self.orientations.append((k, i))
        self.frames = tuple(frames)
        self.size = len(tasks)

        def grouped(groups):
            return [
                (
                    k,
                    None if not any(vector) else np.array(vector, dtype=float),
                    _index([i for i, _ in rows]),
                    _index([a for _, a in rows]),
                )
                for (k, vector), rows in groups.items()
            ]

        self.points = grouped(points)
        self.axes = grouped(axes)
        self.joint_rows = _index([i for i, _ in joints])
        self.joint_columns = _index([j for _, j in joints])
        self.joints = bool(joints)
        self._joint_pairs = tuple(joints)
        self._jacobian_templates: dict = {}  # n -> zeros with the joint rows' ones
        self.margin_rows = np.array([m[0] for m in margins], dtype=int)
        self.margin_columns = np.array([m[1] for m in margins], dtype=int)
        self.margin_lower = np.array([m[2] for m in margins], dtype=float)
        self.margin_upper = np.array([m[3] for m in margins], dtype=float)
        self._goal_rotations: dict = {}  # orientation start -> (goal rpy bytes, R_goal^T)

    def _goal_rotation_transpose(self, i, rpy):
        key = rpy.tobytes()
        cached = self._goal_rotations.get(i)
        if cached is None or cached[0] != key:
            cached = (key, rpy_matrix(rpy).T)
            self._goal_rotations[i] = cached
        return cached[1]

    def errors(self, robot, q, goal):
        """(values, values - goal, Jacobian) at q: TaskSet.errors' result."""
        goal = np.zeros(self.size) if goal is None else np.asarray(goal, dtype=float)
        q = q if type(q) is np.ndarray else np.asarray(q, dtype=float)
        values = np.empty(self.size)
        template = self._jacobian_templates.get(robot.n)
        if template is None:
            template = np.zeros((self.size, robot.n))
            for row, column in self._joint_pairs:
                template[row, column] = 1.0
            self._jacobian_templates[robot.n] = template
        jacobian = template.copy()
        if self.joints:
            values[self.joint_rows] = q[self.joint_columns]
        if self.margin_rows.size:
            x, lower, upper = q[self.margin_columns], self.margin_lower, self.margin_upper
            width = upper - lower
            values[self.margin_rows] = (x - lower) * (upper - x) / width
            jacobian[self.margin_rows, self.margin_columns] = (upper + lower - 2.0 * x) / width
        if not self.frames:
            return values, values - goal, jacobian
        rotations, origins, stacked = robot.frame_jacobians(q, self.frames)
        for k, offset, rows, axes in self.points:
            block = stacked[6 * k : 6 * k + 6]
            if offset is None:
                point, linear = origins[k], block[:3]
            else:
                x, y, z = lever = rotations[k].dot(offset)
                point = lever + origins[k]
                linear = block[:3] + np.array(((0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0))).dot(
                    block[3:]
                )
            values[rows] = point[axes]
            jacobian[rows] = linear[axes]
        for k, vector, rows, axes in self.axes:
            x, y, z = direction = rotations[k].dot(vector)
            angular = stacked[6 * k + 3 : 6 * k + 6]
            values[rows] = direction[axes]
            # d(R u)/dq column j = w_j x d = -[d]x w_j
            minus_skew = np.array(((0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0)))
            jacobian[rows] = minus_skew.dot(angular)[axes]
        error = values - goal
        for k, i in self.orientations:
            rotation = rotations[k]
            rpy = goal[i : i + 3]
            e = log_rotation(self._goal_rotation_transpose(i, rpy).dot(rotation))
            error[i : i + 3] = e
            values[i : i + 3] = rpy + e
            jacobian[i : i + 3] = right_jacobian_inverse(e).dot(
                rotation.T.dot(stacked[6 * k + 3 : 6 * k + 6])
            )
        return values, error, jacobian


def task_unit(robot, task) -> str:
    """The unit of a task's values: m (point), rad (orientation), 1 (axis: a unit vector's
    coordinate), the joint's unit for joint and limit_margin tasks (rad revolute, m prismatic)."""
    if task.kind == "point":
        return "m"
    if task.kind == "orientation":
        return "rad"
    if task.kind == "axis":
        return "1"
    return "m" if robot.joint_types[task.index] == "prismatic" else "rad"
