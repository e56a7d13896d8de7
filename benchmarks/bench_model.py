"""Benchmark: microseconds per call of the model's dynamics next to Pinocchio's, same run.

    .venv/bin/python benchmarks/bench_model.py [--block-ms B] [--repeats R] [--quick]

Models: RHOTHETAPHI (closed form and generic TreeRobot from config/robots/rhothetaphi.yaml)
and random serial chains of 3, 7, 12 and 30 joints (revolute and prismatic, non-unit l).
Each function is called on a pool of different states (so no per-q cache helps) and the best
of R repeats of B ms is reported, ours and Pinocchio's repeats alternating.  References:
Pinocchio crba (inertia), rnea (coriolis, gravity), aba (forward_dynamics) on the same model,
same states.
"""

import argparse
import platform
import sys
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO / "src" / "rhothetaphi_model"), str(REPO / "test" / "model")]

from model_trees import PinocchioTwin, random_tree  # noqa: E402

from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot  # noqa: E402

POOL = 64


def per_call_us(functions, state_lists, block_seconds, repeats):
    """Best time per call of each function, over ``repeats`` blocks of ~``block_seconds`` each.

    Every function gets blocks of the same duration (the number of calls per block is
    calibrated), ours and Pinocchio's alternate, and the minimum over many short blocks is
    kept: on a shared machine a block shorter than a scheduler time slice is often not
    preempted, whoever's it is, so neither side is favoured.
    """
    timers = []
    for function, states in zip(functions, state_lists, strict=True):

        def run(calls, function=function, states=states):
            count = len(states)
            for k in range(calls):
                function(*states[k % count])

        warm_up = min(timeit.repeat(lambda run=run: run(20), number=1, repeat=5)) / 20
        calls = max(1, round(block_seconds / warm_up))
        timers.append((timeit.Timer(lambda run=run, calls=calls: run(calls)), calls))
    best = [float("inf")] * len(timers)
    for _ in range(repeats):
        for index, (timer, calls) in enumerate(timers):
            best[index] = min(best[index], timer.timeit(number=1) / calls)
    return [seconds * 1e6 for seconds in best]


def bench(label, robot, twin, block_seconds, repeats, rng):
    n = robot.n
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    ours = [
        (rng.uniform(lower, upper), rng.normal(size=n), rng.normal(size=n)) for _ in range(POOL)
    ]
    theirs = [(twin.to_pin(q), twin.to_pin(qd), tau / twin.scale) for q, qd, tau in ours]
    model, data = twin.model, twin.data
    zero = np.zeros(n)
    rows = [
        (
            "inertia",
            lambda q, qd, t: robot.inertia(q),
            lambda q, v, t: pin.crba(model, data, q),
            "crba",
        ),
        (
            "coriolis",
            lambda q, qd, t: robot.coriolis(q, qd),
            lambda q, v, t: pin.rnea(model, data, q, v, zero),
            "rnea",
        ),
        (
            "gravity",
            lambda q, qd, t: robot.gravity(q),
            lambda q, v, t: pin.rnea(model, data, q, zero, zero),
            "rnea",
        ),
        (
            "forward_dynamics",
            lambda q, qd, t: robot.forward_dynamics(q, qd, t),
            lambda q, v, t: pin.aba(model, data, q, v, t),
            "aba",
        ),
    ]
    results = []
    for name, our_call, their_call, reference in rows:
        mine, pins = per_call_us((our_call, their_call), (ours, theirs), block_seconds, repeats)
        results.append((label, n, name, mine, reference, pins, mine / pins))
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--block-ms", type=float, default=0.5, help="duration of one repeat")
    parser.add_argument("--repeats", type=int, default=200, help="repeats (best is reported)")
    parser.add_argument("--quick", action="store_true", help="30 repeats (for make bench)")
    arguments = parser.parse_args(argv)
    if arguments.quick:
        arguments.repeats = min(arguments.repeats, 30)
    rng = np.random.default_rng(0)
    generic = load_robot(default_robot_file())
    twin = PinocchioTwin(generic)
    cases = [
        ("RHOTHETAPHI closed form", RhothetaphiClosedForm(), twin),
        ("RHOTHETAPHI generic", generic, twin),
    ]
    for n in (3, 7, 12, 30):
        chain = random_tree(n, 100 + n, serial=True, prismatic_share=0.3)
        cases.append((f"serial chain {n}", chain, PinocchioTwin(chain)))
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, pinocchio "
        f"{pin.__version__}, {platform.machine()}"
    )
    print(
        f"{'model':<24} {'n':>3} {'function':<17} {'ours us':>9} {'ref':<5} "
        f"{'pin us':>7} {'ratio':>6}"
    )
    block_seconds = arguments.block_ms * 1e-3
    for label, robot, reference in cases:
        for row in bench(label, robot, reference, block_seconds, arguments.repeats, rng):
            print(
                f"{row[0]:<24} {row[1]:>3} {row[2]:<17} {row[3]:>9.2f} {row[4]:<5} "
                f"{row[5]:>7.2f} {row[6]:>6.1f}"
            )


if __name__ == "__main__":
    main()
