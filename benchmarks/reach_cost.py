"""Cost of goal_posture 'ik' (docs/CONTROL.md, "Reaching any pose"): the controller step of the
shipped Panda file against main's configuration (prioritized, centring) in the same run, and
the goal-configuration solve per goal change on seeded random targets (CPU time).

    .venv/bin/python benchmarks/reach_cost.py [--targets 20] [--seed 1] [--steps 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from rhothetaphi_bringup.reach import _robot, goal_parameters, reach_targets, tool_frame
from rhothetaphi_control.controller import controller_model
from rhothetaphi_control.posture import with_goal_posture
from rhothetaphi_ros.parameter_files import packaged_config_file, read_ros_parameters

from rhothetaphi_control import Controller, ControllerParameters


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    controller = read_ros_parameters(packaged_config_file("panda/controller.yaml"), "controller")
    simulator = read_ros_parameters(packaged_config_file("panda/simulator.yaml"), "simulator")
    # the model the controller evaluates (model_backend auto: Pinocchio where installed)
    backend, robot = controller_model(_robot("", controller["robot_description_file"]))
    print(f"controller model: {backend}")
    start = np.asarray(simulator["initial_positions"], dtype=float)
    targets = reach_targets(robot, args.targets, args.seed, "pose", tool_frame(controller))

    new = ControllerParameters.from_dict(robot, goal_parameters(controller, targets[0]))
    new, _ = with_goal_posture(robot, new, start)
    old = new.with_updates(
        robot,
        {
            "goal_posture": "none",
            "task_mode": "prioritized",
            "z_weights": [1.0] * robot.n,
            "z_goal": ((robot.lower_limits + robot.upper_limits) / 2).tolist(),
        },
    )
    rng = np.random.default_rng(args.seed)
    states = [
        (rng.uniform(robot.lower_limits, robot.upper_limits), rng.normal(size=robot.n))
        for _ in range(50)
    ]
    step = {}
    for _ in range(3):  # interleaved: the same load for both
        for name, parameters in (("main (prioritized, centring)", old), ("goal_posture ik", new)):
            control = Controller(robot, parameters)
            begin = time.process_time()
            for i in range(args.steps):
                q, qd = states[i % len(states)]
                control.compute(q, qd)
            step.setdefault(name, []).append((time.process_time() - begin) / args.steps)
    for name, values in step.items():
        print(f"controller step, {name}: {min(values) * 1e6:.1f} us CPU (best of 3)")
    solves = []
    for target in targets:
        parameters = ControllerParameters.from_dict(robot, goal_parameters(controller, target))
        begin = time.process_time()
        _, solution = with_goal_posture(robot, parameters, start)
        solves.append((time.process_time() - begin, solution.starts, solution.reached))
    times = np.array([s[0] for s in solves])
    print(
        f"goal-configuration solve, {len(solves)} targets: median {np.median(times) * 1e3:.0f} ms,"
        f" p95 {np.percentile(times, 95) * 1e3:.0f} ms, max {times.max() * 1e3:.0f} ms CPU;"
        f" starts {[s[1] for s in solves]}; reached {sum(s[2] for s in solves)}/{len(solves)}"
    )


if __name__ == "__main__":
    main()
