"""The offline closed loop's rate (steps/s, no ROS) with the controller's fast path against its
reference, alternating in the same run (issue 17: what the controller step is worth to a loop).

    python benchmarks/bench_offline_step.py [--robot panda|rhothetaphi] [--duration 5.0]
                                            [--rounds 3] [--model-backend auto]

Each round runs rhothetaphi_bringup.offline.run_closed_loop for --duration s of simulation
time twice: once as shipped (Controller.compute) and once with Controller.compute replaced by
Controller.compute_reference (the paper's step-by-step path); the plant (RK4, the same
backend) is the same in both, so the difference is the controller's.  Rates are steps per
second of the process's CPU time (on a loaded machine the wall time mostly counts the other
processes' turns) and include each run's set-up (parsing the tasks' reaches, the goal
posture's IK: ~0.5 s for the Panda on a loaded 2-core VM), hence the default 5 s.  Printed:
the rate of each run, the median of each path, their ratio, and the load average.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
for package in (
    "rhothetaphi_model",
    "rhothetaphi_ros",
    "rhothetaphi_control",
    "rhothetaphi_sim",
    "rhothetaphi_bringup",
):
    sys.path.insert(0, str(REPO / "src" / package))

from rhothetaphi_bringup.offline import (  # noqa: E402
    load_setup,
    run_closed_loop,
    with_model_backend,
)
from rhothetaphi_ros.parameter_files import packaged_config_file  # noqa: E402

from rhothetaphi_control import Controller  # noqa: E402


def files(robot: str) -> tuple:
    if robot == "panda":
        return packaged_config_file("panda/controller.yaml"), packaged_config_file(
            "panda/simulator.yaml"
        )
    return packaged_config_file("controller.yaml"), packaged_config_file("simulator.yaml")


def rate(robot, parameters, settings, duration: float) -> float:
    """Steps per second of this process's CPU time (time.process_time: on a loaded machine
    the wall time mostly counts the other processes' turns)."""
    start = time.process_time()
    trajectory = run_closed_loop(robot, parameters, settings, duration)
    return (len(trajectory.t) - 1) / (time.process_time() - start)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=("panda", "rhothetaphi"), default="panda")
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--model-backend", default="auto")
    args = parser.parse_args(argv)
    controller_file, simulator_file = files(args.robot)
    robot, parameters, settings, _ = load_setup("", controller_file, simulator_file)
    parameters, settings = with_model_backend(parameters, settings, args.model_backend)
    fast_compute = Controller.compute
    rates = {"fast path (compute)": [], "reference (compute_reference)": []}
    try:
        rate(robot, parameters, settings, min(args.duration, 0.2))  # warm-up
        for _ in range(args.rounds):
            for name in rates:
                Controller.compute = (
                    fast_compute if name.startswith("fast") else Controller.compute_reference
                )
                rates[name].append(rate(robot, parameters, settings, args.duration))
    finally:
        Controller.compute = fast_compute
    print(
        f"# offline closed loop, {args.robot}, model_backend {args.model_backend}, "
        f"{args.duration} s x {args.rounds} rounds, load average {os.getloadavg()[0]:.1f} "
        f"({os.cpu_count()} cores)"
    )
    medians = {}
    for name, values in rates.items():
        medians[name] = float(np.median(values))
        runs = ", ".join(f"{v:.0f}" for v in values)
        print(f"{name:32s} median {medians[name]:8.0f} steps/CPU s  (runs {runs})")
    fast, reference = medians.values()
    print(f"fast / reference, same run: {fast / reference:.2f}x the steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
