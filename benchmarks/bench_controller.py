"""Controller compute time per step (median and p99 microseconds) on RHOTHETAPHI, per mode.

    .venv/bin/python benchmarks/bench_controller.py [--calls 3000] [--quick]

Printed side by side, in the same run and on the same random states, with two references:
the model's forward_dynamics call and a plain joint-space PD with gravity compensation
(tau = -Kp (q - q*) - Kd qd + g(q)), the cheapest controller one could write with the model.
Target: critical median below 100 us.  Run on both RHOTHETAPHI models (closed form and the
generic TreeRobot loaded from config/robots/rhothetaphi.yaml) when available, and on the
Franka Panda URDF of example-robot-data (issue 12: critical damping, gravity compensation,
an end-point goal on panda_hand_tcp; mimic finger locked, n = 8, and coupled, n = 8 of 9
tree joints) beside our forward_dynamics and Pinocchio's aba of the same file, the cases'
calls interleaved in chunks of 50 states so that the machine's load falls on all alike;
each Panda controller on the native model and on the model_backend 'pinocchio' ([pin]), with
the shipped parameters (config/panda/controller.yaml: pose, joint posture, weighted sum) and
the issue's case (the same, prioritized), the [pin] ones also by compute_reference (the
paper's step-by-step path the fast one is tested against).  The last lines say whether issue
17's target (controller step <= 8x pin.aba in the same run, Panda as shipped) is met.
"""

from __future__ import annotations

import argparse
import gc
import importlib.metadata
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
for package in ("rhothetaphi_model", "rhothetaphi_ros", "rhothetaphi_control"):
    sys.path.insert(0, str(REPO / "src" / package))

from rhothetaphi_model.backends import build_model  # noqa: E402
from rhothetaphi_ros.parameter_files import (  # noqa: E402
    packaged_config_file,
    read_ros_parameters,
)

from rhothetaphi_control import Controller, ControllerParameters  # noqa: E402
from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot  # noqa: E402

#: the paper's experiment (the built-in defaults hold no task)
PAPER = read_ros_parameters(packaged_config_file("controller.yaml"), "controller")

CASES = (
    ("diagonal (weighted sum)", {"damping.mode": "diagonal"}),
    ("critical (weighted sum)", {"damping.mode": "critical"}),
    ("critical (prioritized)", {"damping.mode": "critical", "task_mode": "prioritized"}),
)


def time_calls(function, states, repeats: int = 1) -> np.ndarray:
    """Microseconds of each call of function(q, qd) over the states."""
    timer = time.perf_counter_ns
    samples = np.empty(len(states) * repeats)
    i = 0
    for _ in range(repeats):
        for q, qd in states:
            start = timer()
            function(q, qd)
            samples[i] = (timer() - start) * 1e-3
            i += 1
    return samples


PANDA = "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
PANDA_TASKS = {
    "y_tasks": [f"point panda_hand_tcp {axis}" for axis in "xyz"],
    "y_goal": [0.45, 0.2, 0.5],
    "y_weights": [100.0, 100.0, 100.0],
    "z_tasks": [],
    "z_goal": [],
    "z_weights": [],
    "damping.mode": "critical",
    "gravity_compensation": True,
}


def time_interleaved(functions, states, chunk: int = 50) -> list[np.ndarray]:
    """Microseconds of each call of each function(q, qd), the functions taking turns on
    chunks of the states (so a change of the machine's load falls on all of them)."""
    timer = time.perf_counter_ns
    samples = [[] for _ in functions]
    for start in range(0, len(states), chunk):
        for function, out in zip(functions, samples, strict=True):
            for q, qd in states[start : start + chunk]:
                begin = timer()
                function(q, qd)
                out.append((timer() - begin) * 1e-3)
    return [np.array(out) for out in samples]


#: issue 17's target for the Panda controller step, as a multiple of pin.aba in the same run
TARGET_ABA_RATIO = 8.0


def bench_panda(calls: int) -> list[tuple[str, float, float]]:
    """Controller.compute on the Panda (mimic finger locked, and coupled) with references.

    Each Panda controller runs its fast path (compute) and its reference
    (compute_reference, the paper's formulation step by step) on the same states, for the
    shipped parameters (config/panda/controller.yaml: weighted sum, pose goal, joint posture,
    critical damping) and the issue's case (the same with task_mode prioritized)."""
    import pinocchio as pin
    from scipy.linalg.lapack import dsygv

    path = importlib.metadata.distribution("example-robot-data").locate_file(PANDA)
    model = pin.buildModelFromUrdf(str(path))
    finger = model.getJointId("panda_finger_joint2")
    model = pin.buildReducedModel(model, [finger], pin.neutral(model))
    data = model.createData()
    rng = np.random.default_rng(7)
    functions = []
    shipped = {
        **read_ros_parameters(packaged_config_file("panda/controller.yaml"), "controller"),
        "robot_description_file": "",
    }
    cases = (
        ("critical (weighted sum, end point)", None),
        ("shipped (weighted sum, pose + posture)", shipped),
        ("critical (prioritized + centring)", {**shipped, "task_mode": "prioritized"}),
    )
    for label, mimic in (("Panda, mimic fixed", "fixed"), ("Panda, mimic coupled", "couple")):
        robot = load_robot(path, mimic=mimic)
        if not functions:
            index = [model.joints[model.getJointId(name)].idx_v for name in robot.joint_names]
            assert index == list(range(robot.n)), index  # same joint order: no mapping
            lower = np.maximum(robot.lower_limits, -np.pi)
            upper = np.minimum(robot.upper_limits, np.pi)
            states = [(rng.uniform(lower, upper), rng.normal(size=robot.n)) for _ in range(calls)]
            zero = np.zeros(robot.n)
            functions.append(
                ("ref: Pinocchio aba", lambda q, qd, z=zero: pin.aba(model, data, q, qd, z))
            )
            functions.append(
                (
                    "ref: model forward_dynamics",
                    lambda q, qd, r=robot, z=zero: r.forward_dynamics(q, qd, z),
                )
            )
        if mimic == "couple":  # the eigenproblem of critical damping alone, on the same states
            backed = build_model(robot, "pinocchio")[1]
            controller = Controller(backed, ControllerParameters.from_dict(backed, shipped))
            pairs = {}
            for q, _ in states:
                terms = controller._potential.evaluate(backed, q)
                pairs[id(q)] = (backed.inertia(q), terms.gauss_newton_hessian())
            functions.append(
                (
                    "ref: dsygv(K, A) alone (critical damping's eigenproblem, shipped)",
                    lambda q, qd, p=pairs: dsygv(p[id(q)][1], p[id(q)][0]),
                )
            )
        for backend in ("native", "pinocchio"):
            backed = build_model(robot, backend)[1]
            tag = "" if backend == "native" else " [pin]"
            for case, parameters in cases:
                parameters = parameters or {**PANDA_TASKS, "damping.gains": [1.0] * robot.n}
                controller = Controller(backed, ControllerParameters.from_dict(backed, parameters))
                functions.append((f"{label}{tag}: {case}", controller.compute))
                if backend == "pinocchio":
                    functions.append(
                        (f"{label}{tag}: {case}, reference", controller.compute_reference)
                    )
    calls_only = [function for _, function in functions]
    time_interleaved(calls_only, states[:200])  # warm-up
    gc.collect()
    gc.disable()
    samples = time_interleaved(calls_only, states)
    gc.enable()
    return [
        (f"Panda URDF: {name}", float(np.median(times)), float(np.percentile(times, 99)))
        for (name, _), times in zip(functions, samples, strict=True)
    ]


def panda_target_lines(rows) -> list[str]:
    """Issue 17's controller-step target on the rows of bench_panda: each [pin] case of the
    Panda as shipped (finger coupled), fast path and reference, as a multiple of pin.aba."""
    medians = {name: median for name, median, _ in rows}
    aba = medians["Panda URDF: ref: Pinocchio aba"]
    lines = []
    for name, median in medians.items():
        if "mimic coupled [pin]" not in name or name.endswith(", reference"):
            continue
        ratio = median / aba
        gap = median - TARGET_ABA_RATIO * aba
        verdict = (
            "met"
            if ratio <= TARGET_ABA_RATIO
            else f"missed by {ratio / TARGET_ABA_RATIO:.1f}x ({gap:.0f} us)"
        )
        case = name.removeprefix("Panda URDF: ")
        lines.append(
            f"target controller step <= {TARGET_ABA_RATIO:g}x aba: {case}: {median:.1f} us = "
            f"{ratio:.1f}x aba ({aba:.1f} us): {verdict}"
        )
    eigen = [m for name, m in medians.items() if "dsygv" in name]
    if eigen:
        lines.append(
            f"floor of critical damping: its eigenproblem alone (dsygv, 8 x 8) {eigen[0]:.1f} us "
            f"= {eigen[0] / aba:.1f}x aba"
        )
    for name, median in medians.items():
        reference = medians.get(f"{name}, reference")
        if "[pin]" in name and reference is not None:
            lines.append(
                f"fast path / reference, same run: {name.removeprefix('Panda URDF: ')}: "
                f"{median:.1f} / {reference:.1f} us = {median / reference:.2f}"
            )
    return lines


def bench_robot(label: str, robot, calls: int) -> list[tuple[str, float, float]]:
    rng = np.random.default_rng(7)
    states = [
        (rng.uniform(robot.lower_limits, robot.upper_limits), rng.normal(size=robot.n))
        for _ in range(calls)
    ]
    rows = []
    zero = np.zeros(robot.n)
    goal = np.array([-0.7, 0.785, 0.634])
    kp, kd = np.array([20.0, 20.0, 100.0]), np.array([4.0, 4.0, 8.0])

    def plain_pd(q, qd):
        return -kp * (q - goal) - kd * qd + robot.gravity(q)

    references = (
        ("ref: model forward_dynamics", lambda q, qd: robot.forward_dynamics(q, qd, zero)),
        ("ref: plain joint PD + gravity", plain_pd),
    )
    base = ControllerParameters.from_dict(robot, PAPER)
    functions = list(references)
    for name, change in CASES:
        controller = Controller(robot, base.with_updates(robot, change))
        functions.append((name, controller.compute))
    for name, function in functions:
        time_calls(function, states[:200])  # warm-up
        gc.collect()
        gc.disable()
        samples = time_calls(function, states)
        gc.enable()
        rows.append(
            (f"{label}: {name}", float(np.median(samples)), float(np.percentile(samples, 99)))
        )
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=3000)
    parser.add_argument("--quick", action="store_true", help="500 calls per case")
    args = parser.parse_args(argv)
    if args.quick:
        args.calls = 500
    robots = [("closed form", RhothetaphiClosedForm())]
    try:
        robots.append(("TreeRobot yaml", load_robot(default_robot_file())))
    except (NotImplementedError, OSError, ValueError) as error:
        print(f"(generic model skipped: {error})")
    print(
        f"# controller compute per step, {args.calls} random states, "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )
    print(f"{'case':62s} {'median us':>10s} {'p99 us':>10s}")
    for label, robot in robots:
        for name, median, p99 in bench_robot(label, robot, args.calls):
            print(f"{name:62s} {median:10.1f} {p99:10.1f}")
    rows = bench_panda(args.calls)
    for name, median, p99 in rows:
        print(f"{name:62s} {median:10.1f} {p99:10.1f}")
    print(f"# load average {os.getloadavg()[0]:.1f} ({os.cpu_count()} cores) at the end")
    for line in panda_target_lines(rows):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
