"""The controller on plants that are not its model: the Panda pose goal on MuJoCo scenes.

The controller (config/panda/controller.yaml: the pose of panda_hand_tcp, prioritized, joints
centred in the null space) evaluates the Panda of example-robot-data as it always does; the
plant is plant_model 'mujoco' on an MJCF scene written from the same description and then
changed (the mujoco_scene parameter):

- nominal: unchanged (the reference: MuJoCo on the controller's own model);
- payload 0.5 kg / 1 kg: a point mass (1e-4 kg m^2) welded at panda_hand_tcp;
- link masses +10 % / -10 %: every body's mass and inertia scaled;
- friction: Coulomb friction (MuJoCo frictionloss) 1 N m on joints 1-4, 0.5 N m on 5-7;
- table: a table top at z = 0.43 m and a sphere (r = 2 cm) at the TCP; the goal is moved
  down to z = 0.40 m, beneath the table top, so the hand lands on it (contact).

Each case runs the offline closed loop (the lockstep loop without ROS) for --duration s and
reports the final position and orientation error, whether the controller's convergence test
holds at the end, the motion and effort variation over the last second (stable: no chatter,
no saturation limit cycle), saturated samples, and the plant faults (a fault brakes the arm;
the command-timeout brake cannot happen offline, and does not in lockstep).

    python benchmarks/study_plant_mismatch.py [--duration 7] [--only payload,table]
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
from rhothetaphi_bringup.offline import load_setup, run_closed_loop
from rhothetaphi_sim.parameters import SimulatorSettings
from rhothetaphi_sim.plant_model import load_plant_backend

CONFIG = Path(__file__).resolve().parents[1] / "src" / "rhothetaphi_bringup" / "config" / "panda"
PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
TCP_BODY = "panda_link7"  # the body panda_hand_tcp is fixed on (fixed joints merged)
TABLE_TOP = 0.43  # m
TABLE_GOAL_Z = 0.40  # m, beneath the table top


def tcp_offset(description):
    (frame,) = [f for f in description.frames if f.name == "panda_hand_tcp"]
    return np.asarray(frame.origin, dtype=float)


def insert_in_body(text: str, body: str, xml: str) -> str:
    """`xml` as the first child of the body named `body` (after its joint and inertial)."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if f'<body name="{body}"' in line)
    at = next(i for i in range(start + 1, len(lines)) if "<inertial" in lines[i]) + 1
    pad = " " * (len(lines[start]) - len(lines[start].lstrip()) + 2)
    return "\n".join([*lines[:at], pad + xml, *lines[at:]]) + "\n"


def scale_masses(text: str, factor: float) -> str:
    def mass(match):
        return f'mass="{float(match.group(1)) * factor!r}"'

    def inertia(match):
        values = " ".join(repr(float(v) * factor) for v in match.group(1).split())
        return f'fullinertia="{values}"'

    text = re.sub(r'mass="([^"]+)"', mass, text)
    return re.sub(r'fullinertia="([^"]+)"', inertia, text)


def add_friction(text: str) -> str:
    for joint in range(1, 8):
        value = 1.0 if joint <= 4 else 0.5
        text = re.sub(
            rf'(<joint name="panda_joint{joint}"[^>]*)frictionloss="[^"]*"',
            rf'\1frictionloss="{value}"',
            text,
        )
    return text


def cases(mjcf: str, offset) -> dict:
    at = " ".join(repr(float(v)) for v in offset)

    def payload(mass):
        return insert_in_body(
            mjcf,
            TCP_BODY,
            f'<body name="payload" pos="{at}"><inertial pos="0 0 0" mass="{mass}" '
            'diaginertia="1e-4 1e-4 1e-4"/></body>',
        )

    table = insert_in_body(
        mjcf,
        TCP_BODY,
        f'<geom name="tcp_ball" type="sphere" size="0.02" pos="{at}" mass="0" '
        'contype="1" conaffinity="1"/>',
    ).replace(
        "<worldbody>",
        f'<worldbody>\n    <geom name="table" type="box" size="0.4 0.4 0.01" '
        f'pos="0.45 0.3 {TABLE_TOP - 0.01}" contype="1" conaffinity="1"/>',
    )
    return {
        "nominal": (mjcf, None),
        "payload 0.5 kg": (payload(0.5), None),
        "payload 1 kg": (payload(1.0), None),
        "link masses +10 %": (scale_masses(mjcf, 1.1), None),
        "link masses -10 %": (scale_masses(mjcf, 0.9), None),
        "joint friction": (add_friction(mjcf), None),
        "table (goal beneath)": (table, TABLE_GOAL_Z),
    }


def measure(trajectory, goal, period):
    last = trajectory.t >= trajectory.t[-1] - 1.0
    position_error = float(np.linalg.norm(trajectory.y[-1, :3] - goal[:3]))
    orientation_error = float(np.linalg.norm(trajectory.y[-1, 3:6] - goal[3:6]))
    motion = float(np.abs(trajectory.qd[last]).max())
    effort_swing = float(np.ptp(trajectory.effort[last], axis=0).max())
    saturated_last = int(np.count_nonzero(trajectory.saturated[last].any(axis=1)))
    return {
        "position_error_m": position_error,
        "orientation_error_rad": orientation_error,
        "converged": bool(trajectory.converged[-1]),
        "max_qd_last_s": motion,
        "effort_swing_last_s": effort_swing,
        "saturated_samples": int(np.count_nonzero(trajectory.saturated.any(axis=1))),
        "saturated_last_s": saturated_last,
        "stable": motion < 1e-3 and effort_swing < 0.5 and saturated_last == 0,
        "plant_faults": len(trajectory.plant_faults),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=7.0, help="simulated s per case")
    parser.add_argument("--only", default="", help="comma-separated words of case names")
    args = parser.parse_args(argv)
    robot, parameters, base, _ = load_setup(
        "", str(CONFIG / "controller.yaml"), str(CONFIG / "simulator.yaml"), "mujoco"
    )
    mjcf = load_plant_backend(PANDA, "mujoco").model.mjcf
    words = [w.strip() for w in args.only.split(",") if w.strip()]
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name, (text, goal_z) in cases(mjcf, tcp_offset(robot.description)).items():
            if words and not any(w in name for w in words):
                continue
            scene = Path(folder) / f"{len(rows)}.xml"
            scene.write_text(text)
            values = {
                **{k: getattr(base, k) for k in ("dt", "integrator", "publish_rate")},
                "initial_positions": list(base.initial_positions),
                "plant_model": "mujoco",
                "mujoco_scene": str(scene),
            }
            settings_robot = load_plant_backend(PANDA, "mujoco", mujoco_scene=str(scene)).model
            settings = SimulatorSettings.from_dict(settings_robot, values)
            case_parameters = parameters
            goal = np.array(parameters.y_goal, dtype=float)
            if goal_z is not None:
                goal[2] = goal_z
                case_parameters = parameters.with_updates(robot, {"y_goal": goal.tolist()})
            trajectory = run_closed_loop(robot, case_parameters, settings, args.duration)
            rows.append((name, measure(trajectory, goal, trajectory.control_period)))
            print(f"{name}: {rows[-1][1]}", file=sys.stderr, flush=True)
    print(
        f"\nPanda pose goal (config/panda), offline closed loop on MuJoCo, {args.duration} s, "
        f"dt {base.dt} s, {base.integrator}\n"
    )
    print(
        "| plant | position error (m) | orientation error (rad) | converged | max qd last 1 s "
        "(rad/s) | effort swing last 1 s (N m) | saturated samples (last 1 s) | stable | "
        "plant faults (brake) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, m in rows:
        print(
            f"| {name} | {m['position_error_m']:.2e} | {m['orientation_error_rad']:.2e} | "
            f"{'yes' if m['converged'] else 'no'} | {m['max_qd_last_s']:.1e} | "
            f"{m['effort_swing_last_s']:.2e} | {m['saturated_samples']} "
            f"({m['saturated_last_s']}) | {'yes' if m['stable'] else 'NO'} | "
            f"{m['plant_faults']} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
