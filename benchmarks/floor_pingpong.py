"""The floor of the loop: a bare rclpy ping-pong with the nodes' messages, QoS and executor.

    python benchmarks/floor_pingpong.py ping --rate 1000 [--qos best_effort] [--priority 50]
    python benchmarks/floor_pingpong.py pong [--qos best_effort] [--priority 50]
    python benchmarks/floor_pingpong.py ping --lockstep     (next state on each answer)
    python benchmarks/floor_pingpong.py both --rate 2000    (ping and pong in one process, on
                                                             one executor: the floor of the
                                                             composed mode)
    python benchmarks/floor_pingpong.py sink                (reader of both topics, for
                                                             loop_cost.py)

Two small processes and nothing else: no control law, no validation, no name matching, no
/clock, no ControllerState.  What they share with the simulator and the controller:

- messages: sensor_msgs/JointState with 3 names, positions, velocities and efforts (ping ->
  pong on /joint_states), std_msgs/Float64MultiArray with 3 values and one layout dimension
  labelled with the answered stamp, ``answers:<sec>.<nanosec>`` (pong -> ping on
  /effort_controller/commands);
- QoS: publishers reliable keep last 1000; the pong's subscription keep last 1 and the ping's
  keep last 100, best effort or reliable (`loop_qos` of controller_node / simulator_node);
- executor, scheduling and process set-up: node_runtime.run_node (EventsExecutor driven by
  spin_once with a finite timeout, mlockall, SCHED_FIFO `--priority` on every thread, gc
  frozen), the same function both nodes run;
- the ping's loop is the realtime simulator's without the plant: RealtimeSchedule (dt 1 ms,
  or one period above 1 kHz, as the simulator's dt must be) decides the publish ticks and
  counts missed and late ones, spin_once sleeps until the next tick, and LatencyLog measures
  publish -> answer arrival, so the floor's round trip, missed and late ticks are counted
  exactly as the simulator counts them.

The ping waits for the pong, lets discovery settle for 1 s, prints {"event": "measuring"} and
from then on runs its schedule until SIGINT; both print their statistics as one JSON line at
exit (run_node), like the nodes, so bench_loop.py drives the floor as it drives the nodes.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rhothetaphi_ros.node_runtime import flush_publishers, run_node, run_nodes
from rhothetaphi_sim.timing import LatencyLog, RealtimeSchedule
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

STATE_TOPIC = "/joint_states"
COMMAND_TOPIC = "/effort_controller/commands"
JOINTS = ("alpha1", "alpha2", "x3")
DT = 0.001  # s, the simulator's dt: publish ticks are whole steps of it
MAX_WAIT = 0.05  # s, as the nodes
PUBLISHER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE
)


def subscription_qos(choice: str, depth: int) -> QoSProfile:
    reliability = (
        ReliabilityPolicy.RELIABLE if choice == "reliable" else ReliabilityPolicy.BEST_EFFORT
    )
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability)


class Pong(Node):
    """Answers every JointState with a Float64MultiArray tagged with its stamp."""

    def __init__(self, qos: str):
        super().__init__("floor_pong")
        self.stop_requested = False
        self.answered = 0
        self.command = Float64MultiArray()
        self.dim = MultiArrayDimension(label="", size=len(JOINTS), stride=len(JOINTS))
        self.command.layout.dim = [self.dim]
        self.pub = self.create_publisher(Float64MultiArray, COMMAND_TOPIC, PUBLISHER_QOS)
        self.create_subscription(JointState, STATE_TOPIC, self._on_state, subscription_qos(qos, 1))

    def _on_state(self, msg: JointState) -> None:
        stamp = msg.header.stamp
        self.dim.label = f"answers:{stamp.sec}.{stamp.nanosec:09d}"
        self.command.data = msg.position  # 3 doubles back, no arithmetic
        self.pub.publish(self.command)
        self.answered += 1

    def run(self, executor) -> None:
        while not self.stop_requested:
            executor.spin_once(timeout_sec=MAX_WAIT)

    def flush_publishers(self) -> None:
        flush_publishers((self.pub,))

    def statistics(self) -> dict:
        return {"event": "stopped", "states": self.answered}


class Sink(Node):
    """Subscribes to both loop topics and does nothing else: the remote matched reader that
    loop_cost.py gives the publishers it times (a publish to a matched reader in another
    process costs what it costs in the loop)."""

    def __init__(self, qos: str):
        super().__init__("floor_sink")
        self.stop_requested = False
        self.received = 0
        self.create_subscription(JointState, STATE_TOPIC, self._count, subscription_qos(qos, 1))
        self.create_subscription(
            Float64MultiArray, COMMAND_TOPIC, self._count, subscription_qos(qos, 100)
        )

    def _count(self, msg) -> None:
        self.received += 1

    def run(self, executor) -> None:
        while not self.stop_requested:
            executor.spin_once(timeout_sec=MAX_WAIT)

    def flush_publishers(self) -> None:
        pass

    def statistics(self) -> dict:
        return {"event": "stopped", "received": self.received}


class Ping(Node):
    """Publishes JointState on the realtime simulator's schedule; times the answers."""

    def __init__(self, rate: float, qos: str, lockstep: bool = False):
        super().__init__("floor_ping")
        self.dt = min(DT, 1.0 / rate)
        self.k = max(round(1.0 / (rate * self.dt)), 1)
        self.lockstep = lockstep
        self.stamp_ns = -1  # of the last state published
        self.resends = 0
        self.first_publish: float | None = None
        self.last_publish: float | None = None
        self.stop_requested = False
        self.steps = 0
        self.published = 0
        self.schedule: RealtimeSchedule | None = None
        self.latency = LatencyLog()
        self.state = JointState()
        self.state.name = list(JOINTS)
        self.q = [0.1, 0.2, 0.3]
        self.pub = self.create_publisher(JointState, STATE_TOPIC, PUBLISHER_QOS)
        self.create_subscription(
            Float64MultiArray, COMMAND_TOPIC, self._on_command, subscription_qos(qos, 100)
        )

    def _on_command(self, msg: Float64MultiArray) -> None:
        # "answers:<sec>.<9 digits>" without the dot is the stamp in ns.
        stamp_ns = int(msg.layout.dim[0].label[8:].replace(".", ""))
        self.latency.answered(stamp_ns, time.monotonic())
        if self.lockstep and stamp_ns == self.stamp_ns and not self.stop_requested:
            self.steps += self.k  # the answer to the last state: the next one at once
            self.publish()

    def publish(self) -> None:
        stamp_ns = round(self.steps * self.dt * 1e9)
        msg = self.state
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.position = self.q
        msg.velocity = self.q
        msg.effort = self.q
        self.pub.publish(msg)
        now = time.monotonic()
        self.latency.published(stamp_ns, now)
        self.stamp_ns = stamp_ns
        self.published += 1
        if self.first_publish is None:
            self.first_publish = now
        self.last_publish = now

    def _wait_for_pong(self, executor) -> None:
        while not self.stop_requested and (
            self.count_subscribers(STATE_TOPIC) < 1 or self.count_publishers(COMMAND_TOPIC) < 1
        ):
            executor.spin_once(timeout_sec=MAX_WAIT)
        settle = time.monotonic() + 1.0  # endpoint matching completes after discovery
        while not self.stop_requested and time.monotonic() < settle:
            executor.spin_once(timeout_sec=MAX_WAIT)

    def run(self, executor) -> None:
        self._wait_for_pong(executor)
        print(json.dumps({"event": "measuring"}), flush=True)
        if self.lockstep:
            self._run_lockstep(executor)
            return
        self.schedule = schedule = RealtimeSchedule(self.dt, self.k, time.monotonic())
        while not self.stop_requested:
            now = time.monotonic()
            target = schedule.tick(now, self.steps)
            if target is not None:
                self.steps = target
                self.publish()
                continue
            executor.spin_once(timeout_sec=min(max(schedule.deadline() - now, 0.0), MAX_WAIT))

    def _run_lockstep(self, executor) -> None:
        """Publish a state, wait for its answer, publish the next (the lockstep simulator's
        exchange); a state lost on a best-effort topic is published again after 50 ms."""
        self.publish()
        while not self.stop_requested:
            executor.spin_once(timeout_sec=MAX_WAIT)
            if time.monotonic() - self.last_publish > MAX_WAIT:
                self.resends += 1
                self.published -= 1
                self.publish()

    def flush_publishers(self) -> None:
        flush_publishers((self.pub,))

    def statistics(self) -> dict:
        s = self.schedule
        wall = (self.last_publish - self.first_publish) if self.first_publish else 0.0
        return {
            "event": "stopped",
            "mode": "lockstep" if self.lockstep else "realtime",
            "wall_time": wall,
            "resends": self.resends,
            "published": self.published,
            "latency": self.latency.summary(),
            "ticks": s.ticks if s else 0,
            "missed": s.missed if s else 0,
            "late": s.late if s else 0,
            "slips": s.slips if s else 0,
        }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("role", choices=["ping", "pong", "sink", "both"])
    parser.add_argument("--rate", type=float, default=1000.0, help="ping publish rate, Hz")
    parser.add_argument("--qos", choices=["best_effort", "reliable"], default="best_effort")
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority, 0 = normal")
    parser.add_argument(
        "--lockstep", action="store_true", help="ping: publish the next state on each answer"
    )
    args = parser.parse_args(argv)
    rclpy.init(args=[sys.argv[0]], signal_handler_options=SignalHandlerOptions.NO)
    ready = {"role": args.role, "rate": args.rate}
    if args.role == "both":  # the composed mode's floor: one process, one executor
        ping, pong = Ping(args.rate, args.qos, args.lockstep), Pong(args.qos)
        return run_nodes([(ping, ready), (pong, ready)], ping.run, args.priority)
    if args.role == "ping":
        node = Ping(args.rate, args.qos, args.lockstep)
    else:
        node = Pong(args.qos) if args.role == "pong" else Sink(args.qos)
    return run_node(node, args.priority, ready)


if __name__ == "__main__":
    sys.exit(main())
