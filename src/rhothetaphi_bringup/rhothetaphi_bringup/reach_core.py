"""One reach run, measured (issue 16): the study runner's task function, ROS-free.

    row = reach_row(task)       # task: a dict (reach_tasks builds them), row: a flat dict

This is the minimal measurement core of the reach study; the study runner (study.py) calls it
only through ``reach_row(task) -> dict`` and ``REACH_COLUMNS``, so a fuller core can replace it
with a one-line change of the import in study.py.

task (every key a plain value, so it pickles to a Dask worker and into a CSV):
    index    i, the task's place in the study (0-based)
    seed     the study's seed S: the target of task i comes from
             numpy.random.default_rng(SeedSequence([S, i])), independent of every other task,
             of the order tasks run in and of the process they run in
    robot    a name of ROBOTS (study.py): panda, ur5, xarm7, kinova, rhothetaphi
    goal     "pose" (tool frame position and orientation) or "position"
    duration simulated seconds of the closed loop
    params   controller ROS parameter file ("" = the robot's configuration, study.py)

Protocol (the issue's): the target configuration q_target is uniform in the joint ranges (a
joint without limits: [-pi, pi]); the goal Y^f is the task values at q_target, so every target
is reachable; RHOTHETAPHI keeps the paper's secondary goals (alpha2 = pi/4, x3 = 0.634), so only
alpha1 is drawn and y1^f = (l x3 + l') cos a1 cos a2 is in the plane goal's reach.  The arm
starts at rest at the robot's start pose and runs in the offline loop (offline.run_closed_loop:
the simulator's plant, the controller node's law).  Final errors are recomputed from the final
q with Pinocchio (the URDF arms; RHOTHETAPHI has no URDF here: our closed form, itself equal to
Pinocchio to 1e-9 in the model tests): the distance |p(q_final) - p(q_target)| (m) and the
angle |log(R(q_target)^T R(q_final))| (rad) of the tool frame.

Success: position error <= 1 mm, angle <= 1e-3 rad (pose goals), the controller's converged
flag true at the end, the arm at rest (every |qd_i| <= REST_VELOCITY) and no joint within
STOP_MARGIN of a hard stop that q_target is not within STOP_MARGIN of.  A run ends early once
converged has held for CONVERGED_FOR with the arm at rest (run_closed_loop's converged_for;
`simulated` says how long it ran).  time_to_1mm: the first control instant from which the
goal error stays within those tolerances to the end (empty if it does not).  failure: "" on
success, else the first that applies of (verdict(): the one classification, also of
reach.run_reach)
    stop         a joint on a hard stop the target is not on
    singularity  the smallest singular value of the goal Jacobian at q_final < 0.02
    slow         still moving, or within tolerance without the converged flag, or the error
                 still falling (it shrank by more than half over the last second)
    local_minimum  at rest away from the target
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from rhothetaphi_model.description import matrix_rpy
from rhothetaphi_model.rotations import log_rotation

from .offline import run_closed_loop

POSITION_TOLERANCE = 1e-3  # m
ANGLE_TOLERANCE = 1e-3  # rad
STOP_MARGIN = 1e-3  # rad (m for prismatic joints)
SINGULAR_VALUE = 0.02  # smallest singular value of the goal Jacobian (m or rad per rad)
REST_VELOCITY = 1e-3  # rad/s (m/s prismatic): every joint slower is at rest
#: a run ends once converged has held this long with the arm at rest (run_closed_loop's
#: converged_for; W = T + U is non-increasing, so the rest of `duration` changes nothing)
CONVERGED_FOR = 1.0  # s

#: the row's columns, in CSV order (q_target, goal and q_final are space-separated lists)
REACH_COLUMNS = (
    "index",
    "robot",
    "goal",
    "seed",
    "duration",
    "simulated",
    "q_target",
    "y_goal",
    "position_error",
    "orientation_error",
    "time_to_1mm",
    "converged",
    "success",
    "failure",
    "q_final",
)


def target_rng(seed: int, index: int) -> np.random.Generator:
    """Task `index`'s generator: SeedSequence([seed, index]), the same in every process."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))


def sample_configuration(rng, lower, upper) -> np.ndarray:
    """Uniform in [lower, upper] per joint ([-pi, pi] where a bound is infinite)."""
    lower = np.where(np.isfinite(lower), lower, -math.pi)
    upper = np.where(np.isfinite(upper), upper, math.pi)
    return lower + (upper - lower) * rng.random(len(lower))


def goal_at(robot, tasks, q) -> np.ndarray:
    """Y^f that configuration q reaches: task values, orientation rows as roll, pitch, yaw."""
    values, _ = tasks.evaluate(robot, q)
    for i, task in enumerate(tasks.tasks):
        if task.kind == "orientation" and task.axis == 0:
            values[i : i + 3] = matrix_rpy(robot.frame_rotation(q, task.frame))
    return values


def goal_errors(tasks, y, goal) -> tuple[np.ndarray, np.ndarray]:
    """(position distance (m), orientation angle (rad)) per row of y (samples, m) against goal:
    the norm of the point rows' difference and of the orientation rows' e (y = Y^f + e)."""
    difference = np.atleast_2d(y) - goal
    point = [i for i, t in enumerate(tasks.tasks) if t.kind == "point"]
    angle = [i for i, t in enumerate(tasks.tasks) if t.kind == "orientation"]
    position = np.linalg.norm(difference[:, point], axis=1)
    orientation = np.linalg.norm(difference[:, angle], axis=1)
    return position, orientation


@lru_cache(maxsize=4)
def _pinocchio(urdf: str):
    import pinocchio

    model = pinocchio.buildModelFromUrdf(urdf)
    return model, model.createData()


def pinocchio_errors(urdf: str, joint_names, frame: str, q_target, q_final) -> tuple[float, float]:
    """Tool-frame distance (m) and angle (rad) between q_target and q_final, by Pinocchio.

    Our joints are matched to Pinocchio's by name; a joint of Pinocchio's we do not move (a
    mimic finger) is set to its leader's value if we have it, else 0 (it moves no tool frame
    the study names); a continuous joint's angle goes in as Pinocchio's (cos, sin)."""
    import pinocchio

    model, data = _pinocchio(urdf)
    frame_id = model.getFrameId(frame)

    def placement(q):
        by_name = dict(zip(joint_names, q, strict=True))
        configuration = pinocchio.neutral(model)
        for joint_id in range(1, model.njoints):
            name = model.names[joint_id]
            leader = name[:-1] + "1" if name.endswith("2") else name  # panda_finger_joint2
            value = by_name.get(name, by_name.get(leader, 0.0))
            joint = model.joints[joint_id]
            if joint.nq == 2:  # a continuous joint: Pinocchio's (cos, sin)
                configuration[joint.idx_q : joint.idx_q + 2] = math.cos(value), math.sin(value)
            else:
                configuration[joint.idx_q] = value
        pinocchio.framesForwardKinematics(model, data, configuration)
        return data.oMf[frame_id].copy()

    target, final = placement(q_target), placement(q_final)
    distance = float(np.linalg.norm(final.translation - target.translation))
    angle = float(np.linalg.norm(log_rotation(target.rotation.T @ final.rotation)))
    return distance, angle


def _time_within(t, position, orientation, pose: bool):
    inside = position <= POSITION_TOLERANCE
    if pose:
        inside &= orientation <= ANGLE_TOLERANCE
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


def format_floats(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def reach_row(task: dict) -> dict:
    """Run task (see the module docstring) and measure it: one row of REACH_COLUMNS."""
    from .study import robot_setup  # the robots' configurations (study.py)

    setup = robot_setup(task["robot"], task["goal"], task.get("params") or "")
    robot, tasks = setup.robot, setup.parameters.y_tasks
    rng = target_rng(task["seed"], task["index"])
    q_target = sample_configuration(rng, setup.sample_lower, setup.sample_upper)
    goal = goal_at(robot, tasks, q_target)
    parameters = setup.parameters.with_updates(setup.model[1], {"y_goal": goal.tolist()})
    trajectory = run_closed_loop(
        robot, parameters, setup.simulator, float(task["duration"]), CONVERGED_FOR, setup.model
    )
    outcome = verdict(
        robot, parameters, q_target, trajectory, setup.urdf, setup.frame, task["goal"] == "pose"
    )
    return {
        "index": int(task["index"]),
        "robot": task["robot"],
        "goal": task["goal"],
        "seed": int(task["seed"]),
        "duration": float(task["duration"]),
        "simulated": float(trajectory.t[-1]),
        "q_target": format_floats(q_target),
        "y_goal": format_floats(goal),
        "position_error": outcome["position_error"],
        "orientation_error": outcome["orientation_error"],
        "time_to_1mm": outcome["time_to_1mm"],
        "converged": outcome["converged"],
        "success": outcome["success"],
        "failure": outcome["failure"],
        "q_final": format_floats(trajectory.q[-1]),
    }


def verdict(robot, parameters, q_target, trajectory, urdf: str, frame: str, pose: bool) -> dict:
    """The measurement of one run (module docstring): position_error (m), orientation_error
    (rad; nan for a position goal), time_to_1mm (s or None), converged, at_rest, on_stop (the
    joints on a stop the target is not on), sigma_min (of the goal Jacobian at q_final),
    success and failure ("" or stop | singularity | slow | local_minimum).

    parameters: the run's ControllerParameters (y_goal the target's goal); urdf: the file
    Pinocchio recomputes the final errors from ("" = our model's task errors, e.g.
    RHOTHETAPHI); frame: the tool frame."""
    goal = np.asarray(parameters.y_goal, dtype=float)
    tasks = parameters.y_tasks
    q_final, q_target = trajectory.q[-1], np.asarray(q_target, dtype=float)
    position, orientation = goal_errors(tasks, trajectory.y, goal)
    if urdf:
        position_error, orientation_error = pinocchio_errors(
            urdf, robot.joint_names, frame, q_target, q_final
        )
    else:
        position_error, orientation_error = float(position[-1]), float(orientation[-1])
    if not pose:
        orientation_error = float("nan")  # not a goal: not measured
    within = position_error <= POSITION_TOLERANCE and (
        not pose or orientation_error <= ANGLE_TOLERANCE
    )
    lower = np.asarray(robot.lower_limits, dtype=float)
    upper = np.asarray(robot.upper_limits, dtype=float)
    near = lambda q: (q - lower <= STOP_MARGIN) | (upper - q <= STOP_MARGIN)  # noqa: E731
    on_stop = [robot.joint_names[i] for i in np.flatnonzero(near(q_final) & ~near(q_target))]
    _, _, jacobian = tasks.errors(robot, q_final, goal)
    sigma_min = float(np.linalg.svd(jacobian, compute_uv=False).min())
    at_rest = bool(np.abs(trajectory.qd[-1]).max() <= REST_VELOCITY)
    converged = bool(trajectory.converged[-1])
    scale = position / POSITION_TOLERANCE + (orientation / ANGLE_TOLERANCE if pose else 0.0)
    last_second = max(0, len(scale) - 1 - int(round(1.0 / trajectory.control_period)))
    still_falling = bool(scale[-1] < 0.5 * scale[last_second])
    if within and converged and at_rest and not on_stop:
        failure = ""
    elif on_stop:
        failure = "stop"
    elif sigma_min < SINGULAR_VALUE:
        failure = "singularity"
    elif not at_rest or within or still_falling:
        failure = "slow"
    else:
        failure = "local_minimum"
    return {
        "position_error": position_error,
        "orientation_error": orientation_error,
        "time_to_1mm": _time_within(trajectory.t, position, orientation, pose),
        "converged": converged,
        "at_rest": at_rest,
        "on_stop": on_stop,
        "sigma_min": sigma_min,
        "success": failure == "",
        "failure": failure,
    }
