"""The simulator's parameters: the schema the node declares and the validated settings.

ROS-free.  SIMULATOR_PARAMETERS is the schema (names, defaults, types, descriptions, ranges;
rhothetaphi_ros.parameter_schema.ParameterDescription, declared by
rhothetaphi_ros.ros_parameters.declare); SimulatorSettings.from_dict validates a flat
parameter set against a robot (the node's declared values, or a parameter file read by the
offline loop).  Simulation time is ``steps * dt`` (an integer step count); a state is
published every ``steps_per_publish = 1 / (publish_rate dt)`` steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from rhothetaphi_model.backends import MODEL_BACKENDS
from rhothetaphi_ros.parameter_schema import (
    LOCK_MEMORY_PARAMETER,
    LOOP_QOS_CHOICES,
    ParameterDescription,
    ParameterError,
    not_an_array,
    read_finite_number,
    read_number_array,
    read_positive_number,
    realtime_priority_parameter,
)
from rhothetaphi_ros.robot_description import ROBOT_DESCRIPTION_PARAMETERS

MODES = ("realtime", "lockstep")
#: command_timeout >= this many publish periods.  The controller answers each published state
#: once, so commands come one publish period apart at best; a timeout of less than two periods
#: fires between two answers that are on time (one period) and brakes a loop that works.  The
#: simulator does not know the controller's rate; its own publish period is the one it can
#: check (in lockstep it is the control period).
MIN_TIMEOUT_PERIODS = 2
STEP_RATIO_TOLERANCE = 1e-9


class SimulatorParameterError(ParameterError):
    """A simulator parameter with a bad value; .parameter names it, .reason says why."""


#: The simulator's parameters; read-only unless marked writable (read_only=False).
SIMULATOR_PARAMETERS: tuple[ParameterDescription, ...] = (
    *ROBOT_DESCRIPTION_PARAMETERS,
    ParameterDescription(
        "plant_model",
        "description",
        "string",
        "'description': the equations of the robot description (engine: model_backend); "
        "'closed_form': the paper's eqs. (12)-(13) (RhothetaphiClosedForm, "
        "RHOTHETAPHI only, same equations, several times faster); 'mujoco': the MuJoCo "
        "engine (the mujoco package) on the MJCF model of the description, or on mujoco_scene.",
        read_only=True,
    ),
    ParameterDescription(
        "mujoco_scene",
        "",
        "string",
        "plant_model 'mujoco' only: an MJCF scene file (path or package://) containing the "
        "robot (a joint of each description joint's name and type), with anything else "
        "(table, obstacles, payload); its options stay but dt and integrator are ours.  "
        "Empty: the MJCF model of the description itself (no geoms, nothing collides).",
        read_only=True,
    ),
    ParameterDescription(
        "model_backend",
        "auto",
        "string",
        "Engine of the plant's model (rhothetaphi_model.backends): 'auto' (plant_model "
        "'closed_form': the closed form; 'description': 'pinocchio' where Pinocchio is "
        "installed, else 'native'), 'pinocchio', 'native' (our Lagrange model) or "
        "'closed_form' (RHOTHETAPHI only, as plant_model 'closed_form'); the same equations "
        "to 1e-9.",
        read_only=True,
    ),
    ParameterDescription(
        "joint_dynamics",
        True,
        "bool",
        "Apply the joints' viscous damping and Coulomb friction of the description (the URDF "
        "joint dynamics damping/friction attributes, YAML damping/friction; none for the closed "
        "form) as joint forces added after the effort clamp (implicit damping, friction with "
        "stiction: rhothetaphi_model.joint_dynamics); false: the bare rigid-body plant.",
        read_only=True,
    ),
    ParameterDescription(
        "dt",
        0.001,
        "double",
        "Fixed integration step, s.",
        minimum=1e-6,
        maximum=1.0,
        read_only=True,
    ),
    ParameterDescription(
        "integrator",
        "rk4",
        "string",
        "Integrator of integrate_step: 'rk4' or 'semi_implicit_euler'.",
        read_only=True,
    ),
    ParameterDescription(
        "publish_rate",
        500.0,
        "double",
        "Rate of /joint_states and /clock, Hz; 1/(publish_rate dt) must be a "
        "whole number of steps.  In lockstep one publish period is one control "
        "period.",
        minimum=1e-3,
        maximum=1e6,
        read_only=True,
    ),
    ParameterDescription(
        "mode",
        "realtime",
        "string",
        "'realtime' (paced by the wall clock) or 'lockstep' (advance one publish "
        "period only when the command answering the latest state arrived).",
        read_only=True,
    ),
    ParameterDescription(
        "command_timeout",
        0.05,
        "double",
        "Wall-clock seconds without a valid command before command_timeout_action (realtime "
        "mode); at least 2 publish periods (4 ms at the shipped 500 Hz; checked against "
        "publish_rate): the controller answers each state once, so a timeout of less than "
        "two periods fires between two answers that arrive on time (1e-4 braked every tick).",
        minimum=1e-4,
        maximum=1e6,
    ),
    ParameterDescription(
        "command_timeout_action",
        "brake",
        "string",
        "What the plant does after command_timeout without a valid command (realtime): "
        "'brake' (joints held where they are, at rest, as a real arm's protective stop; "
        "released by the next valid command), 'zero_effort' (the arm falls under gravity) "
        "or 'hold_last' (the last command stays applied, as ros2_control's "
        "JointGroupEffortController does).",
    ),
    ParameterDescription(
        "brake_until_commanded",
        True,
        "bool",
        "Hold the arm from the first tick until the first valid command, and again after "
        "~/reset (the initial state is kept as given, nothing is integrated; ~/status "
        "publishes braked with event 'awaiting_command', released by the first valid "
        "command), as a real arm's brakes stay engaged until its controller is active; "
        "false: zero effort until then (the arm falls under gravity: alpha2 0 -> -2.36 rad "
        "in 5 s with the shipped file).  Lockstep is unaffected (the first command comes "
        "before the first step).",
        read_only=True,
    ),
    ParameterDescription(
        "initial_positions",
        (),
        "double_array",
        "Initial joint positions in the description's joint order (empty = zero, "
        "clamped into the joint range); ~/reset returns here.",
        read_only=True,
    ),
    ParameterDescription(
        "initial_velocities",
        (),
        "double_array",
        "Initial joint velocities (empty = zero).",
        read_only=True,
    ),
    ParameterDescription(
        "duration",
        0.0,
        "double",
        "Stop (exit 0) after this much simulation time, s; 0 = run until stopped.",
        minimum=0.0,
        maximum=1e9,
        read_only=True,
    ),
    ParameterDescription(
        "hold_at",
        -1.0,
        "double",
        "Pause at this simulation time, s: nothing is integrated past it and the "
        "state at that time is published only once hold_at is raised (or set "
        "negative = no hold).  hold_at:=0.0 starts paused, e.g. until a recorder "
        "is connected.",
        minimum=-1.0,
        maximum=1e9,
    ),
    ParameterDescription(
        "lockstep_resend_period",
        0.05,
        "double",
        "Lockstep: wall-clock seconds without an answer before the latest state "
        "is published again (a lost answer, a restarted controller); harmless when "
        "early: the controller answers a repeated stamp with the effort it computed for it.",
        minimum=1e-3,
        maximum=1e6,
        read_only=True,
    ),
    ParameterDescription(
        "multiple_commanders",
        "brake",
        "string",
        "When more than one node publishes on /effort_controller/commands (graph checked "
        "every 0.5 s): 'brake' (every command is refused while it lasts, status event "
        "'multiple_commanders': realtime, the command_timeout brake holds the arm; lockstep "
        "takes no step until one remains) or 'warn' (log only: the first answer to each state "
        "is taken); either way a warning names the publishers.",
        read_only=True,
    ),
    realtime_priority_parameter(
        "  Realtime mode only: lockstep always runs with normal scheduling (it does not "
        "depend on timing, and its flat-out loop would starve the machine)."
    ),
    LOCK_MEMORY_PARAMETER,
    ParameterDescription(
        "loop_qos",
        "best_effort",
        "string",
        "Reliability of the command subscription (keep last 10): 'best_effort' or 'reliable'.",
        read_only=True,
    ),
)
PARAMETER_NAMES = tuple(p.name for p in SIMULATOR_PARAMETERS)
COMMAND_TIMEOUT_ACTIONS = ("brake", "zero_effort", "hold_last")
MULTIPLE_COMMANDERS_CHOICES = ("brake", "warn")
PLANT_MODELS = ("description", "closed_form", "mujoco")


def _number(name, value) -> float:
    return read_finite_number(name, value, SimulatorParameterError)


def _positive(name, value) -> float:
    return read_positive_number(name, value, SimulatorParameterError)


def _choice(name, value, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        raise SimulatorParameterError(
            name, f"unknown value {value!r} (expected one of {', '.join(choices)})"
        )
    return value


def _joint_vector(name, value, robot, default) -> np.ndarray:
    """One finite number per joint (read_number_array); empty = `default`."""
    if not not_an_array(value) and not len(value):
        return default.copy()
    what = f"one per joint {', '.join(robot.joint_names)}"
    return read_number_array(name, value, robot.n, what, SimulatorParameterError).copy()


def mujoco_scene(plant_model: str, scene) -> str:
    """The mujoco_scene parameter checked: a string, and empty unless plant_model is 'mujoco'."""
    if not isinstance(scene, str):
        raise SimulatorParameterError("mujoco_scene", f"expected a string, got {scene!r}")
    if scene and plant_model != "mujoco":
        raise SimulatorParameterError(
            "mujoco_scene", f"is read by plant_model 'mujoco' only (plant_model is {plant_model!r})"
        )
    return scene


def steps_per_period(rate: float, dt: float, name: str = "publish_rate") -> int:
    """k = 1 / (rate dt) as a whole number of steps, else SimulatorParameterError."""
    ratio = 1.0 / (rate * dt)
    k = round(ratio)
    if k < 1 or abs(ratio - k) > STEP_RATIO_TOLERANCE * max(k, 1):
        raise SimulatorParameterError(
            name,
            f"{rate} Hz is not a whole fraction of 1/dt = "
            f"{1.0 / dt} Hz (1/({name} dt) = {ratio:.9g})",
        )
    return k


@dataclass(frozen=True, eq=False)
class SimulatorSettings:
    """A validated simulator parameter set."""

    robot_description_file: str
    plant_model: str
    dt: float
    integrator: str
    publish_rate: float
    mode: str
    command_timeout: float
    command_timeout_action: str
    initial_positions: np.ndarray
    initial_velocities: np.ndarray
    duration: float
    hold_at: float
    lockstep_resend_period: float
    loop_qos: str
    realtime_priority: int
    steps_per_publish: int
    lock_memory: bool = True
    joint_dynamics: bool = True
    brake_until_commanded: bool = True
    mujoco_scene: str = ""
    multiple_commanders: str = "brake"
    model_backend: str = "auto"  # rhothetaphi_model.backends.MODEL_BACKENDS

    @classmethod
    def from_dict(cls, robot, params: Mapping) -> SimulatorSettings:
        """Validate flat parameters (missing names take their default; others are ignored)."""
        from rhothetaphi_model.integration import INTEGRATORS
        from rhothetaphi_model.validation import inertia_problem

        values = {p.name: p.default for p in SIMULATOR_PARAMETERS}
        values.update(params)
        robot_file = values["robot_description_file"]
        if not isinstance(robot_file, str):
            raise SimulatorParameterError(
                "robot_description_file", f"expected a string, got {robot_file!r}"
            )
        plant_model = _choice("plant_model", values["plant_model"], PLANT_MODELS)
        scene = mujoco_scene(plant_model, values["mujoco_scene"])
        model_backend = _choice("model_backend", values["model_backend"], MODEL_BACKENDS)
        dt = _positive("dt", values["dt"])
        integrator = _choice("integrator", values["integrator"], INTEGRATORS)
        publish_rate = _positive("publish_rate", values["publish_rate"])
        k = steps_per_period(publish_rate, dt)
        mode = _choice("mode", values["mode"], MODES)
        command_timeout = _positive("command_timeout", values["command_timeout"])
        shortest = MIN_TIMEOUT_PERIODS * k * dt
        if command_timeout < shortest * (1.0 - STEP_RATIO_TOLERANCE):
            raise SimulatorParameterError(
                "command_timeout",
                f"{command_timeout:g} s is shorter than {MIN_TIMEOUT_PERIODS} publish periods "
                f"({shortest:g} s at publish_rate {publish_rate:g} Hz): it would fire between "
                f"two commands that come on time (one answer per published state)",
            )
        timeout_action = _choice(
            "command_timeout_action", values["command_timeout_action"], COMMAND_TIMEOUT_ACTIONS
        )
        lower = np.asarray(robot.lower_limits, dtype=float)
        upper = np.asarray(robot.upper_limits, dtype=float)
        q0 = _joint_vector(
            "initial_positions",
            values["initial_positions"],
            robot,
            np.clip(np.zeros(robot.n), lower, upper),
        )
        outside = np.flatnonzero((q0 < lower) | (q0 > upper))
        if outside.size:
            i = int(outside[0])
            raise SimulatorParameterError(
                "initial_positions",
                f"entry {i} ({robot.joint_names[i]}) = {q0[i]} is outside "
                f"the joint range [{lower[i]}, {upper[i]}]",
            )
        problem = inertia_problem(robot, q0)
        if problem is not None:
            raise SimulatorParameterError("initial_positions", problem[1])
        qd0 = _joint_vector(
            "initial_velocities", values["initial_velocities"], robot, np.zeros(robot.n)
        )
        duration = _number("duration", values["duration"])
        if duration < 0.0:
            raise SimulatorParameterError("duration", f"must be >= 0, got {duration}")
        hold_at = _number("hold_at", values["hold_at"])
        resend = _positive("lockstep_resend_period", values["lockstep_resend_period"])
        loop_qos = _choice("loop_qos", values["loop_qos"], LOOP_QOS_CHOICES)
        priority = values["realtime_priority"]
        if (
            isinstance(priority, bool)
            or not isinstance(priority, int | np.integer)
            or not 0 <= priority <= 99
        ):
            raise SimulatorParameterError(
                "realtime_priority", f"expected an integer 0-99, got {priority!r}"
            )
        lock_memory = values["lock_memory"]
        if not isinstance(lock_memory, bool | np.bool_):
            raise SimulatorParameterError(
                "lock_memory", f"expected true or false, got {lock_memory!r}"
            )
        joint_dynamics = values["joint_dynamics"]
        if not isinstance(joint_dynamics, bool | np.bool_):
            raise SimulatorParameterError(
                "joint_dynamics", f"expected true or false, got {joint_dynamics!r}"
            )
        brake_until_commanded = values["brake_until_commanded"]
        if not isinstance(brake_until_commanded, bool | np.bool_):
            raise SimulatorParameterError(
                "brake_until_commanded", f"expected true or false, got {brake_until_commanded!r}"
            )
        for array in (q0, qd0):
            array.setflags(write=False)
        return cls(
            robot_file,
            plant_model,
            dt,
            integrator,
            publish_rate,
            mode,
            command_timeout,
            timeout_action,
            q0,
            qd0,
            duration,
            hold_at,
            resend,
            loop_qos,
            int(priority),
            k,
            bool(lock_memory),
            bool(joint_dynamics),
            bool(brake_until_commanded),
            scene,
            _choice(
                "multiple_commanders",
                values["multiple_commanders"],
                MULTIPLE_COMMANDERS_CHOICES,
            ),
            model_backend,
        )

    @property
    def publish_period(self) -> float:
        return self.steps_per_publish * self.dt
