"""The simulator's ROS-free core: plant state, zero-order hold, command validation, timeouts.

The node (simulator_node.py) only moves messages and reads the wall clock; everything that
decides what is integrated lives here and is unit-tested without ROS.

- Plant: (q, qd) advanced with ``integrate_step(robot, q, qd, tau, dt, integrator)`` (effort
  clamp and hard stops as in the model), one fixed step ``dt`` at a time.  Simulation time is
  ``steps * dt`` (an integer step count, no accumulated sums); a state is published every
  ``steps_per_publish = 1 / (publish_rate dt)`` steps.
- Zero-order hold: the latest accepted command is applied until the next one arrives.
- A step whose result would not be finite (an unclamped huge command: ``effort: .inf``) or
  that meets a singular A(q) is refused: the plant brakes (joints stop where they are, the
  held command is dropped), counts a fault and reports it through on_fault;
  its published state is never NaN and the simulator never dies of it.
- A command is accepted only if it has one finite value per joint; anything else is rejected
  (counted per reason) and never reaches the integrator.
- CommandWatchdog: no accepted command for ``command_timeout`` -> ``command_timeout_action``
  (``brake``: the plant holds its joints at rest, ``zero_effort``, ``hold_last``) until
  commands resume.
- LockstepGate: which published state a command answers (by its answer tag, see
  rhothetaphi_ros/command_tag.py, or by arrival after the publish when it carries none).
- RealtimeSchedule: how many steps the wall clock asks for, missed and late publish ticks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from rhothetaphi_ros.age_log import AgeLog
from rhothetaphi_ros.parameter_schema import (
    LOOP_QOS_CHOICES,
    ParameterError,
    read_finite_number,
    read_positive_number,
)
from rhothetaphi_ros.robot_description import (
    ROBOT_DESCRIPTION_FILE_HELP,
    ROBOT_DESCRIPTION_HELP,
    load_robot_description,
)

MODES = ("realtime", "lockstep")
STEP_RATIO_TOLERANCE = 1e-9


class SimulatorParameterError(ParameterError):
    """A simulator parameter with a bad value; .parameter names it, .reason says why."""


@dataclass(frozen=True)
class SimulatorParameter:
    """How the node declares one parameter (type names follow rcl_interfaces ParameterType)."""

    name: str
    default: object
    type: str  # "bool" | "double" | "integer" | "string" | "double_array"
    description: str
    read_only: bool = True
    minimum: float | None = None
    maximum: float | None = None


SIMULATOR_PARAMETERS: tuple[SimulatorParameter, ...] = (
    SimulatorParameter("robot_description_file", "", "string", ROBOT_DESCRIPTION_FILE_HELP),
    SimulatorParameter("robot_description", "", "string", ROBOT_DESCRIPTION_HELP),
    SimulatorParameter(
        "plant_model",
        "description",
        "string",
        "'description': the generic model of the robot description (load_robot); "
        "'closed_form': the paper's eqs. (12)-(13) (RhothetaphiClosedForm, "
        "RHOTHETAPHI only, same equations, several times faster).",
    ),
    SimulatorParameter(
        "dt", 0.001, "double", "Fixed integration step, s.", minimum=1e-6, maximum=1.0
    ),
    SimulatorParameter(
        "integrator",
        "rk4",
        "string",
        "Integrator of integrate_step: 'rk4' or 'semi_implicit_euler'.",
    ),
    SimulatorParameter(
        "publish_rate",
        500.0,
        "double",
        "Rate of /joint_states and /clock, Hz; 1/(publish_rate dt) must be a "
        "whole number of steps.  In lockstep one publish period is one control "
        "period.",
        minimum=1e-3,
        maximum=1e6,
    ),
    SimulatorParameter(
        "mode",
        "realtime",
        "string",
        "'realtime' (paced by the wall clock) or 'lockstep' (advance one publish "
        "period only when the command answering the latest state arrived).",
    ),
    SimulatorParameter(
        "command_timeout",
        0.05,
        "double",
        "Wall-clock seconds without a valid command before command_timeout_action (realtime mode).",
        read_only=False,
        minimum=1e-4,
        maximum=1e6,
    ),
    SimulatorParameter(
        "command_timeout_action",
        "brake",
        "string",
        "What the plant does after command_timeout without a valid command (realtime): "
        "'brake' (joints held where they are, at rest, as a real arm's protective stop; "
        "released by the next valid command), 'zero_effort' (the arm falls under gravity) "
        "or 'hold_last' (the last command stays applied, as ros2_control's "
        "JointGroupEffortController does).",
        read_only=False,
    ),
    SimulatorParameter(
        "initial_positions",
        (),
        "double_array",
        "Initial joint positions in the description's joint order (empty = zero, "
        "clamped into the joint range); ~/reset returns here.",
    ),
    SimulatorParameter(
        "initial_velocities", (), "double_array", "Initial joint velocities (empty = zero)."
    ),
    SimulatorParameter(
        "duration",
        0.0,
        "double",
        "Stop (exit 0) after this much simulation time, s; 0 = run until stopped.",
        minimum=0.0,
        maximum=1e9,
    ),
    SimulatorParameter(
        "hold_at",
        -1.0,
        "double",
        "Pause at this simulation time, s: nothing is integrated past it and the "
        "state at that time is published only once hold_at is raised (or set "
        "negative = no hold).  hold_at:=0.0 starts paused, e.g. until a recorder "
        "is connected.",
        read_only=False,
        minimum=-1.0,
        maximum=1e9,
    ),
    SimulatorParameter(
        "lockstep_resend_period",
        0.05,
        "double",
        "Lockstep: wall-clock seconds without an answer before the latest state "
        "is published again (a lost answer, a restarted controller); harmless when "
        "early: the controller answers a repeated stamp with the effort it computed for it.",
        minimum=1e-3,
        maximum=1e6,
    ),
    SimulatorParameter(
        "realtime_priority",
        50,
        "integer",
        "SCHED_FIFO priority (1-99) for every thread of the node in realtime mode, "
        "0 = normal scheduling; needs an rtprio limit or CAP_SYS_NICE (without: one "
        "warning, normal scheduling).  Lockstep always runs with normal scheduling (it "
        "does not depend on timing, and its flat-out loop would starve the machine).",
        minimum=0,
        maximum=99,
    ),
    SimulatorParameter(
        "lock_memory",
        True,
        "bool",
        "Lock the process memory (mlockall) at start, like ros2_control's lock_memory; "
        "needs a memlock limit or CAP_IPC_LOCK (without: one warning, not locked).",
    ),
    SimulatorParameter(
        "loop_qos",
        "best_effort",
        "string",
        "Reliability of the command subscription (keep last 10): 'best_effort' or 'reliable'.",
    ),
)
PARAMETER_NAMES = tuple(p.name for p in SIMULATOR_PARAMETERS)
COMMAND_TIMEOUT_ACTIONS = ("brake", "zero_effort", "hold_last")
PLANT_MODELS = ("description", "closed_form")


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
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise SimulatorParameterError(
            name, f"expected an array of {robot.n} numbers, got {value!r}"
        )
    items = list(value)
    if not items:
        return default.copy()
    if len(items) != robot.n:
        raise SimulatorParameterError(
            name,
            f"wrong length: expected {robot.n} (one per joint "
            f"{', '.join(robot.joint_names)}), got {len(items)}",
        )
    return np.array([_number(f"{name}[{i}]", v) for i, v in enumerate(items)], dtype=float)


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
        dt = _positive("dt", values["dt"])
        integrator = _choice("integrator", values["integrator"], INTEGRATORS)
        publish_rate = _positive("publish_rate", values["publish_rate"])
        k = steps_per_period(publish_rate, dt)
        mode = _choice("mode", values["mode"], MODES)
        command_timeout = _positive("command_timeout", values["command_timeout"])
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
        )

    @property
    def publish_period(self) -> float:
        return self.steps_per_publish * self.dt


def load_plant_model(robot_description_file: str, plant_model: str, robot_description: str = ""):
    """The model the simulator integrates (see the plant_model parameter) of the robot of
    robot_description (URDF text) or robot_description_file (rhothetaphi_ros.robot_description)."""
    from rhothetaphi_model.closed_form import closed_form_difference

    from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file

    robot = load_robot_description(robot_description, robot_description_file)
    if plant_model == "closed_form":
        closed_form = RhothetaphiClosedForm()
        if tuple(robot.joint_names) != tuple(closed_form.joint_names):
            raise SimulatorParameterError(
                "plant_model",
                f"'closed_form' is the RHOTHETAPHI model (joints "
                f"{', '.join(closed_form.joint_names)}); this description has "
                f"{', '.join(robot.joint_names)}",
            )
        difference = closed_form_difference(robot, closed_form)
        source = robot_description_file or default_robot_file()
        source = "robot_description (URDF text)" if robot_description.strip() else source
        if difference:
            raise SimulatorParameterError(
                "plant_model",
                f"'closed_form' is the paper's RHOTHETAPHI, but the description "
                f"{source} is another robot with "
                f"the same joints ({difference}); use plant_model 'description'",
            )
        return closed_form
    return robot


class CommandRejectedError(ValueError):
    """A command that must not be integrated; .kind is 'wrong_length' or 'non_finite'."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


def validate_command(data, n: int) -> np.ndarray:
    """The command as a fresh (n,) float array, or CommandRejectedError saying what is wrong.

    The length is checked before anything is converted, so a flood of wrong-length commands
    costs little."""
    if len(data) != n:
        raise CommandRejectedError(
            "wrong_length",
            f"command has {len(data)} values, expected {n} (one per joint, description order)",
        )
    command = np.array(data, dtype=float).reshape(-1)
    if math.isfinite(command @ command):  # every finite command below ~1e154: one cheap test
        return command
    bad = np.flatnonzero(~np.isfinite(command))
    if bad.size:
        raise CommandRejectedError(
            "non_finite", f"command entry {int(bad[0])} is not finite ({command[bad[0]]})"
        )
    return command


class Plant:
    """The simulated robot: state, step count, the effort held by the zero-order hold, and
    the safe-stop brake.

    While braked the joints are held where they were when the brake engaged, at rest
    (q fixed, qd = 0, no motor effort): the simulated counterpart of a real arm's protective
    stop.  The next valid command releases the brake and the arm moves on from rest.
    """

    def __init__(self, robot, settings: SimulatorSettings):
        from rhothetaphi_model.integration import (
            NonFiniteStateError,
            clamp_effort,
            integrate_step,
        )

        self.robot = robot
        self.settings = settings
        self._integrate_step = integrate_step
        self._clamp_effort = clamp_effort
        self._step_errors = (NonFiniteStateError, np.linalg.LinAlgError)
        self.steps = 0
        self.braked = False
        self.faults = 0  # steps refused (non-finite result or singular A): the plant braked
        #: called with the reason of every refused step (the node logs it, throttled)
        self.on_fault = None
        self.reset()

    def reset(self) -> None:
        """Back to the initial state with zero effort held, brake off (time keeps running)."""
        self.q = self.settings.initial_positions.copy()
        self.qd = self.settings.initial_velocities.copy()
        self.held_effort = np.zeros(self.robot.n)
        self.applied_effort = np.zeros(self.robot.n)
        self.braked = False

    @property
    def time_ns(self) -> int:
        """Simulation time steps * dt in integer nanoseconds."""
        return round(self.steps * self.settings.dt * 1e9)

    @property
    def time(self) -> float:
        return self.steps * self.settings.dt

    def hold(self, effort: np.ndarray) -> None:
        """Apply `effort` (already validated) from the next step on; releases the brake."""
        self.held_effort = effort
        self.braked = False

    def brake(self) -> None:
        """Hold the joints where they are, at rest, until the next hold()."""
        self.braked = True
        self.qd = np.zeros(self.robot.n)
        self.held_effort = np.zeros(self.robot.n)
        self.applied_effort = np.zeros(self.robot.n)

    def command_lost(self, action: str) -> None:
        """No valid command for command_timeout: apply `action` (COMMAND_TIMEOUT_ACTIONS)."""
        if action == "brake":
            self.brake()
        elif action == "zero_effort":
            self.hold(np.zeros(self.robot.n))
        elif action != "hold_last":
            raise ValueError(f"unknown command_timeout_action {action!r}")

    def advance(self, steps: int) -> None:
        """Integrate `steps` fixed steps under the held effort (braked: time only).

        A step that fails (a non-finite result, a singular A(q)) is refused: the plant brakes
        where it was (the held command is dropped) until the next valid command."""
        if steps <= 0:
            return
        self.steps += steps
        if self.braked:
            return
        s = self.settings
        effort = self.held_effort
        q, qd = self.q, self.qd
        for _ in range(steps):
            try:
                q, qd = self._integrate_step(self.robot, q, qd, effort, s.dt, s.integrator)
            except self._step_errors as error:
                self.q = q
                self._fault(error)
                return
        self.q, self.qd = q, qd
        self.applied_effort = self._clamp_effort(self.robot, effort)

    def _fault(self, error) -> None:
        """A refused step: brake at the last good q and say why (on_fault)."""
        self.faults += 1
        self.brake()
        if self.on_fault is not None:
            self.on_fault(
                f"step refused at t = {self.time:.6f} s ({error}); braked: joints held at "
                f"q = {self.q.tolist()} until the next valid command ({self.faults} so far)"
            )


def is_held(hold_at: float, time: float, dt: float) -> bool:
    """True when a pause at `hold_at` (negative = none) has been reached at `time`."""
    return hold_at >= 0.0 and time >= hold_at - 0.5 * dt


class CommandWatchdog:
    """Fires once when no valid command arrived for `timeout` seconds (wall clock); the
    caller then applies Plant.command_lost(command_timeout_action)."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.last_command: float | None = None
        self.timed_out = False
        self.timeouts = 0

    def command_arrived(self, now: float) -> bool:
        """Record a valid command; True when it ends a timeout (commands resumed)."""
        self.last_command = now
        resumed = self.timed_out
        self.timed_out = False
        return resumed

    def check(self, now: float) -> bool:
        """True exactly once when the timeout starts (the caller applies the action, warns)."""
        if self.timed_out or self.last_command is None:
            return False
        if now - self.last_command > self.timeout:
            self.timed_out = True
            self.timeouts += 1
            return True
        return False


class LockstepGate:
    """Which published state a command answers, and when to publish a state again.

    After a state with stamp s is published, a command tagged with s (or carrying no tag) is
    its answer; a command tagged with another stamp answers an older state and is stale, and so
    is one with a malformed tag (command_tag.INVALID_TAG, never a stamp).
    """

    def __init__(self, resend_period: float):
        self.resend_period = resend_period
        self.awaiting: int | None = None
        self.published_at = 0.0
        self.stale = 0
        self.resends = 0

    def published(self, stamp_ns: int, now: float) -> None:
        self.awaiting = stamp_ns
        self.published_at = now

    def offer(self, tag_ns: int | None) -> bool:
        """True if a valid command with answer tag `tag_ns` (None = untagged) is the answer."""
        if self.awaiting is None:
            self.stale += 1
            return False
        if tag_ns is not None and tag_ns != self.awaiting:
            self.stale += 1
            return False
        self.awaiting = None
        return True

    def resend_due(self, now: float) -> bool:
        """True when the awaited answer is overdue: publish the same state again."""
        if self.awaiting is not None and now - self.published_at >= self.resend_period:
            self.published_at = now
            self.resends += 1
            return True
        return False


class RealtimeSchedule:
    """Maps the wall clock to simulation steps and counts missed and late publish ticks.

    Publish tick j is due at wall time origin + j k dt.  A tick served more than half a period
    after it was due is late; ticks skipped because the loop woke after the next one was due
    are missed (their states are integrated but not published).  When the loop falls more than
    `max_lag` seconds behind, the origin slips so the simulation does not try to catch up.
    """

    LATE_FRACTION = 0.5

    def __init__(self, dt: float, steps_per_publish: int, origin: float, max_lag: float = 0.1):
        self.dt = dt
        self.k = steps_per_publish
        self.origin = origin
        self.max_lag_steps = max(int(max_lag / dt), 2 * steps_per_publish)
        self.next_tick = 1
        self.ticks = 0
        self.missed = 0
        self.late = 0
        self.slips = 0

    def deadline(self) -> float:
        """Wall time when the next publish tick is due."""
        return self.origin + self.next_tick * self.k * self.dt

    def steps_due(self, now: float) -> int:
        """Whole steps of wall time elapsed since the origin."""
        return int(math.floor((now - self.origin) / self.dt + 1e-9))

    def step_target(self, now: float, steps_done: int) -> int:
        """Steps to have integrated at `now`, never past the next publish tick."""
        return max(steps_done, min(self.steps_due(now), self.next_tick * self.k))

    def tick(self, now: float, steps_done: int) -> int | None:
        """If a tick is due at `now`: its step count (advance to it, then publish); else None."""
        if now < self.deadline():
            return None
        due_tick = self.steps_due(now) // self.k
        if due_tick < self.next_tick:  # floating point at the boundary
            due_tick = self.next_tick
        if (due_tick - self.next_tick) * self.k > self.max_lag_steps:
            self.slips += 1
            skipped = due_tick - self.next_tick
            self.missed += skipped
            # Re-anchor: the wall clock now corresponds to the tick we serve.
            self.origin = now - self.next_tick * self.k * self.dt
            due_tick = self.next_tick
        else:
            self.missed += due_tick - self.next_tick
            lateness = now - (self.origin + due_tick * self.k * self.dt)
            if lateness > self.LATE_FRACTION * self.k * self.dt:
                self.late += 1
        self.ticks += 1
        self.next_tick = due_tick + 1
        return max(due_tick * self.k, steps_done)

    def rebase(self, steps: int, now: float | None = None) -> None:
        """Align the next tick with a plant at `steps` (after a reset, or a pause ending at
        wall time `now`, which then corresponds to the plant's time)."""
        if now is not None:
            self.origin = now - steps * self.dt
        self.next_tick = steps // self.k + 1


class LatencyLog:
    """State publish -> answering command arrival, wall seconds (preallocated, bounded): the
    age of the state a command was computed from when the command reaches the plant."""

    def __init__(self, capacity: int = 1 << 20, keep_published: int = 64):
        self._log = AgeLog(capacity)
        self._published: dict[int, float] = {}
        self._keep = keep_published

    @property
    def count(self) -> int:
        return self._log.count

    def published(self, stamp_ns: int, now: float) -> None:
        self._published[stamp_ns] = now
        if len(self._published) > self._keep:
            del self._published[next(iter(self._published))]

    def answered(self, stamp_ns: int | None, now: float) -> float | None:
        """Record the round trip of the command answering `stamp_ns`; return it (s), or None
        when the state is unknown (untagged, or older than the last `keep_published`)."""
        if stamp_ns is None:
            return None
        sent = self._published.pop(stamp_ns, None)
        if sent is None:
            return None
        return self._log.add(round((now - sent) * 1e9))

    def summary(self) -> dict:
        return self._log.summary()
