"""The controller node's ROS-free bookkeeping: reading joint states, sample-and-hold, timeout.

- JointStateReader: (q, qd) in the model's joint order from a JointState's name, position and
  velocity arrays in any order; a state missing a joint or naming one twice (or with arrays
  of the wrong length, or non-finite values) is rejected with a StateRejectedError naming
  what is wrong.
- SampleHold: whether a state stamped t starts a new control period of 1/control_rate (the
  effort is held in between, as the offline loop's sample-and-hold).
- StateWatchdog: no joint state for state_timeout -> zero effort once, until data resumes.
- HardStopMonitor: the arm has rested on a hard stop away from the goal for a while (e.g. a
  disturbance pins a joint at its stop): one warning per such episode, since control goes on
  but will not reach the goal by itself.
"""

from __future__ import annotations

import math

import numpy as np
from rhothetaphi_ros.watchdog import Watchdog


class StateRejectedError(ValueError):
    """A joint state the controller cannot use; the message says why."""


class JointStateReader:
    """Map JointState arrays (any joint order, extra joints ignored) to the model's order."""

    def __init__(self, joint_names):
        self.joint_names = tuple(joint_names)
        self._cached_names: tuple | None = None
        self._index: np.ndarray | None = None

    def _permutation(self, names) -> np.ndarray:
        names = tuple(names)
        if names != self._cached_names:
            position = {name: i for i, name in enumerate(names)}
            missing = [name for name in self.joint_names if name not in position]
            if missing:
                raise StateRejectedError(
                    f"joint state has no joint {', '.join(missing)} "
                    f"(got {list(names)}, need {list(self.joint_names)})"
                )
            repeated = [name for name in self.joint_names if names.count(name) > 1]
            if repeated:
                raise StateRejectedError(
                    f"joint state names joint {', '.join(repeated)} more than once "
                    f"(got {list(names)}): which value holds is ambiguous"
                )
            self._index = np.array([position[name] for name in self.joint_names])
            self._cached_names = names
        return self._index

    def read(self, names, position, velocity) -> tuple[np.ndarray, np.ndarray]:
        index = self._permutation(names)
        count = len(names)
        position = np.asarray(position, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        if position.size != count or velocity.size != count:
            raise StateRejectedError(
                f"joint state has {count} names but {position.size} positions "
                f"and {velocity.size} velocities"
            )
        q, qd = position[index], velocity[index]
        # q @ q + qd @ qd is finite for every finite state below ~1e153: one cheap test, the
        # elementwise one only when it is not.
        if not (math.isfinite(q @ q + qd @ qd) or (np.isfinite(q).all() and np.isfinite(qd).all())):
            raise StateRejectedError(
                f"joint state is not finite: q = {q.tolist()}, qd = {qd.tolist()}"
            )
        return q, qd


class SampleHold:
    """New control sample when the state's stamp is one control period past the last sample."""

    TOLERANCE_NS = 1000  # stamps are integer ns; tolerate rounding of the period

    def __init__(self, control_rate: float):
        self.period_ns = round(1e9 / control_rate)
        self.last_ns: int | None = None

    def due(self, stamp_ns: int) -> bool:
        """True (and the sample is taken) if stamp_ns starts a new control period."""
        if (
            self.last_ns is None
            or stamp_ns < self.last_ns
            or stamp_ns - self.last_ns >= self.period_ns - self.TOLERANCE_NS
        ):
            self.last_ns = stamp_ns
            return True
        return False


class StateWatchdog(Watchdog):
    """Wall-clock timeout on joint states: fires once, re-arms when a state arrives."""

    def __init__(self, timeout: float):
        if not (math.isfinite(timeout) and timeout > 0):
            raise ValueError(f"state_timeout must be > 0, got {timeout}")
        super().__init__(timeout)

    #: Record a usable state; True if it ends a timeout (data resumed).
    state_arrived = Watchdog.arrived

    @property
    def last_state(self) -> float | None:
        return self.last


class HardStopMonitor:
    """Say once per episode that the arm rests on a hard stop away from the goal.

    An episode: at every sample, every |qd_i| <= rest_velocity, at least one joint within
    stop_tolerance of a finite joint limit, and some |y_j - y_j^f| > goal_tolerance.  After
    hold_time seconds of state time (stamps, so lockstep and realtime agree) update returns
    the warning once; the episode ends when any condition fails, on reset() (a new goal) or
    when the stamps go backwards.
    """

    HOLD_TIME = 2.0  # s
    REST_VELOCITY = 1e-3  # rad/s or 1/s
    STOP_TOLERANCE = 1e-6  # rad or units of q

    def __init__(
        self,
        joint_names,
        lower_limits,
        upper_limits,
        goal_tolerance: float,
        hold_time: float = HOLD_TIME,
        rest_velocity: float = REST_VELOCITY,
        stop_tolerance: float = STOP_TOLERANCE,
    ):
        self.joint_names = tuple(joint_names)
        self.lower = np.asarray(lower_limits, dtype=float)
        self.upper = np.asarray(upper_limits, dtype=float)
        self.goal_tolerance = goal_tolerance
        self.hold_ns = round(hold_time * 1e9)
        self.rest_velocity = rest_velocity
        self.stop_tolerance = stop_tolerance
        self.warnings = 0
        self.reset()

    def reset(self) -> None:
        """End the episode (the next one may warn again)."""
        self.since_ns: int | None = None
        self.warned = False
        self.last_ns: int | None = None

    def update(self, stamp_ns: int, q, qd, goal_error) -> str | None:
        """The warning text when an episode has lasted hold_time (once), else None."""
        if self.last_ns is not None and stamp_ns < self.last_ns:
            self.reset()
        self.last_ns = stamp_ns
        if np.abs(qd).max(initial=0.0) > self.rest_velocity:  # moving: the cheap, common exit
            self.since_ns = None
            self.warned = False
            return None
        q = np.asarray(q, dtype=float)
        error = np.abs(np.asarray(goal_error, dtype=float))
        at_lower = q <= self.lower + self.stop_tolerance
        at_upper = q >= self.upper - self.stop_tolerance
        if not (at_lower.any() or at_upper.any()) or error.max(initial=0.0) <= self.goal_tolerance:
            self.since_ns = None
            self.warned = False
            return None
        if self.since_ns is None:
            self.since_ns = stamp_ns
        if self.warned or stamp_ns - self.since_ns < self.hold_ns:
            return None
        self.warned = True
        self.warnings += 1
        stops = ", ".join(
            f"{name} on its {'lower' if low else 'upper'} stop "
            f"({self.lower[i] if low else self.upper[i]:.6g})"
            for i, (name, low, high) in enumerate(
                zip(self.joint_names, at_lower, at_upper, strict=True)
            )
            if low or high
        )
        return (
            f"the arm has rested on a hard stop for {(stamp_ns - self.since_ns) * 1e-9:.1f} s "
            f"away from the goal: {stops}; goal error |y - Y^f| = "
            f"{[round(float(e), 6) for e in error]} (tolerance {self.goal_tolerance:g}); the "
            f"potential does not pull it off (a disturbance, or a goal the stops forbid?)"
        )
