"""Benchmark: microseconds per call of the model's dynamics next to Pinocchio's, same run.

    .venv/bin/python benchmarks/bench_model.py [--block-ms B] [--repeats R] [--quick]

Models: RHOTHETAPHI (closed form and generic TreeRobot from config/robots/rhothetaphi.yaml)
random serial chains of 3, 7, 12 and 30 joints (revolute and prismatic, non-unit l), and the
Franka Panda URDF of example-robot-data (7 arm joints + one finger, the mimic finger locked:
load_robot(..., mimic="fixed")) against pin.buildModelFromUrdf of the same file.
Each function is called on a pool of different states (so no per-q cache helps) and the best
of R repeats of B ms is reported, ours and Pinocchio's repeats alternating.  References:
Pinocchio crba (inertia), rnea (coriolis, gravity), aba (forward_dynamics) on the same model,
same states.
"""

import argparse
import importlib.metadata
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
PANDA = "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"


class UrdfTwin:
    """Pinocchio's own URDF model of the same file, joints matched by name (no continuous
    joints here, so q, v and tau only need the index map; the mimic finger is locked at 0)."""

    scale = 1.0

    def __init__(self, path, robot, locked=()):
        model = pin.buildModelFromUrdf(str(path))
        ids = [model.getJointId(name) for name in locked]
        self.model = pin.buildReducedModel(model, ids, pin.neutral(model))
        self.data = self.model.createData()
        joints = [self.model.joints[self.model.getJointId(name)] for name in robot.joint_names]
        assert self.model.nq == self.model.nv == robot.n and all(j.nq == 1 for j in joints)
        self.index = np.array([joint.idx_v for joint in joints])

    def to_pin(self, x):
        out = np.zeros(self.model.nv)
        out[self.index] = x
        return out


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
    panda_path = importlib.metadata.distribution("example-robot-data").locate_file(PANDA)
    panda = load_robot(panda_path, mimic="fixed")
    cases.append(("Panda (URDF)", panda, UrdfTwin(panda_path, panda, ["panda_finger_joint2"])))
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
