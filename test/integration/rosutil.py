"""Helpers of the node integration tests: start the nodes, watch topics, call services.

Every process inherits the test run's isolated domain (conftest.py).  The Observer lives in
the test process with a private rclpy context spun by a background thread.
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

from procutil import python_process

REPO = Path(__file__).resolve().parents[2]
CONTROLLER_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "controller.yaml")
SIMULATOR_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "simulator.yaml")
START = (-math.pi / 2, 0.0, 0.5)


def ros_overrides(overrides: dict) -> list[str]:
    args = []
    for name, value in overrides.items():
        args += ["-p", f"{name}:={value}"]
    return args


def start_node(
    module: str, params_file: str, name: str, overrides: dict, ros_args=(), timeout=30.0
):
    """`python -m module --ros-args --params-file ... -p ... [ros_args]`, returned once it is
    ready; stopped (SIGINT, then SIGKILL) when it is not ready in `timeout` s, so a failed
    start leaves no node running (one left at SCHED_FIFO loaded the machine for the next tests)."""
    process = python_process(
        [
            "-m",
            module,
            "--ros-args",
            "--params-file",
            params_file,
            *ros_overrides(overrides),
            *ros_args,
        ],
        name=name,
    )
    try:
        process.wait_for_json(lambda r: r.get("event") == "ready", timeout=timeout)
    except BaseException:
        process.stop(timeout=5.0)
        raise
    return process


def start_simulator(name="simulator", ros_args=(), **overrides):
    return start_node("rhothetaphi_sim.simulator_node", SIMULATOR_YAML, name, overrides, ros_args)


def start_controller(name="controller", ros_args=(), **overrides):
    return start_node(
        "rhothetaphi_control.controller_node", CONTROLLER_YAML, name, overrides, ros_args
    )


def start_composed(
    params_files=(SIMULATOR_YAML, CONTROLLER_YAML),
    ros_args=(),
    argv0=None,
    names=("/simulator", "/controller"),
    **simulator_overrides,
):
    """The one-process mode (rhothetaphi_bringup.composed, or the executable `argv0`) with
    `--params-file` per file, ``-p simulator:NAME:=VALUE`` per override and `ros_args`;
    returned once both nodes (`names`) printed their ready lines."""
    from procutil import ManagedProcess

    args = ["--ros-args"]
    for params_file in params_files:
        args += ["--params-file", params_file]
    for name, value in simulator_overrides.items():
        args += ["-p", f"simulator:{name}:={value}"]
    args += list(ros_args)
    if argv0 is None:
        process = python_process(["-m", "rhothetaphi_bringup.composed", *args], name="composed")
    else:
        process = ManagedProcess([*argv0, *args], name="composed")
    try:
        for name in names:
            process.wait_for_json(
                lambda r, name=name: r.get("event") == "ready" and r.get("node") == name,
                timeout=30,
            )
    except BaseException:  # a failed start leaves no process running (start_node)
        process.stop(timeout=5.0)
        raise
    return process


def stop_cleanly(process, **kwargs) -> int:
    """Stop with SIGINT; assert exit code 0 and no traceback; return the code."""
    code = process.stop(**kwargs)
    output = "\n".join(process.lines)
    print(f"--- {process.name} (exit {code}) ---\n{process.output()}")  # shown on failure
    assert "Traceback" not in output, output[-3000:]
    assert code == 0, f"{process.name} exited {code}\n{process.output()}"
    return code


def final_statistics(process, timeout=60.0) -> dict:
    return process.wait_for_json(lambda r: r.get("event") == "stopped", timeout=timeout)


def node_statistics(process, node: str) -> dict | None:
    """The last statistics line `process` printed for `node` (a composed process prints one
    per node), or None."""
    return process.last_json(lambda r: r.get("event") == "stopped" and r.get("node") == node)


def lockstep_record(joint_states, period_ns: int = 2_000_000):
    """The states of a lockstep run as rows (position, velocity, effort), one per stamp in
    order; a state published again must equal its first copy and no stamp may be missing."""
    import numpy as np

    states = {}
    for stamp, position, velocity, effort in joint_states:
        record = np.array(position + velocity + effort)
        if stamp in states:
            np.testing.assert_array_equal(states[stamp], record)
        states[stamp] = record
    stamps = sorted(states)
    assert stamps == [period_ns * k for k in range(len(stamps))], "states missing"
    return np.array([states[s] for s in stamps])


def settled_at(goal_y, tolerance=1e-4):
    """A predicate on controller states: converged on the paper's goals with y1 = `goal_y`."""

    def predicate(stamp, msg):
        return (
            msg.converged
            and abs(msg.y[0] - goal_y) < tolerance
            and abs(msg.z[0] - math.pi / 4) < tolerance
            and abs(msg.z[1] - 0.634) < tolerance
        )

    return predicate


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class TestNode:
    """A node of the test process in a private rclpy context, spun by a background thread
    (start_spinning once its entities exist; close when done)."""

    def __init__(self, name: str):
        import rclpy
        import rclpy.executors

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context, start_parameter_services=False)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def start_spinning(self):
        self._running = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while self._running:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self._running = False
        self._thread.join(timeout=2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


class Observer(TestNode):
    """Records /joint_states and /controller/state; optional rogue command publisher."""

    def __init__(self, rogue_period: float | None = None):
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from rhothetaphi_msgs.msg import ControllerState

        super().__init__("test_observer")
        deep = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=5000, reliability=ReliabilityPolicy.RELIABLE
        )
        self.lock = threading.Lock()
        self.joint_states: list = []  # (stamp_ns, position, velocity, effort)
        self.controller_states: list = []  # (stamp_ns, message)
        self.node.create_subscription(JointState, "/joint_states", self._on_joint_state, deep)
        self.node.create_subscription(
            ControllerState, "/controller/state", self._on_controller_state, deep
        )
        from rclpy.qos import DurabilityPolicy

        from rhothetaphi_msgs.msg import SimulatorStatus

        latched = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.statuses: list = []  # (stamp_ns, braked, event)
        self.node.create_subscription(
            SimulatorStatus, "/simulator/status", self._on_status, latched
        )
        self.rogue_sent = 0
        if rogue_period:
            self._rogue = self.node.create_publisher(
                Float64MultiArray, "/effort_controller/commands", 10
            )
            self._rogue_msg = Float64MultiArray()
            self.node.create_timer(rogue_period, self._send_rogue)
        self.start_spinning()

    def _on_joint_state(self, msg):
        record = (stamp_ns(msg.header), tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))
        with self.lock:
            self.joint_states.append(record)

    def _on_controller_state(self, msg):
        with self.lock:
            self.controller_states.append((stamp_ns(msg.header), msg))

    def _on_status(self, msg):
        with self.lock:
            self.statuses.append((stamp_ns(msg.header), msg.braked, msg.event))

    def _send_rogue(self):
        bad = ([float("nan"), 0.0, 0.0], [1.0, 2.0], [0.0, float("inf"), 1.0, 5.0])
        self._rogue_msg.data = bad[self.rogue_sent % len(bad)]
        self._rogue.publish(self._rogue_msg)
        self.rogue_sent += 1

    def wait_connected(self, publishers: dict, subscribers: dict, timeout=20.0):
        """Until each topic has at least the given number of publishers / subscribers."""
        deadline = time.monotonic() + timeout
        while True:
            ok = all(self.node.count_publishers(t) >= n for t, n in publishers.items()) and all(
                self.node.count_subscribers(t) >= n for t, n in subscribers.items()
            )
            if ok:
                time.sleep(0.3)  # endpoint matching completes shortly after discovery
                return
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"not connected within {timeout} s: publishers {publishers}, "
                    f"subscribers {subscribers}"
                )
            time.sleep(0.05)

    def wait_for(self, predicate, timeout: float, what: str):
        """First controller state (stamp_ns, msg) after the call that satisfies predicate."""
        deadline = time.monotonic() + timeout
        seen = len(self.controller_states)
        while time.monotonic() < deadline:
            with self.lock:
                fresh = self.controller_states[seen:]
                seen += len(fresh)
            for stamp, msg in fresh:
                if predicate(stamp, msg):
                    return stamp, msg
            time.sleep(0.02)
        last = self.controller_states[-1] if self.controller_states else None
        raise TimeoutError(f"{what}: not within {timeout} s; last controller state {last}")

    def wait_for_joint_state(
        self, predicate, timeout: float, what: str, from_start=False, since: int | None = None
    ):
        """First joint state record after the call (or ever, or from record index `since`,
        taken before an action whose effect may arrive before the action returns) that
        satisfies predicate."""
        deadline = time.monotonic() + timeout
        seen = 0 if from_start else len(self.joint_states) if since is None else since
        while time.monotonic() < deadline:
            with self.lock:
                fresh = self.joint_states[seen:]
                seen += len(fresh)
            for record in fresh:
                if predicate(record):
                    return record
            time.sleep(0.02)
        last = self.joint_states[-1] if self.joint_states else None
        raise TimeoutError(f"{what}: not within {timeout} s; last joint state {last}")

    def call(self, service_type, service: str, request, timeout=10.0, resend_after=None):
        """Call `service` from this node (already discovered: no start-up cost); the response,
        or None when none came within `timeout` after the service was found.  `resend_after`:
        an unanswered request is sent again from a new client after so many s (idempotent
        requests only: param_set's RESEND_AFTER says why)."""
        deadline = time.monotonic() + timeout
        while True:
            client = self.node.create_client(service_type, service)
            if not client.wait_for_service(timeout_sec=max(deadline - time.monotonic(), 0.0)):
                raise TimeoutError(f"no service {service}")
            future = client.call_async(request)
            resend = deadline if resend_after is None else time.monotonic() + resend_after
            while not future.done() and time.monotonic() < min(deadline, resend):
                time.sleep(0.01)
            if future.done() or time.monotonic() >= deadline:
                return future.result()
            self.node.destroy_client(client)

    def call_trigger(self, service: str, timeout=10.0):
        from std_srvs.srv import Trigger

        return self.call(Trigger, service, Trigger.Request(), timeout)

    def set_parameter(self, node_name: str, name: str, value, timeout=10.0):
        """SetParameters on `node_name` from this node: (result or None, seconds it took)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        from rhothetaphi_bringup.param_set import RESEND_AFTER

        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()]
        )
        client_ready = self.call  # the service is looked up first, then timed
        started = time.monotonic()
        response = client_ready(
            SetParameters, f"{node_name}/set_parameters", request, timeout, RESEND_AFTER
        )
        return (response.results[0] if response else None), time.monotonic() - started


def set_parameters(node_name: str, **values):
    """param_set's Outcome (successful, message) for name=value texts, the `ros2 param set` way."""
    from rhothetaphi_bringup.param_set import set_parameters as param_set

    return param_set(node_name, [(name, str(value)) for name, value in values.items()], timeout=10)


def release_lockstep_and_wait_for_end(observer, simulator, duration: float) -> dict:
    """Release a simulator started with hold_at:=0 and duration:=`duration`, once the loop is
    connected; wait for its last state and its statistics (returned)."""
    observer.wait_connected(
        publishers={"/joint_states": 1, "/controller/state": 1},
        subscribers={"/joint_states": 2, "/effort_controller/commands": 1},
    )
    assert set_parameters("/simulator", hold_at="-1.0").successful
    statistics = final_statistics(simulator, timeout=90)
    last = round(duration * 1e9)
    observer.wait_for_joint_state(
        lambda record: record[0] == last, timeout=30, what="the final state", from_start=True
    )
    return statistics


def lockstep_run_under_flood(observer, simulator_process, final, duration: float):
    """A lockstep run (simulator held at 0, `duration`) while flood.py floods the command
    topic: once the flood reaches the simulator (its first rejection is logged at once), time
    a parameter change on /simulator, release the run, wait for its end (`final()` returns
    the simulator's statistics) and its last state.  Returns (statistics, seconds the
    parameter service took to answer, the flood's output)."""
    flood = python_process([str(Path(__file__).with_name("flood.py")), "20"], name="flood")
    try:
        flood.wait_for_line(lambda line: line == "flooding", timeout=30)
        observer.wait_connected(
            publishers={"/joint_states": 1, "/controller/state": 1},
            subscribers={"/joint_states": 2, "/effort_controller/commands": 1},
        )
        simulator_process.wait_for_line(lambda line: "rejected command on" in line, timeout=30)
        time.sleep(0.5)
        result, answered_in = observer.set_parameter("/simulator", "hold_at", 1.0)
        assert result is not None and result.successful, (result, answered_in)
        assert set_parameters("/simulator", hold_at="-1.0").successful
        statistics = final()
        observer.wait_for_joint_state(
            lambda r: r[0] == round(duration * 1e9),
            timeout=30,
            what="the final state",
            from_start=True,
        )
    finally:
        flood.stop()
    return statistics, answered_in, flood.output()


class CommandRelay(TestNode):
    """Forwards commands from `source` to /effort_controller/commands, dropping the first
    command whose answer tag names a stamp in `drop_stamps_ns` (a lost answer, on purpose)."""

    def __init__(self, source: str, drop_stamps_ns=()):
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rhothetaphi_ros.command_tag import command_answer_tag
        from std_msgs.msg import Float64MultiArray

        super().__init__("test_relay")
        self._tag = command_answer_tag
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE
        )
        self.to_drop = set(drop_stamps_ns)
        self.dropped: list[int] = []
        self.forwarded = 0
        self.pub = self.node.create_publisher(Float64MultiArray, "/effort_controller/commands", qos)
        self.node.create_subscription(Float64MultiArray, source, self._on_command, qos)
        self.start_spinning()

    def _on_command(self, msg):
        tag = self._tag(msg.layout)
        if tag in self.to_drop:
            self.to_drop.discard(tag)
            self.dropped.append(tag)
            return
        self.pub.publish(msg)
        self.forwarded += 1


def parameter_file(path, source: str, node: str, **changes) -> str:
    """A copy of the parameter file `source` with `changes` in node's ros__parameters (e.g. a
    robot_description URDF text, which `-p` cannot carry: rcl parses it as YAML)."""
    import yaml

    data = yaml.safe_load(Path(source).read_text())
    data[node]["ros__parameters"].update(changes)
    Path(path).write_text(yaml.safe_dump(data))
    return str(path)
