"""Plant step cost (us per step): our Plant on each plant_model beside pin.aba, same run.

One step is what the simulator does per dt: ``Plant.hold`` of the command and ``advance(1)``
(the effort clamp, the integrator, the hard stops or MuJoCo's constraints).  References
measured in the same run: ``pin.aba`` of Pinocchio's model of the same URDF (one forward
dynamics; an RK4 step needs four), and MuJoCo's bare ``mj_step`` (RK4) without our wrapper.
Every plant integrates RK4 at the dt of the shipped parameter files, gravity compensation
held (the arm stays near its start; it is reset every 2000 steps).  Timings are the best of
many short blocks (bench_model.per_call_us), ours and the references alternating.

    python benchmarks/bench_plant.py [--quick]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import platform
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_model import PANDA, UrdfTwin, panda_arm_urdf, per_call_us  # noqa: E402
from rhothetaphi_sim.parameters import SimulatorSettings  # noqa: E402
from rhothetaphi_sim.plant import Plant  # noqa: E402
from rhothetaphi_sim.plant_model import load_plant_backend  # noqa: E402

from rhothetaphi_model import load_robot  # noqa: E402

RESET_EVERY = 2000
PAPER_START = [-math.pi / 2, 0.0, 0.5]
PANDA_READY = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]


def plant_step(file, plant_model, start, dt):
    robot = load_plant_backend(file, plant_model).model
    settings = SimulatorSettings.from_dict(
        robot,
        {
            "dt": dt,
            "initial_positions": start,
            "publish_rate": 1.0 / dt,
            "plant_model": plant_model,
        },
    )
    plant = Plant(robot, settings)
    effort = np.asarray(robot.gravity(np.asarray(start, dtype=float)), dtype=float)

    def step():
        if plant.steps % RESET_EVERY == 0:
            plant.reset()
        plant.hold(effort)
        plant.advance(1)

    step()
    assert plant.faults == 0
    return step, plant


def bare_mj_step(plant):
    """MuJoCo's own step on the same model and data (no state copy, no clamp)."""
    import mujoco

    stepper = plant._integrate_step.__self__
    model, data = stepper.model, stepper.data

    def step():
        mujoco.mj_step(model, data)

    return step


def aba_call(path, robot, start, locked=()):
    twin = UrdfTwin(path, robot, locked)
    q = twin.to_pin(np.asarray(start, dtype=float))
    v = np.zeros(twin.model.nv)
    tau = twin.to_pin(np.asarray(robot.gravity(np.asarray(start, dtype=float))))

    def call():
        pin.aba(twin.model, twin.data, q, v, tau)

    return call


def bench(label, rows, block_seconds, repeats):
    names = [name for name, _ in rows]
    times = per_call_us([f for _, f in rows], [[()]] * len(rows), block_seconds, repeats)
    reference = times[names.index("pin.aba")]
    print(f"\n### {label}\n")
    print("| step | us per step | / pin.aba |")
    print("| --- | --- | --- |")
    for name, value in zip(names, times, strict=True):
        print(f"| {name} | {value:.1f} | {value / reference:.1f} |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--block-ms", type=float, default=2.0)
    parser.add_argument("--repeats", type=int, default=60)
    parser.add_argument("--quick", action="store_true", help="15 repeats (for make bench)")
    args = parser.parse_args(argv)
    repeats = 15 if args.quick else args.repeats
    block = args.block_ms / 1000.0
    import mujoco

    print(
        f"mujoco {mujoco.__version__}, pinocchio {pin.__version__}, numpy {np.__version__}, "
        f"{platform.machine()}; best of {repeats} blocks of {args.block_ms} ms; RK4"
    )
    share = importlib.metadata.distribution("example-robot-data").locate_file("")
    panda_file = str(share / PANDA)
    arm_urdf = Path(__file__).resolve().parent / ".panda_arm.urdf"
    arm_urdf.write_text(panda_arm_urdf(Path(panda_file).read_text()))
    try:
        arm = load_robot(arm_urdf)
        rows = []
        for name, model in (("our plant (description)", "description"), ("MuJoCo plant", "mujoco")):
            step, plant = plant_step(str(arm_urdf), model, PANDA_READY, 0.002)
            rows.append((name, step))
            if model == "mujoco":
                rows.append(("bare mj_step", bare_mj_step(plant)))
        rows.append(("pin.aba", aba_call(arm_urdf, arm, PANDA_READY)))
        bench("Panda arm (7 joints, fingers fixed), dt 2 ms", rows, block, repeats)
    finally:
        arm_urdf.unlink()

    paper = load_robot(
        Path(__file__).resolve().parents[1] / "src/rhothetaphi_description/urdf/rhothetaphi.urdf"
    )
    rows = []
    for name, model in (
        ("our plant (closed_form)", "closed_form"),
        ("our plant (description)", "description"),
        ("MuJoCo plant", "mujoco"),
    ):
        step, plant = plant_step("", model, PAPER_START, 0.001)
        rows.append((name, step))
        if model == "mujoco":
            rows.append(("bare mj_step", bare_mj_step(plant)))
    urdf = Path(__file__).resolve().parents[1] / "src/rhothetaphi_description/urdf/rhothetaphi.urdf"
    rows.append(("pin.aba", aba_call(urdf, paper, PAPER_START)))
    bench("RHOTHETAPHI (3 joints), dt 1 ms", rows, block, repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
