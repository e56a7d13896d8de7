"""Reach runs from a controller and a simulator parameter file (issue 16's tests).

ROS-free:

    targets = reach_targets(robot, n, seed, goal)          # goal: "pose" | "position"
    row = run_reach(controller_params, sim_params, target, duration=10.0)

Targets are the pose (or position) of the controller file's tool frame at configurations drawn
uniformly in the joint ranges (numpy Generator seeded with `seed`), so every target is
reachable.  A run starts from the simulator file's initial state (the Panda's "ready" pose) and
lasts `duration` simulated seconds in the offline closed loop (rhothetaphi_bringup.offline: the
lockstep run of the two nodes).  It is measured by reach_core.verdict, the reach study's one
classification (success: within 1 mm and 1e-3 rad by Pinocchio, converged, at rest, off the
stops; else the failure stop | singularity | slow | local_minimum).  The study itself
(`study reach`, reach_core.reach_row) draws its targets per task index and configures each arm
itself; this module runs what two parameter files say, as a user's files would.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from rhothetaphi_control.parameters import ControllerParameters
from rhothetaphi_control.tasks import pose_goal
from rhothetaphi_ros.robot_description import load_robot_description, resolve_robot_file

from .offline import run_closed_loop, simulator_settings
from .reach_core import verdict


def tool_frame(controller_params) -> str:
    """The frame of the first point task of y_tasks (the tool whose pose is the goal)."""
    for entry in controller_params["y_tasks"]:
        words = entry.split()
        if words[0] == "point":
            return words[1]
    raise ValueError("y_tasks: no 'point <frame> <axis>' task, no tool frame to reach with")


def reach_targets(robot, n: int, seed: int, goal: str = "pose", frame: str = "") -> list[dict]:
    """n targets: {"q": configuration drawn uniformly in the joint ranges, "goal": goal,
    "y_goal": the frame's position (m) [and roll, pitch, yaw (rad)] there}.

    robot: the model (load_robot); frame: the tool frame (default: the last frame of the
    robot's frame_names that contains 'tcp', else its last body)."""
    if goal not in ("pose", "position"):
        raise ValueError(f"goal must be 'pose' or 'position', got {goal!r}")
    if not frame:
        tcp = [f for f in robot.frame_names if "tcp" in f]
        frame = tcp[-1] if tcp else robot.body_names[-1]
    lower, upper = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    lower = np.where(np.isfinite(lower), lower, -math.pi)
    upper = np.where(np.isfinite(upper), upper, math.pi)
    rng = np.random.default_rng(seed)
    targets = []
    for _ in range(n):
        q = rng.uniform(lower, upper)
        y_goal = pose_goal(robot, q, frame)
        targets.append(
            {"q": q.tolist(), "goal": goal, "y_goal": y_goal if goal == "pose" else y_goal[:3]}
        )
    return targets


@functools.lru_cache(maxsize=8)
def _robot(text: str, file: str):
    return load_robot_description(text, file)


def goal_parameters(controller_params: dict, target: dict) -> dict:
    """The controller parameters with the target's goal: y_goal set, and for a position goal
    only the point rows of y_tasks (and their weights) kept."""
    params = dict(controller_params)
    tasks = list(params["y_tasks"])
    weights = list(params["y_weights"])
    if target["goal"] == "position":
        keep = [i for i, t in enumerate(tasks) if t.split()[0] == "point"]
        params["y_tasks"] = [tasks[i] for i in keep]
        params["y_weights"] = [weights[i] for i in keep]
    params["y_goal"] = list(target["y_goal"])
    return params


def run_reach(controller_params: dict, sim_params: dict, target: dict, duration: float = 10.0):
    """One target in the offline loop -> a row dict: the target, reach_core.verdict's
    measurement (position_error, orientation_error, time_to_1mm, converged, at_rest, on_stop,
    sigma_min, success, failure), convergence_time and the fraction of saturated samples."""
    params = goal_parameters(controller_params, target)
    text = params.get("robot_description", "") or ""
    file = params.get("robot_description_file", "") or ""
    robot = _robot(text, file)
    parameters = ControllerParameters.from_dict(robot, params)
    settings, _ = simulator_settings(robot, sim_params)
    trajectory = run_closed_loop(robot, parameters, settings, duration)
    urdf = str(resolve_robot_file(file)) if file and not text else ""
    outcome = verdict(
        robot,
        parameters,
        target["q"],
        trajectory,
        urdf,
        tool_frame(params),
        target["goal"] == "pose",
    )
    return {
        "goal": target["goal"],
        "target_q": list(target["q"]),
        "y_goal": list(map(float, target["y_goal"])),
        "final_q": trajectory.q[-1].tolist(),
        **outcome,
        "convergence_time": _convergence_time(trajectory),
        "max_speed": float(np.abs(trajectory.qd[-1]).max()),
        "saturated_fraction": float(np.mean(np.any(trajectory.saturated, axis=1))),
    }


def _convergence_time(trajectory) -> float | None:
    if not trajectory.converged[-1]:
        return None
    not_converged = np.flatnonzero(~trajectory.converged)
    return float(trajectory.t[0 if not_converged.size == 0 else not_converged[-1] + 1])
