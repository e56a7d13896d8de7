"""``simulator``: the RHOTHETAPHI plant as a ROS 2 node (ros2_control effort-interface style).

    simulator --ros-args --params-file config/simulator.yaml [-p mode:=lockstep]

Publishes sensor_msgs/JointState on /joint_states (positions, velocities, and the effort
applied over the last step; stamped with simulation time) and rosgraph_msgs/Clock on /clock
every publish period; applies std_msgs/Float64MultiArray commands from
/effort_controller/commands (description joint order) with zero-order hold; ~/reset
(std_srvs/Trigger) returns to the initial state.  From the start and after a reset the
plant is braked until the first valid command (brake_until_commanded; ~/status event
``awaiting_command``).

- realtime: the wall clock paces the integration; a command is applied from the step in
  which it arrives (whole dt steps); no valid command for command_timeout ->
  command_timeout_action (default ``brake``: the joints are held where they are, at rest, as a
  real arm's protective stop) and a warning, until a valid command arrives.  Every change of
  the brake is published as rhothetaphi_msgs/SimulatorStatus on ~/status (transient local).
- lockstep: after publishing a state the simulator waits for the command answering it
  (rhothetaphi_ros/command_tag.py), then integrates one publish period and publishes
  the next state, so a run does not depend on the machine's load.  With publish_rate ==
  control_rate it reproduces the offline closed loop (rhothetaphi_bringup.offline) bit for
  bit.

Commands with the wrong length or a non-finite value are rejected, counted, logged (throttled)
and never integrated.  stdout gets one JSON line when ready and one with the run's statistics
at exit (SIGINT/SIGTERM or `duration` reached; exit code 0).  The logic is in parameters.py,
plant_model.py, plant.py and timing.py (ROS-free).
"""

from __future__ import annotations

import sys
import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rhothetaphi_ros.age_log import AgeLog
from rhothetaphi_ros.command_tag import INVALID_TAG, command_answer_tag
from rhothetaphi_ros.node_runtime import Throttle, flush_publishers, run_node, start_node
from rhothetaphi_ros.ros_parameters import (
    GraphWatch,
    declare,
    guard_parameter_services,
    on_set_parameters,
    publisher_names,
    warn_undeclared_overrides,
)
from rhothetaphi_ros.topics import CLOCK_TOPIC, COMMAND_TOPIC
from rhothetaphi_ros.topics import JOINT_STATE_TOPIC as STATE_TOPIC
from rhothetaphi_ros.topics import SIMULATOR_STATUS_PRIVATE as STATUS_TOPIC
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from rhothetaphi_msgs.msg import SimulatorStatus
from rhothetaphi_sim.parameters import (
    SIMULATOR_PARAMETERS,
    SimulatorSettings,
)
from rhothetaphi_sim.plant import CommandRejectedError, Plant, validate_command
from rhothetaphi_sim.plant_model import load_plant_backend
from rhothetaphi_sim.timing import (
    CommandWatchdog,
    LatencyLog,
    LockstepGate,
    RealtimeSchedule,
    is_held,
)

#: The status event of the start-up hold (brake_until_commanded): braked from the start or a
#: reset until the first valid command, told apart from a lost-command "brake".
AWAITING_COMMAND = "awaiting_command"
#: Longest a loop iteration sleeps, s (bounds the reaction to a stop request).
MAX_WAIT = 0.05
LOG_THROTTLE = 1.0  # s
NO_DATA_HINT = 5.0  # s between "nothing received yet" warnings
COMMANDERS_CHECK = 0.5  # s between counts of the command topic's publishers
#: Lockstep: valid commands per COMMANDERS_CHECK that answer no state (besides one per resend)
#: before several publishers count as several commanders (a late answer, a reset in flight).
LOCKSTEP_SPARE_ANSWERS = 2
PUBLISHER_DEPTH = 1000  # messages (2 s at 500 Hz)
#: A command answering a state older than this many publish periods: the loop falls behind.
LATE_ANSWER_PERIODS = 2.0

#: Publishers are reliable with a deep history, so a reliable subscriber that lags (a recorder
#: while lockstep runs flat out) still gets every message; see docs/NODES.md.
PUBLISHER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=PUBLISHER_DEPTH, reliability=ReliabilityPolicy.RELIABLE
)
#: The status topic keeps its history for late subscribers (a recorder started later).
STATUS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=PUBLISHER_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


#: Command subscription queue: keep-last counts across every publisher of the topic.
COMMAND_QUEUE_DEPTH = 100


def loop_qos(choice: str) -> QoSProfile:
    """The command subscription QoS: best effort or reliable, keep last COMMAND_QUEUE_DEPTH.

    A deep queue rather than 1: keep-last counts across every publisher of the topic, so a
    burst from a second (e.g. rogue) publisher could displace the controller's answer.
    Stale commands in the queue are applied and superseded at once; a lost lockstep answer is
    recovered by publishing the state again (lockstep_resend_period).
    """
    reliability = (
        ReliabilityPolicy.RELIABLE if choice == "reliable" else ReliabilityPolicy.BEST_EFFORT
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=COMMAND_QUEUE_DEPTH, reliability=reliability
    )


class SimulatorNode(Node):
    """Thin ROS shell around simulation.Plant (see the module docstring)."""

    def __init__(self):
        super().__init__("simulator")
        self.values = values = declare(self, SIMULATOR_PARAMETERS)
        self.model, robot = load_plant_backend(
            values["robot_description_file"],
            values["plant_model"],
            values["robot_description"],
            mujoco_scene=values["mujoco_scene"],
            model_backend=values["model_backend"],
        )
        self.settings = settings = SimulatorSettings.from_dict(robot, values)
        self.robot = robot
        self.plant = Plant(robot, settings)
        self.plant.on_fault = self._on_plant_fault
        self.lockstep = settings.mode == "lockstep"
        self.watchdog = CommandWatchdog(settings.command_timeout)
        self.gate = LockstepGate(settings.lockstep_resend_period)
        self.latency = LatencyLog()
        self.command_age = AgeLog()
        self.timeout_action = settings.command_timeout_action
        self.brakes = 0
        #: simulation time of the first valid command that ended the start-up hold
        self.start_hold_end: float | None = None
        self.schedule: RealtimeSchedule | None = None
        self.stop_requested = False
        self.hold_at = settings.hold_at
        self.pending = True  # the plant's current state has not been published yet
        self.first_publish: float | None = None
        self.next_hint = time.monotonic() + NO_DATA_HINT
        self.next_commanders_check = 0.0
        self.commanders = 0  # publishers of the command topic at the last check
        self.seen_stale = self.seen_resends = 0  # the lockstep gate's counts at the last check
        self.refusing = False  # more than one commander seen: commands refused (brake)
        self.graph_watch = None  # namesakes and a second /joint_states publisher (in the loop)
        self.throttles = {
            kind: Throttle(period)
            for kind, period in (
                ("rejected", LOG_THROTTLE),
                ("fault", LOG_THROTTLE),
                ("invalid_tag", LOG_THROTTLE),
                ("late", 5.0),
                ("foreign", 5.0),
                ("commanders", 5.0),
            )
        }
        self.last_publish: float | None = None
        self.counts = {
            "published": 0,
            "accepted": 0,
            "wrong_length": 0,
            "non_finite": 0,
            "late_answers": 0,
            "invalid_tag": 0,
            "foreign_answers": 0,  # commands answering states this simulator never published
            "multiple_commanders": 0,  # commands refused while several nodes published them
        }

        self.state_msg = JointState()
        self.state_msg.name = list(robot.joint_names)
        self.clock_msg = Clock()
        self.state_pub = self.create_publisher(JointState, STATE_TOPIC, PUBLISHER_QOS)
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, PUBLISHER_QOS)
        self.status_pub = self.create_publisher(SimulatorStatus, STATUS_TOPIC, STATUS_QOS)
        self.status_msg = SimulatorStatus()
        if self.plant.awaiting_command:
            self.publish_status(AWAITING_COMMAND)
            self.get_logger().info(
                f"braked until the first valid command on {COMMAND_TOPIC} (brake_until_commanded)"
            )
        # Lockstep runs on the wait-set executor, which hands over each command's message info
        # (its DDS source timestamp: command_age); the EventsExecutor cannot (run_node fair).
        on_command = (
            (lambda msg, info: self._on_command(msg, info))
            if self.lockstep
            else (lambda msg: self._on_command(msg, None))
        )
        self.command_sub = self.create_subscription(
            Float64MultiArray, COMMAND_TOPIC, on_command, loop_qos(settings.loop_qos)
        )
        self.create_service(Trigger, "~/reset", self._on_reset)
        on_set_parameters(self, self._prepare_parameters)
        guard_parameter_services(self)  # a malformed request is answered, never fatal
        warn_undeclared_overrides(self)

    # ---- publishing ------------------------------------------------------------------------

    def publish_state(self) -> None:
        stamp_ns = self.plant.time_ns
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        self.clock_msg.clock.sec, self.clock_msg.clock.nanosec = sec, nanosec
        self.clock_pub.publish(self.clock_msg)
        msg = self.state_msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.position = self.plant.q.tolist()
        msg.velocity = self.plant.qd.tolist()
        msg.effort = self.plant.applied_effort.tolist()
        self.state_pub.publish(msg)
        now = time.monotonic()
        if self.first_publish is None:
            self.first_publish = now
        self.last_publish = now
        self.latency.published(stamp_ns, now)
        if self.lockstep:
            self.gate.published(stamp_ns, now)
        self.counts["published"] += 1
        if self.settings.duration and self.plant.time >= self.settings.duration - 1e-12:
            self.stop_requested = True

    # ---- callbacks ---------------------------------------------------------------------------

    def publish_status(self, event: str) -> None:
        msg = self.status_msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(self.plant.time_ns, 1_000_000_000)
        msg.braked = bool(self.plant.braked)
        msg.event = event
        self.status_pub.publish(msg)

    def _on_plant_fault(self, reason: str) -> None:
        self.publish_status("fault")
        if self.throttles["fault"]():
            self.get_logger().error(f"plant: {reason} (the command came from {COMMAND_TOPIC})")

    def _on_command(self, msg: Float64MultiArray, info) -> None:
        """A command, with its message info in lockstep (None in realtime)."""
        now = time.monotonic()
        try:
            command = validate_command(msg.data, self.robot.n)
        except CommandRejectedError as rejected:
            self.counts[rejected.kind] += 1
            if self.throttles["rejected"]():
                self.get_logger().warning(
                    f"rejected command on {COMMAND_TOPIC}: {rejected} "
                    f"({self.counts['wrong_length']} wrong length, "
                    f"{self.counts['non_finite']} non-finite so far); not integrated"
                )
            return
        if info is not None:  # one-way age: the command's publication -> the plant has it
            self.command_age.add(time.time_ns() - info["source_timestamp"])
        tag = command_answer_tag(msg.layout)
        if tag == INVALID_TAG:  # lockstep: stale, never the answer; realtime: tags unused
            self.counts["invalid_tag"] += 1
            if self.throttles["invalid_tag"]():
                self.get_logger().warning(
                    f"command on {COMMAND_TOPIC} has a malformed answer tag "
                    f"{msg.layout.dim[0].label[:40]!r} ({self.counts['invalid_tag']} so far)"
                )
        if self.refusing:  # several commanders: none is obeyed (the watchdog brakes)
            self.counts["multiple_commanders"] += 1
            return
        if tag != INVALID_TAG and self.latency.never_published(tag):
            self._foreign_answer(tag)
            return  # the answer to another simulator's state is not ours to integrate
        self.counts["accepted"] += 1
        age = self.latency.answered(tag, now)
        if (
            age is not None
            and not self.lockstep  # lockstep waits for the answer: late costs only speed
            and age > LATE_ANSWER_PERIODS * self.settings.publish_period
        ):
            self.counts["late_answers"] += 1
            if self.throttles["late"]():
                self.get_logger().warning(
                    f"falling behind: a command answered a state published {age * 1e3:.1f} ms "
                    f"earlier (> {LATE_ANSWER_PERIODS:g} publish periods; "
                    f"{self.counts['late_answers']} so far): {self._late_cause()}"
                )
        resumed = self.watchdog.command_arrived(now)
        if self.lockstep:
            if self.gate.offer(tag):
                was_braked = self.plant.braked  # start-up hold or plant fault: released
                self.hold(command)
                if was_braked:
                    self.publish_status("release")
                self.plant.advance(self.settings.steps_per_publish)
                self.pending = True
                self.publish_unless_held()
            return
        # Realtime: the old command holds up to the step in which this one arrived (none
        # while paused).
        if not self.pending:
            self.plant.advance(self.schedule.step_target(now, self.plant.steps) - self.plant.steps)
        was_braked = self.plant.braked
        self.hold(command)
        if resumed:
            self.get_logger().info(
                f"commands resumed on {COMMAND_TOPIC}" + (": brake released" if was_braked else "")
            )
        if was_braked or resumed:
            self.publish_status("release" if was_braked else "resume")

    def hold(self, command) -> None:
        """Apply a valid command (zero-order hold); the first one ends the start-up hold."""
        if self.plant.awaiting_command:
            if self.start_hold_end is None:
                self.start_hold_end = self.plant.time
            self.get_logger().info(
                f"first valid command on {COMMAND_TOPIC} at t = {self.plant.time:.3f} s: "
                f"the start-up hold is released"
            )
        self.plant.hold(command)

    def _on_reset(self, request, response):
        was_braked = self.plant.braked
        self.plant.reset()
        if self.plant.awaiting_command:
            self.publish_status(AWAITING_COMMAND)
        elif was_braked:
            self.publish_status("reset")
        if self.lockstep:
            # One period passes without physics, so no answer to the old state can match.
            self.plant.steps += self.settings.steps_per_publish
            self.pending = True
            self.publish_unless_held()
        elif self.schedule is not None:
            self.schedule.rebase(self.plant.steps)
        response.success = True
        response.message = (
            f"reset to the initial state {self.plant.q.tolist()} at t = {self.plant.time:.6f} s"
        )
        self.get_logger().info(response.message)
        return response

    def _prepare_parameters(self, changes: dict):
        """All or nothing (ros_parameters.on_set_parameters): the set merged into the values in
        force and validated as a whole by SimulatorSettings.from_dict (it raises naming the
        field); the returned commit puts the new settings and what follows from them in force."""
        values = {**self.values, **changes}
        settings = SimulatorSettings.from_dict(self.robot, values)

        def commit():
            self.values, self.settings = values, settings
            self.timeout_action = settings.command_timeout_action
            self.watchdog.timeout = settings.command_timeout
            self.hold_at = settings.hold_at

        return commit

    def _late_cause(self) -> str:
        """Why answers come late: another simulator when the graph shows a second publisher
        of the states (its states are answered, ours wait), else the machine's load."""
        publishers = self.count_publishers(STATE_TOPIC)
        if publishers > 1:
            return f"another simulator on this domain? ({publishers} publishers of {STATE_TOPIC})"
        return "CPU load? see the nodes' scheduling"

    def _foreign_answer(self, tag: int) -> None:
        """A command answering a state stamped after our latest one: never ours (issue 19)."""
        self.counts["foreign_answers"] += 1
        if self.throttles["foreign"]():
            latest = self.latency.latest
            ours = "none yet" if latest is None else f"t = {latest * 1e-9:.6f} s"
            self.get_logger().warning(
                f"a command on {COMMAND_TOPIC} answers a state this simulator never published "
                f"(t = {tag * 1e-9:.6f} s; its latest: {ours}): another simulator on this "
                f"domain? ({self.count_publishers(STATE_TOPIC)} publishers of {STATE_TOPIC}, "
                f"{self.counts['foreign_answers']} such commands so far, not integrated)"
            )

    def held(self) -> bool:
        return is_held(self.hold_at, self.plant.time, self.settings.dt)

    def publish_unless_held(self) -> bool:
        """Publish the pending state unless paused; True if published."""
        if self.pending and not self.held():
            self.pending = False
            self.publish_state()
            return True
        return False

    # ---- loops -------------------------------------------------------------------------------

    def hint_if_no_commands(self, now: float) -> None:
        """Until the first valid command: say every NO_DATA_HINT s what the graph shows."""
        if self.counts["accepted"] or now < self.next_hint:
            return
        self.next_hint = now + NO_DATA_HINT
        self.get_logger().warning(
            f"no valid command received yet on {COMMAND_TOPIC} "
            f"({self.count_publishers(COMMAND_TOPIC)} publishers, "
            f"{self.count_subscribers(STATE_TOPIC)} subscribers of {STATE_TOPIC} seen)"
        )

    def check_commanders(self, now: float) -> None:
        """Every COMMANDERS_CHECK s: how many publishers the command topic has.  More than
        one: warn (throttled, naming them) and, with multiple_commanders 'brake', refuse every
        command until one remains (status event 'multiple_commanders'): in realtime the
        command_timeout brake then holds the arm; lockstep takes no step (it cannot brake a
        step it has not taken) and, once one remains, publishes the awaited state again.

        Lockstep refuses only on evidence of a second commander: more than
        LOCKSTEP_SPARE_ANSWERS valid commands since the last check that were not the answer
        to a state (stale), besides one per resend; a publisher of rejected commands only (a
        flood) answers nothing, so the run stays bit for bit the same."""
        if self.graph_watch is None:  # from the first check: the loop has started
            self.graph_watch = GraphWatch(self, STATE_TOPIC)
        self.graph_watch.check(now)
        if now < self.next_commanders_check:
            return
        self.next_commanders_check = now + COMMANDERS_CHECK
        count = self.count_publishers(COMMAND_TOPIC)
        several = count > 1
        extra = (self.gate.stale - self.seen_stale) - (self.gate.resends - self.seen_resends)
        self.seen_stale, self.seen_resends = self.gate.stale, self.gate.resends
        answering = not self.lockstep or self.refusing or extra > LOCKSTEP_SPARE_ANSWERS
        brake = several and answering and self.settings.multiple_commanders == "brake"
        if several and (self.throttles["commanders"]() or brake != self.refusing):
            names = publisher_names(self, COMMAND_TOPIC)
            if not answering:
                action = "watching: none of the others' commands was valid beside the answers"
            elif not brake:
                action = "warning only (multiple_commanders 'warn': the first answer is taken)"
            elif self.lockstep:
                action = "stepping stopped until one remains (no command integrated)"
            else:
                action = "every command refused until one remains (the brake holds the arm)"
            self.get_logger().warning(
                f"{count} nodes publish on {COMMAND_TOPIC} ({', '.join(names)}): one commander "
                f"expected; {action}"
            )
        elif not several and self.commanders > 1:
            self.get_logger().info(f"one publisher on {COMMAND_TOPIC} again: commands obeyed")
        self.commanders = count
        if brake and not self.refusing:
            self.publish_status("multiple_commanders")
        elif self.refusing and not brake and self.lockstep:
            self.publish_status("resume")
            if not self.pending and self.gate.awaiting is not None:  # its answer was refused
                self.counts["published"] -= 1  # a repeat, not a new state
                self.publish_state()
        self.refusing = brake

    def check_watchdog(self, now: float) -> None:
        if self.watchdog.check(now):
            self.plant.advance(self.schedule.step_target(now, self.plant.steps) - self.plant.steps)
            action = self.timeout_action
            self.plant.command_lost(action)
            if action == "brake":
                self.brakes += 1
            self.publish_status(action)
            what = {
                "brake": "brake engaged: joints held at rest",
                "zero_effort": "applying zero effort (the arm falls under gravity)",
                "hold_last": "holding the last command",
            }[action]
            self.get_logger().warning(
                f"no valid command on {COMMAND_TOPIC} for {self.watchdog.timeout * 1e3:.0f} ms "
                f"at t = {self.plant.time:.3f} s: {what} until a valid command arrives"
            )

    def run(self, executor) -> None:
        if self.lockstep:
            self._run_lockstep(executor)
        else:
            self._run_realtime(executor)

    def _run_realtime(self, executor) -> None:
        self.schedule = schedule = RealtimeSchedule(
            self.settings.dt, self.settings.steps_per_publish, time.monotonic()
        )
        while not self.stop_requested:
            now = time.monotonic()
            if self.pending:
                if self.held():
                    executor.spin_once(timeout_sec=MAX_WAIT)
                    continue
                # Start, or end of a pause: the wall clock restarts from the plant's time.
                schedule.rebase(self.plant.steps, now)
                self.next_hint = now + NO_DATA_HINT
                if self.watchdog.last_command is not None:
                    self.watchdog.last_command = now
                self.publish_unless_held()
                continue
            target = schedule.tick(now, self.plant.steps)
            if target is not None:
                self.plant.advance(target - self.plant.steps)
                self.pending = True
                self.publish_unless_held()
                continue
            self.check_watchdog(now)
            self.check_commanders(now)
            self.hint_if_no_commands(now)
            executor.spin_once(timeout_sec=min(max(schedule.deadline() - now, 0.0), MAX_WAIT))

    def _run_lockstep(self, executor) -> None:
        while not self.stop_requested:
            self.publish_unless_held()
            executor.spin_once(timeout_sec=MAX_WAIT)
            self.check_commanders(time.monotonic())
            if (
                not self.stop_requested
                and not self.pending
                and not self.refusing  # check_commanders publishes it again once one remains
                and self.gate.resend_due(time.monotonic())
            ):
                self.get_logger().warning(
                    f"lockstep: no command answering t = {self.plant.time:.6f} s within "
                    f"{self.gate.resend_period} s; publishing that state again "
                    f"({self.count_subscribers(STATE_TOPIC)} subscribers of {STATE_TOPIC}, "
                    f"{self.count_publishers(COMMAND_TOPIC)} publishers of {COMMAND_TOPIC})",
                    throttle_duration_sec=5.0,
                )
                self.counts["published"] -= 1  # a repeat, not a new state
                self.publish_state()

    def take_commands_without_info(self) -> None:
        """Lockstep on an executor that cannot hand over message info (the EventsExecutor):
        the command callback gets none, so command_age stays empty."""
        self.command_sub.callback = lambda msg: self._on_command(msg, None)

    def loop_priority(self) -> int:
        """The SCHED_FIFO priority the loop runs at: realtime_priority in realtime mode, else 0.

        Lockstep does not depend on timing, and it runs flat out: under SCHED_FIFO its loop
        would leave the rest of the machine (a recorder, a test) only the kernel's 5 %."""
        return self.settings.realtime_priority if not self.lockstep else 0

    def ready(self) -> dict:
        """What the ready line says of this node (run_node adds scheduling and memory)."""
        return {
            "mode": self.settings.mode,
            "publish_rate": self.settings.publish_rate,
            "dt": self.settings.dt,
            "joint_names": list(self.robot.joint_names),
            "model": self.model,  # the plant's engine (plant_model, model_backend)
        }

    def flush_publishers(self) -> None:
        """Let reliable subscribers (e.g. a recorder) receive the last messages before exit."""
        flush_publishers((self.state_pub, self.clock_pub, self.status_pub))

    def statistics(self) -> dict:
        stats = {
            "event": "stopped",
            "mode": self.settings.mode,
            "sim_time": self.plant.time,
            **self.counts,
            "stale": self.gate.stale,
            "resends": self.gate.resends,
            "timeouts": self.watchdog.timeouts,
            "brakes": self.brakes,
            "held_until": self.start_hold_end
            if self.plant.settings.brake_until_commanded
            else None,
            "plant_faults": self.plant.faults,
            "latency": self.latency.summary(),
            "command_age": self.command_age.summary(),
            "wall_time": (
                self.last_publish - self.first_publish if self.first_publish is not None else 0.0
            ),
            "q": self.plant.q.tolist(),
            "qd": self.plant.qd.tolist(),
        }
        if self.schedule is not None:
            stats.update(
                ticks=self.schedule.ticks,
                missed=self.schedule.missed,
                late=self.schedule.late,
                slips=self.schedule.slips,
            )
        return stats


def main(args=None) -> int:
    node = start_node(SimulatorNode, "simulator", args)
    if node is None:
        return 2

    return run_node(
        node,
        node.loop_priority(),
        node.ready(),
        memory_lock=node.settings.lock_memory,
        # Anyone may publish on the command topic: in lockstep a flood of (rejected) commands
        # must not crowd out the parameter and reset services the run is driven by
        # (node_runtime.make_executor).  Realtime keeps the EventsExecutor: the wait-set one
        # doubled the simulator's CPU (28 -> 58 % of a core at 500 Hz, 10-minute soak) and
        # raised the round trip's p99 from 1.04 to 1.57 ms; a flood there brakes the plant.
        fair=node.lockstep,
    )


if __name__ == "__main__":
    sys.exit(main())
