"""Offline closed loop (no ROS): the simulator's Plant driven by the Controller.

    python -m rhothetaphi_bringup.offline \\
        --robot src/rhothetaphi_model/config/robots/rhothetaphi.yaml \\
        --params src/rhothetaphi_bringup/config/controller.yaml \\
        --sim-params src/rhothetaphi_bringup/config/simulator.yaml \\
        --duration 20 --out run.csv

The lockstep run of the two nodes (publish_rate == control_rate, as the shipped parameter
files have it) without ROS, built from the same pieces, so the two agree bit for bit by
construction: the plant is the simulator's (rhothetaphi_sim.plant.Plant over the model its
plant_model selects, rhothetaphi_sim.plant_model, with SimulatorSettings: integrate_step at
dt, effort clamp, hard stops, zero-order hold, brake on a refused step); the controller is the
node's (Controller over controller_model(description): the closed form for the paper's
RHOTHETAPHI, sampled by the node's SampleHold); both engines are chosen where the nodes
choose them (model_backend: rhothetaphi_model.backends.build_model; ``--model-backend``
sets both).  Every k = 1 / (control_rate dt) plant steps
(k must be a whole number), from t = 0 and the initial state, the controller computes an
effort that the plant holds for those k steps.  Time is step_count * dt (no accumulated sums).

It lives in bringup because it needs both node packages' ROS-free cores (rhothetaphi_control
and rhothetaphi_sim do not import each other).

The CSV has one row per control sample (t = 0, h, 2h, ..., duration; the last row is the final
state, whose effort is computed but not applied): t, q_<joint>, qd_<joint>, effort_<joint>,
y_<i>, z_<k> (1-based, as the paper's y1, z1, z2), V, T.  The last line printed is a JSON
summary (metrics.py).  Bad parameters fail before the run with an error naming the parameter.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rhothetaphi_control.control_loop import SampleHold
from rhothetaphi_control.controller import Controller, controller_model
from rhothetaphi_control.parameters import (
    ControllerParameters,
    ParameterError,
    unknown_parameters,
)
from rhothetaphi_control.posture import with_goal_posture
from rhothetaphi_control.tasks import stacked_task_groups
from rhothetaphi_model.backends import MODEL_BACKENDS
from rhothetaphi_model.metrics import transient_metrics
from rhothetaphi_ros.parameter_files import (
    ParameterFileError,
    packaged_config_file,
    read_ros_parameters,
)
from rhothetaphi_ros.robot_description import load_robot_description, resolve_robot_file
from rhothetaphi_sim.parameters import (
    SimulatorParameterError,
    SimulatorSettings,
    steps_per_period,
)
from rhothetaphi_sim.plant import Plant
from rhothetaphi_sim.plant_model import plant_backend


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Closed-loop samples at the control instants (row k at t = k h)."""

    t: np.ndarray  # (N+1,)
    q: np.ndarray  # (N+1, n)
    qd: np.ndarray  # (N+1, n)
    effort: np.ndarray  # (N+1, n) clamped effort computed at row k, held over [t_k, t_k+1)
    y: np.ndarray  # (N+1, m)
    z: np.ndarray  # (N+1, p)
    potential: np.ndarray  # V (N+1,)
    kinetic_energy: np.ndarray  # T (N+1,)
    converged: np.ndarray  # (N+1,) bool
    saturated: np.ndarray  # (N+1, n) bool
    control_period: float
    steps_per_control: int
    plant_faults: tuple[str, ...] = ()  # the plant's reason for every refused step (braked)
    # (controller, plant) model backends: closed_form | pinocchio | native | mujoco (plant)
    models: tuple[str, str] = ("native", "native")
    posture: object = None  # the GoalConfiguration of goal_posture 'ik' (posture.py), or None


def steps_per_control(control_rate: float, dt: float) -> int:
    """k = 1 / (control_rate dt) as a whole number of plant steps, else a ParameterError
    naming control_rate (the simulator's own check of publish_rate, steps_per_period)."""
    return steps_per_period(control_rate, dt, "control_rate")


def simulator_settings(robot, sim_params) -> tuple[SimulatorSettings, object]:
    """(SimulatorSettings, plant model) as the simulator node builds them: the model its
    plant_model and model_backend select for `robot` (the description), the settings
    validated against it.

    sim_params: SimulatorSettings or a flat dict of simulator ROS parameters (missing names
    take the node's defaults)."""
    settings, _, plant = _simulator_plant(robot, sim_params)
    return settings, plant


def _simulator_plant(robot, sim_params) -> tuple[SimulatorSettings, str, object]:
    """(SimulatorSettings, plant backend name, plant model): ``simulator_settings``."""
    if isinstance(sim_params, SimulatorSettings):
        name, plant = plant_backend(
            robot,
            sim_params.plant_model,
            sim_params.model_backend,
            mujoco_scene=sim_params.mujoco_scene,
        )
        return sim_params, name, plant
    values = dict(sim_params)
    name, plant = plant_backend(
        robot,
        values.get("plant_model", "description"),
        values.get("model_backend", "auto"),
        mujoco_scene=values.get("mujoco_scene", ""),
    )
    return SimulatorSettings.from_dict(plant, sim_params), name, plant


def with_model_backend(parameters, settings, backend: str):
    """(ControllerParameters, SimulatorSettings) with both models evaluated by `backend`
    (``--model-backend``): model_backend of both; 'pinocchio' or 'native' also make the plant
    integrate the description (plant_model 'description')."""
    from dataclasses import replace

    plant_model = settings.plant_model if backend in ("auto", "closed_form") else "description"
    return (
        replace(parameters, model_backend=backend),
        replace(settings, model_backend=backend, plant_model=plant_model),
    )


def run_closed_loop(
    robot,
    controller_params,
    sim_params,
    duration: float,
    converged_for: float = 0.0,
    model=None,
) -> Trajectory:
    """Run plant and controller for `duration` seconds (whole control periods, rounded down).

    converged_for > 0: end early, at the first control instant from which the converged flag
    has held for `converged_for` seconds (whole control periods, rounded up) with the arm at
    rest (every |qd_k| <= convergence_tolerance).  The samples are then those up to that
    instant; the ones a full run would add follow from W = T + U non-increasing between goal
    changes (tested): the arm stays there.  0 (the default): always the whole duration.

    robot: the robot description's model (load_robot, or a closed form); the controller
    evaluates controller_model(robot), the plant the model plant_model selects for it, as the
    two nodes do (model: that (backend name, model) pair built once by the caller, for many
    runs: then controller_params parsed for that model are used as they are).
    controller_params: ControllerParameters or a flat dict of controller ROS parameters.
    sim_params: SimulatorSettings or a flat dict of simulator ROS parameters.
    """
    backend = (
        controller_params.model_backend
        if isinstance(controller_params, ControllerParameters)
        else dict(controller_params).get("model_backend", "auto")
    )
    model_name, model = model if model is not None else controller_model(robot, backend)
    if not isinstance(controller_params, ControllerParameters):
        controller_params = ControllerParameters.from_dict(model, controller_params)
    elif not controller_params.parsed_for(model):  # validated for the description
        controller_params = ControllerParameters.from_dict(model, controller_params.as_dict())
    settings, plant_name, plant_robot = _simulator_plant(robot, sim_params)
    if (
        isinstance(duration, bool)
        or not isinstance(duration, int | float)
        or not (math.isfinite(duration) and duration >= 0)
    ):
        raise ValueError(f"duration must be a finite number >= 0, got {duration!r}")
    dt = settings.dt
    k = steps_per_control(controller_params.control_rate, dt)
    period = k * dt
    samples = int(math.floor(duration / period + 1e-9))
    if not (math.isfinite(converged_for) and converged_for >= 0):
        raise ValueError(f"converged_for must be a finite number >= 0, got {converged_for!r}")
    hold = int(math.ceil(converged_for / period - 1e-9)) if converged_for > 0 else 0
    held = 0
    plant = Plant(plant_robot, settings)
    # goal_posture 'ik': Z^f = the goal configuration nearest the initial q (posture.py), as
    # the node computes it at its first state
    controller_params, posture = with_goal_posture(model, controller_params, plant.q)
    controller = Controller(model, controller_params)
    sample_hold = SampleHold(controller_params.control_rate)
    faults: list[str] = []
    plant.on_fault = faults.append

    n, m, p = robot.n, len(controller_params.y_tasks), len(controller_params.z_tasks)
    q_log, qd_log, effort_log = (np.empty((samples + 1, n)) for _ in range(3))
    y_log, z_log = np.empty((samples + 1, m)), np.empty((samples + 1, p))
    potential_log, kinetic_log = np.empty(samples + 1), np.empty(samples + 1)
    converged_log = np.empty(samples + 1, dtype=bool)
    saturated_log = np.empty((samples + 1, n), dtype=bool)

    for sample in range(samples + 1):
        q, qd = plant.q, plant.qd  # the state the simulator would publish
        if sample_hold.due(plant.time_ns):  # every state: one state per control period
            out = controller.compute(q, qd)
        q_log[sample], qd_log[sample], effort_log[sample] = q, qd, out.effort
        y_log[sample], z_log[sample] = out.y, out.z
        potential_log[sample], kinetic_log[sample] = out.potential, out.kinetic_energy
        converged_log[sample], saturated_log[sample] = out.converged, out.saturated
        if hold:
            at_rest = out.converged and float(np.abs(qd).max(initial=0.0)) <= (
                controller_params.convergence_tolerance
            )
            held = held + 1 if at_rest else 0
            if held > hold:
                samples = sample
        if sample == samples:
            break
        plant.hold(np.array(out.effort, dtype=float))  # the command, as the node receives it
        plant.advance(k)
    t = np.arange(samples + 1) * k * dt
    end = samples + 1
    return Trajectory(
        t,
        q_log[:end],
        qd_log[:end],
        effort_log[:end],
        y_log[:end],
        z_log[:end],
        potential_log[:end],
        kinetic_log[:end],
        converged_log[:end],
        saturated_log[:end],
        period,
        k,
        tuple(faults),
        (model_name, plant_name),
        posture,
    )


def summarize(trajectory: Trajectory, parameters: ControllerParameters, robot) -> dict:
    """The JSON summary: final values and errors, transient metrics, convergence."""
    values = np.hstack([trajectory.y, trajectory.z])
    goals = np.concatenate([parameters.y_goal, parameters.z_goal])
    names = [f"y_{i + 1}" for i in range(trajectory.y.shape[1])] + [
        f"z_{k + 1}" for k in range(trajectory.z.shape[1])
    ]
    y_groups, z_groups = stacked_task_groups(parameters.y_tasks.tasks, parameters.z_tasks.tasks)
    groups = y_groups + z_groups
    metrics = transient_metrics(
        trajectory.t, values, goals, trajectory.effort, trajectory.control_period, names, groups
    )
    not_converged = np.flatnonzero(~trajectory.converged)
    if trajectory.converged[-1]:
        first = 0 if not_converged.size == 0 else not_converged[-1] + 1
        convergence_time = float(trajectory.t[first])
    else:
        convergence_time = None
    # the whole arm at rest (null-space motion included), which "converged" does not wait for
    moving = np.abs(trajectory.qd).max(axis=1) > parameters.convergence_tolerance
    rest_time = (
        None
        if moving[-1]
        else float(trajectory.t[np.flatnonzero(moving)[-1] + 1 if moving.any() else 0])
    )
    return {
        "final_y": trajectory.y[-1].tolist(),
        "final_z": trajectory.z[-1].tolist(),
        "y_error": (trajectory.y[-1] - parameters.y_goal).tolist(),
        "z_error": (trajectory.z[-1] - parameters.z_goal).tolist(),
        "final_q": dict(zip(robot.joint_names, trajectory.q[-1].tolist(), strict=True)),
        "settling_time": metrics["settling_time"],
        "overshoot_percent": metrics["overshoot_percent"],
        "per_variable": metrics["per_variable"],
        "peak_effort": dict(zip(robot.joint_names, metrics["peak_effort"], strict=True)),
        "effort_integral": metrics["effort_integral"],
        "saturated_samples": int(np.count_nonzero(np.any(trajectory.saturated, axis=1))),
        "converged": bool(trajectory.converged[-1]),
        "convergence_time": convergence_time,
        "rest_time": rest_time,
        "duration": float(trajectory.t[-1]),
        "plant_faults": len(trajectory.plant_faults),
    }


def write_csv(path, trajectory: Trajectory, robot) -> None:
    joints = robot.joint_names
    header = (
        ["t"]
        + [f"q_{j}" for j in joints]
        + [f"qd_{j}" for j in joints]
        + [f"effort_{j}" for j in joints]
        + [f"y_{i + 1}" for i in range(trajectory.y.shape[1])]
        + [f"z_{k + 1}" for k in range(trajectory.z.shape[1])]
        + ["V", "T"]
    )
    table = np.hstack(
        [
            trajectory.t[:, None],
            trajectory.q,
            trajectory.qd,
            trajectory.effort,
            trajectory.y,
            trajectory.z,
            trajectory.potential[:, None],
            trajectory.kinetic_energy[:, None],
        ]
    )
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows([repr(float(v)) for v in row] for row in table)


def unknown_keys_note(controller_dict) -> str:
    """A note listing parameters of the file that the control core does not use ('' if none)."""
    unknown = unknown_parameters(controller_dict)
    return (
        f"note: not controller-core parameters (ignored here): {', '.join(unknown)}"
        if unknown
        else ""
    )


def load_setup(robot_file: str, params_file, sim_params_file, plant_model: str = ""):
    """(robot, ControllerParameters, SimulatorSettings, note) from the two ROS parameter files
    (plant_model, when given, replaces the simulator file's: the --plant option).

    note lists the controller file's parameters the control core does not use ('' if none).
    """
    from rhothetaphi_model import load_robot

    controller_dict = read_ros_parameters(params_file, "controller")
    sim_dict = read_ros_parameters(sim_params_file, "simulator")
    if plant_model:
        sim_dict = {**sim_dict, "plant_model": plant_model}
    # --robot, else the first file that names a robot (robot_description URDF text or
    # robot_description_file; a controller waiting on the topic names none), else RHOTHETAPHI
    names = [
        (d.get("robot_description", ""), d.get("robot_description_file", ""), path)
        for d, path in ((controller_dict, params_file), (sim_dict, sim_params_file))
    ]
    text, file, origin = next((n for n in names if n[:2] != ("", "")), ("", "", params_file))
    try:
        robot = (
            load_robot(resolve_robot_file(robot_file))
            if robot_file
            else load_robot_description(text, file)
        )
    except ParameterError as error:  # a package:// file not found: name the file it is in
        where = "--robot" if robot_file else origin
        raise ParameterFileError(where, error.reason, error.parameter) from error
    try:
        parameters = ControllerParameters.from_dict(robot, controller_dict)
    except ParameterError as error:
        raise ParameterFileError(params_file, error.reason, error.parameter) from error
    try:
        settings, _ = simulator_settings(robot, sim_dict)
    except SimulatorParameterError as error:
        raise ParameterFileError(sim_params_file, error.reason, error.parameter) from error
    try:
        steps_per_control(parameters.control_rate, settings.dt)
    except ParameterError as error:
        raise ParameterFileError(params_file, error.reason, error.parameter) from error
    return robot, parameters, settings, unknown_keys_note(controller_dict)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rhothetaphi_bringup.offline", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--robot",
        default="",
        help="robot description YAML (default: the "
        "controller file's robot_description_file, else RHOTHETAPHI)",
    )
    parser.add_argument(
        "--params",
        default=None,
        help="controller ROS parameter file (default: rhothetaphi_bringup config/controller.yaml)",
    )
    parser.add_argument(
        "--sim-params",
        default=None,
        help="simulator ROS parameter file (default: rhothetaphi_bringup config/simulator.yaml)",
    )
    parser.add_argument(
        "--plant",
        default="",
        help="the simulator's plant_model instead of the --sim-params file's: description, "
        "closed_form or mujoco (the MuJoCo engine; mujoco_scene from the file)",
    )
    parser.add_argument(
        "--model-backend",
        choices=MODEL_BACKENDS,
        default=None,
        help="evaluate both models by this engine (default: model_backend of each file; "
        "pinocchio or native also make the plant integrate the description)",
    )
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    parser.add_argument("--out", default="", help="CSV output (none if omitted)")
    args = parser.parse_args(argv)
    args.params = args.params or str(packaged_config_file("controller.yaml"))
    args.sim_params = args.sim_params or str(packaged_config_file("simulator.yaml"))
    try:
        if args.out and Path(args.out).is_dir():
            raise ValueError(f"--out {args.out}: is a directory, expected a CSV file path")
        robot, parameters, settings, note = load_setup(
            args.robot, args.params, args.sim_params, args.plant
        )
        if note:
            print(note, file=sys.stderr)
        if args.model_backend is not None:
            parameters, settings = with_model_backend(parameters, settings, args.model_backend)
        trajectory = run_closed_loop(robot, parameters, settings, args.duration)
        print(
            f"models: controller {trajectory.models[0]}, plant {trajectory.models[1]}",
            file=sys.stderr,
        )
        for reason in trajectory.plant_faults:
            print(f"warning: plant: {reason}", file=sys.stderr)
        if trajectory.posture is not None and not trajectory.posture.reached:
            print(f"warning: goal_posture: {trajectory.posture.message}", file=sys.stderr)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.out:
        try:
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            write_csv(args.out, trajectory, robot)
        except OSError as error:
            print(f"error: --out {args.out}: cannot write the CSV: {error}", file=sys.stderr)
            return 2
    print(json.dumps(summarize(trajectory, parameters, robot)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
