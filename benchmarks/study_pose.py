"""Pose goals on the Franka Panda (docs/CONTROL.md, "Pose goals"): random reachable poses of
panda_hand_tcp from random starts, prioritized and weighted-sum modes.

    .venv/bin/python benchmarks/study_pose.py [--starts 5] [--duration 15] [--seed 7]
        [--workers N | --scheduler tcp://HOST:PORT | --serial]

Goal: the TCP pose of a random configuration in the middle 35 % of every joint range; start:
another one, at rest.  Weights 200 J/m^2 (position), 20 J/rad^2 (orientation), critical damping
zeta = 1, gravity compensated, RK4 dt = 2 ms, control 500 Hz (the offline closed loop).
Prints one line per run and a Markdown row per case.  The runs are tasks of the study runner
(rhothetaphi_bringup.study_runner: a Dask LocalCluster by default, --scheduler, --serial);
every case draws its goals and starts from default_rng(seed) in the same order as before, so
the numbers do not depend on where the runs ran.
"""

from __future__ import annotations

import argparse
import importlib.metadata

import numpy as np
from study_setup import source_packages

source_packages()

from rhothetaphi_bringup.offline import run_closed_loop  # noqa: E402
from rhothetaphi_bringup.study_runner import (  # noqa: E402
    add_backend_options,
    backend_from_options,
    study_pool,
)
from rhothetaphi_control.tasks import pose_goal, pose_task_definitions  # noqa: E402

from rhothetaphi_control import ControllerParameters  # noqa: E402
from rhothetaphi_model import load_robot  # noqa: E402

PANDA = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
)
TCP = "panda_hand_tcp"
CASES = (
    ("prioritized", "centre", 1.0),
    ("prioritized", "margin", 1.0),
    ("weighted_sum", "centre", 0.1),
)


def secondary_tasks(robot, kind):
    lower, upper = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    if kind == "centre":
        return [f"joint {j}" for j in robot.joint_names], ((lower + upper) / 2).tolist()
    tasks = [f"limit_margin {j}" for j in robot.joint_names[:7]] + ["joint panda_finger_joint1"]
    return tasks, ((upper - lower)[:7] / 4).tolist() + [0.02]


def pose_run(task) -> dict:
    """One run: (mode, kind, weight, goal_q, start, duration) -> errors and convergence."""
    mode, kind, weight, goal_q, start, duration = task
    robot = load_robot(PANDA)
    z_tasks, z_goal = secondary_tasks(robot, kind)
    goal = pose_goal(robot, np.array(goal_q), TCP)
    parameters = ControllerParameters.from_dict(
        robot,
        {
            "y_tasks": pose_task_definitions(TCP),
            "y_goal": goal,
            "y_weights": [200.0] * 3 + [20.0] * 3,
            "z_tasks": z_tasks,
            "z_goal": z_goal,
            "z_weights": [weight] * len(z_tasks),
            "task_mode": mode,
        },
    )
    sim = {"dt": 0.002, "integrator": "rk4", "initial_positions": list(start)}
    trajectory = run_closed_loop(robot, parameters, sim, duration)
    error = trajectory.y[-1] - np.array(goal)
    unconverged = np.flatnonzero(~trajectory.converged)
    converged_at = None
    if trajectory.converged[-1]:
        converged_at = float(trajectory.t[unconverged[-1] + 1] if unconverged.size else 0)
    return {
        "position": float(np.linalg.norm(error[:3])),
        "angle": float(np.linalg.norm(error[3:])),
        "converged_at": converged_at,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--starts", type=int, default=5)
    parser.add_argument("--duration", type=float, default=15.0)
    parser.add_argument("--seed", type=int, default=7)
    add_backend_options(parser)
    args = parser.parse_args()
    robot = load_robot(PANDA)
    lower, upper = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    middle = (lower + upper) / 2
    tasks = []
    for mode, kind, weight in CASES:
        rng = np.random.default_rng(args.seed)
        for _ in range(args.starts):
            goal_q = middle + 0.35 * (upper - lower) * (rng.random(robot.n) - 0.5)
            start = middle + 0.35 * (upper - lower) * (rng.random(robot.n) - 0.5)
            tasks.append((mode, kind, weight, goal_q.tolist(), start.tolist(), args.duration))
    backend = backend_from_options(args)
    with study_pool(backend) as pool:
        results = pool.map(pose_run, tasks)
    for case, (mode, kind, weight) in enumerate(CASES):
        runs = results[case * args.starts : (case + 1) * args.starts]
        converged = [r["converged_at"] for r in runs if r["converged_at"] is not None]
        for run, r in enumerate(runs):
            print(
                f"{mode} {kind} run {run}: position {r['position']:.2e} m, "
                f"angle {r['angle']:.2e} rad, converged at {r['converged_at']}"
            )
        reached = sum(r["position"] < 1e-3 and r["angle"] < 1e-3 for r in runs)
        worst = np.max([(r["position"], r["angle"]) for r in runs], axis=0)
        times = ", ".join(f"{t:.1f}" for t in sorted(converged))
        print(
            f"| {mode}, {kind} ({weight:g}) | {reached} of {args.starts} | <= {worst[0]:.1e} m / "
            f"{worst[1]:.1e} rad | {len(converged)} of {args.starts}: {times} s |"
        )


if __name__ == "__main__":
    main()
