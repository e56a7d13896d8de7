"""`demo`: the paper's experiment (section 5) over ROS 2, recorded, summarised and drawn.

    demo [--lockstep] [--duration 20] [--retarget-time 10] [--retarget-goal 0.6] [--out runs]

Starts the simulator, the controller and the recorder as separate processes (on the caller's
ROS domain; `make demo` gives it a domain of its own and localhost-only discovery), runs the
experiment for `--duration` s of simulation time, changes the goal Y^f live at
`--retarget-time` through the controller's parameter service (what `ros2 param set` does),
stops everything cleanly and writes `runs/<timestamp>/`: the rosbag2 bag (`bag/`),
`transient.png` and `summary.json`.

The simulator starts held (`hold_at` = 0: nothing is integrated or published) until every
subscriber is connected, so the bag holds the run from t = 0.  With `--lockstep` the simulator
advances only when the command answering its latest state has arrived, and holds again at the
re-targeting time while the goal is changed, so the whole run, re-targeting included, does not
depend on the machine's load.  In realtime mode the goal changes as soon as the demo sees a
state at or past the re-targeting time, as it would on a real robot.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

from rhothetaphi_ros.node_runtime import normal_scheduling, set_realtime_priority
from rhothetaphi_ros.processes import ManagedProcess
from rhothetaphi_ros.ros_domain import ensure_domain
from rhothetaphi_ros.topics import CLOCK_TOPIC, COMMAND_TOPIC
from rhothetaphi_ros.topics import CONTROLLER_STATE_TOPIC as STATE_TOPIC
from rhothetaphi_ros.topics import JOINT_STATE_TOPIC as JOINT_TOPIC
from rhothetaphi_ros.topics import SIMULATOR_STATUS_TOPIC as STATUS_TOPIC

RECORDED_TOPICS = (JOINT_TOPIC, COMMAND_TOPIC, STATE_TOPIC, CLOCK_TOPIC, STATUS_TOPIC)
SIMULATOR_NODE = "/simulator"
CONTROLLER_NODE = "/controller"
RECORDER_NODE = "/recorder"
OBSERVER_NODE = "/demo_observer"


#: SCHED_FIFO priority of the demo process (the recorder has 40, the nodes 50).
DEMO_PRIORITY = 40


class DemoError(RuntimeError):
    """The demo could not run; the message says which step failed."""


class DomainInUseError(DemoError):
    """Another run's nodes are on the demo's ROS domain (exit code 2)."""


def executable(package: str, name: str) -> str:
    """Path of `name` installed by `package` (where `ros2 run package name` looks)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError as error:
        raise DemoError(
            f"package {package} is not installed: run `make build` and `source env.sh`"
        ) from error
    path = prefix / "lib" / package / name
    if not path.exists():
        raise DemoError(f"{path} does not exist: rebuild the workspace (`make build`)")
    return str(path)


def config_file(name: str) -> str:
    """A parameter file of this package's config/ (source tree first, then the install)."""
    from rhothetaphi_ros.parameter_files import packaged_config_file

    try:
        return str(packaged_config_file(name))
    except FileNotFoundError as error:
        raise DemoError(str(error)) from error


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--lockstep",
        action="store_true",
        help="lockstep simulation: numbers independent of the machine's load",
    )
    parser.add_argument(
        "--duration", type=float, default=20.0, help="simulation time to run, s (default 20)"
    )
    parser.add_argument(
        "--retarget-time",
        type=float,
        default=10.0,
        help="simulation time of the live goal change, s (default 10; negative = no change)",
    )
    parser.add_argument(
        "--retarget-goal", type=float, nargs="+", default=[0.6], help="the new Y^f (default 0.6)"
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs"), help="folder for runs/<timestamp>/ (default runs)"
    )
    parser.add_argument(
        "--controller-params",
        default=None,
        help="controller parameter file (default config/controller.yaml)",
    )
    parser.add_argument(
        "--simulator-params",
        default=None,
        help="simulator parameter file (default config/simulator.yaml)",
    )
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument(
        "--timeout",
        type=float,
        default=None,
        help="wall-clock limit, s (default: 10 x duration + 60)",
    )
    args = parser.parse_args(argv)
    if not (math.isfinite(args.duration) and args.duration > 0):
        parser.error(f"--duration must be a positive number of seconds, got {args.duration}")
    if math.isnan(args.retarget_time):
        parser.error("--retarget-time must be a number of seconds (negative = no change), got nan")
    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        parser.error(f"--timeout must be a positive number of seconds, got {args.timeout}")
    if args.retarget_time >= args.duration:
        parser.error(
            f"--retarget-time {args.retarget_time} s is not before the end of the "
            f"run ({args.duration} s)"
        )
    if not all(math.isfinite(v) for v in args.retarget_goal):
        parser.error("--retarget-goal values must be finite")
    return args


class Observer:
    """The demo's own node: follows /controller/state and talks to the parameter services."""

    def __init__(self):
        import rclpy
        import rclpy.executors
        import rclpy.signals
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from rhothetaphi_msgs.msg import ControllerState

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(
            context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO
        )
        self.node = rclpy.create_node(
            "demo_observer", context=self.context, start_parameter_services=False
        )
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.latest = None
        self.count = 0
        self._clients: dict = {}
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(ControllerState, STATE_TOPIC, self._on_state, qos)

    def _on_state(self, message) -> None:
        self.latest = message
        self.count += 1

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            self.executor.spin_once(timeout_sec=min(remaining, 0.05))

    def state_time(self) -> float:
        if self.latest is None:
            return -math.inf
        stamp = self.latest.header.stamp
        return stamp.sec + 1e-9 * stamp.nanosec

    def nodes_on_graph(self) -> list[str]:
        """Fully qualified names of the nodes discovered so far (this one included)."""
        return [
            f"{namespace.rstrip('/')}/{name}"
            for name, namespace in self.node.get_node_names_and_namespaces()
        ]

    def subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def parameter_client(self, node_name: str, timeout: float = 10.0):
        """The SetParametersAtomically client of `node_name`, its service discovered.  One per
        node, kept: a new client first has to discover the service (tens of ms, which made the
        realtime re-targeting late)."""
        from rcl_interfaces.srv import SetParametersAtomically

        client = self._clients.get(node_name)
        if client is None:
            client = self.node.create_client(
                SetParametersAtomically, f"{node_name}/set_parameters_atomically"
            )
            self._clients[node_name] = client
        if not client.wait_for_service(timeout_sec=timeout):
            raise DemoError(f"{node_name} offers no parameter service after {timeout} s")
        return client

    def set_parameters(self, node_name: str, values: dict, timeout: float = 10.0) -> None:
        """Set `values` atomically on `node_name`; DemoError with the node's reason if refused."""
        from rcl_interfaces.srv import SetParametersAtomically
        from rclpy.parameter import Parameter

        client = self.parameter_client(node_name, timeout)
        request = SetParametersAtomically.Request(
            parameters=[
                Parameter(name, value=value).to_parameter_msg() for name, value in values.items()
            ]
        )
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done() or future.result() is None:
            raise DemoError(f"{node_name} did not answer a parameter change in {timeout} s")
        result = future.result().result
        if not result.successful:
            raise DemoError(f"{node_name} refused {values}: {result.reason}")

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def refuse_busy_domain(observer: Observer, domain: int, wait: float) -> None:
    """DomainInUseError when, within ``wait`` s of graph discovery, the graph shows another
    run: a simulator, controller or recorder, or a second demo observer.

    ROS 2 would let a second demo start: both would exit 0 with each other's messages in
    their bags and wrong numbers.  (The simulator and controller also refuse to start next
    to a node of their name: ros_parameters.refuse_duplicate_node.)
    """
    deadline = time.monotonic() + wait
    while True:
        names = observer.nodes_on_graph()
        found = [n for n in (SIMULATOR_NODE, CONTROLLER_NODE, RECORDER_NODE) if n in names]
        if names.count(OBSERVER_NODE) > 1:
            found.append(f"{OBSERVER_NODE} (another demo)")
        if found:
            raise DomainInUseError(
                f"ROS_DOMAIN_ID {domain} is in use: {', '.join(found)} "
                f"{'is' if len(found) == 1 else 'are'} already running; stop that run, or "
                f"unset ROS_DOMAIN_ID (the demo then reserves a free domain)"
            )
        if time.monotonic() >= deadline:
            return
        observer.spin(0.05)


def new_run_dir(out: Path, lockstep: bool, now: datetime | None = None) -> Path:
    """Create and return ``out/<YYYYmmdd-HHMMSS>[-lockstep]``, suffixed -2, -3, ... when a
    run started in the same second already has that folder (mkdir is the atomic test)."""
    name = (now or datetime.now()).strftime("%Y%m%d-%H%M%S") + ("-lockstep" if lockstep else "")
    out.mkdir(parents=True, exist_ok=True)
    number = 1
    while True:
        run_dir = out / (name if number == 1 else f"{name}-{number}")
        try:
            run_dir.mkdir()
        except FileExistsError:
            number += 1
            continue
        return run_dir


def start_processes(args: argparse.Namespace, bag: Path) -> dict[str, ManagedProcess]:
    simulator_params = args.simulator_params or config_file("simulator.yaml")
    controller_params = args.controller_params or config_file("controller.yaml")
    mode = "lockstep" if args.lockstep else "realtime"
    processes = {
        "recorder": ManagedProcess(
            [
                executable("rhothetaphi_recording", "recorder"),
                *RECORDED_TOPICS,
                "-o",
                str(bag),
                "--storage",
                args.storage,
            ],
            name="recorder",
        ),
        "controller": ManagedProcess(
            [
                executable("rhothetaphi_control", "controller"),
                "--ros-args",
                "--params-file",
                controller_params,
            ],
            name="controller",
        ),
        "simulator": ManagedProcess(
            [
                executable("rhothetaphi_sim", "simulator"),
                "--ros-args",
                "--params-file",
                simulator_params,
                "-p",
                f"mode:={mode}",
                "-p",
                "hold_at:=0.0",
                "-p",
                f"duration:={float(args.duration)}",
            ],
            name="simulator",
        ),
    }
    return processes


def _is_ready(record: dict) -> bool:
    return record.get("event") == "ready"


def state_period(processes: dict) -> float:
    """Simulation seconds between two ControllerStates, from the nodes' ready lines: the
    slower of the simulator's publish period and the controller's control period, times the
    controller's state_publish_divider."""
    simulator = processes["simulator"].last_json(_is_ready)
    controller = processes["controller"].last_json(_is_ready)
    sample_period = max(1.0 / simulator["publish_rate"], 1.0 / controller["control_rate"])
    return sample_period * controller.get("state_publish_divider", 1)


def wait_until_connected(observer: Observer, processes: dict, timeout: float) -> None:
    """Every recorded topic has its subscribers (and both nodes said they are ready) before
    the simulator is released."""
    needed = {JOINT_TOPIC: 2, COMMAND_TOPIC: 2, STATE_TOPIC: 2}  # node + recorder (+ demo)
    deadline = time.monotonic() + timeout
    while True:
        missing = {t: n for t, n in needed.items() if observer.subscribers(t) < n}
        not_ready = [
            n for n in ("simulator", "controller") if not processes[n].last_json(_is_ready)
        ]
        if not missing and not not_ready and observer.node.count_publishers(CLOCK_TOPIC) >= 1:
            # the recorder subscribes to /clock once it sees its publisher; give it a period
            observer.spin(2.0)
            return
        for name, process in processes.items():
            if process.proc.poll() is not None:
                raise DemoError(
                    f"{name} exited ({process.proc.returncode}) during start-up:\n"
                    f"{process.output()}"
                )
        if time.monotonic() > deadline:
            problems = [f"no ready line from {', '.join(not_ready)}"] if not_ready else []
            if missing or not problems:
                problems.append(f"subscribers missing on {', '.join(missing) or CLOCK_TOPIC}")
            raise DemoError(f"not connected after {timeout} s: {'; '.join(problems)}")
        observer.spin(0.1)


def progress_line(observer: Observer) -> str:
    state = observer.latest
    y_error = max((abs(a - b) for a, b in zip(state.y, state.y_goal, strict=True)), default=0.0)
    z_error = max((abs(a - b) for a, b in zip(state.z, state.z_goal, strict=True)), default=0.0)
    return (
        f"t = {observer.state_time():6.2f} s   V = {state.potential:10.4e} J   "
        f"|y - Y^f| = {y_error:9.3e}   |z - Z^f| = {z_error:9.3e}   "
        f"T = {state.kinetic_energy:9.3e} J"
    )


def run_experiment(args: argparse.Namespace, observer: Observer, processes: dict) -> None:
    """Release the simulator, re-target at the given time, follow the run to its end.

    The simulator ends the run itself (its `duration`): it stops after publishing the first
    state at or past it, whatever ticks the machine's load made it miss.  The demo then waits
    (bounded) for the controller's answer to that state.
    """
    # To recognise the last state before a hold (the state at the hold time is not published).
    period = state_period(processes)
    retarget = args.retarget_time if args.retarget_time >= 0 else None
    lockstep_hold = args.lockstep and retarget is not None
    observer.parameter_client(CONTROLLER_NODE)  # discovered before the run, not at the change
    observer.set_parameters(SIMULATOR_NODE, {"hold_at": float(retarget if lockstep_hold else -1)})
    print(
        f"demo: running {'lockstep' if args.lockstep else 'realtime'} for {args.duration} s "
        f"of simulation time",
        flush=True,
    )

    wall_limit = args.timeout or (10.0 * args.duration + 60.0)
    deadline = time.monotonic() + wall_limit
    next_report = 0.0
    retargeted = retarget is None
    simulator = processes["simulator"]
    last_line = ""
    while True:
        observer.spin(0.05)
        now = observer.state_time()
        if observer.latest is not None and now >= next_report:
            last_line = progress_line(observer)
            print(last_line, flush=True)
            next_report = math.floor(now) + 1.0
        if not retargeted and now >= retarget - (period * 1.5 if args.lockstep else 0.0):
            # lockstep: the simulator holds at `retarget`; its last state before is here
            observer.set_parameters(CONTROLLER_NODE, {"y_goal": list(args.retarget_goal)})
            print(
                f"demo: t = {now:.3f} s: y_goal -> {args.retarget_goal} (SetParameters accepted)",
                flush=True,
            )
            retargeted = True
            if args.lockstep:
                observer.set_parameters(SIMULATOR_NODE, {"hold_at": -1.0})
        if simulator.exited():
            if simulator.proc.returncode != 0 or not stopped_statistics(simulator):
                raise DemoError(
                    f"simulator exited ({simulator.proc.returncode}) during the run:\n"
                    f"{simulator.output()}"
                )
            end = stopped_statistics(simulator)["sim_time"]
            answer_deadline = time.monotonic() + 2.0  # the controller's answer to the last state
            while observer.state_time() < end - 0.5 * period and time.monotonic() < answer_deadline:
                observer.spin(0.05)
            if observer.latest is not None and progress_line(observer) != last_line:
                print(progress_line(observer), flush=True)
            return
        for name in ("controller", "recorder"):
            if processes[name].proc.poll() is not None:
                raise DemoError(
                    f"{name} exited ({processes[name].proc.returncode}) during the "
                    f"run:\n{processes[name].output()}"
                )
        if time.monotonic() > deadline:
            raise DemoError(
                f"the run did not reach t = {args.duration} s within {wall_limit} s "
                f"of wall time (last state at t = {now:.3f} s)"
            )


def stop_processes(processes: dict) -> dict[str, int]:
    """Controller and simulator first, then the recorder (which drains and closes the bag)."""
    codes = {}
    for name in ("controller", "simulator", "recorder"):
        process = processes.get(name)
        if process is not None:
            codes[name] = process.stop(signal.SIGINT, timeout=15.0)
    return codes


def recorded_counts(recorder: ManagedProcess) -> dict[str, int]:
    counts = {}
    for line in recorder.lines:
        parts = line.split()
        if line.startswith("recorded ") and " messages on " in line:
            counts[parts[-1]] = int(parts[1])
    return counts


def stopped_statistics(process: ManagedProcess) -> dict:
    """The JSON statistics a node prints when it stops (empty if it printed none)."""
    return process.last_json(lambda record: record.get("event") == "stopped") or {}


def published_counts(processes: dict) -> dict[str, int]:
    """Distinct messages the nodes say they published, per topic (what the bag must hold):
    joint states by stamp (a lockstep state published again is one state), controller
    states by sample."""
    simulator = stopped_statistics(processes["simulator"])
    controller = stopped_statistics(processes["controller"])
    counts = {}
    if "published" in simulator:
        counts[JOINT_TOPIC] = simulator["published"]
    if "samples" in controller:
        counts[STATE_TOPIC] = controller["samples"]
    return counts


def loop_report(processes: dict) -> dict:
    """How the loop ran: scheduling of both nodes, missed ticks, brakes, round trip."""
    simulator = stopped_statistics(processes["simulator"])
    ready = {
        name: (processes[name].last_json(_is_ready) or {}).get("scheduling", "unknown")
        for name in ("simulator", "controller")
    }
    report = {"scheduling": ready}
    for key in ("ticks", "missed", "late", "brakes", "resends", "latency"):
        if key in simulator:
            report[key] = simulator[key]
    if simulator.get("ticks"):
        report["missed_percent"] = (
            100.0 * simulator["missed"] / (simulator["ticks"] + simulator["missed"])
        )
    return report


def print_table(summary: dict) -> None:
    final = summary["final"]
    print("\n  variable      final        goal       error")
    for symbol in ("y", "z"):
        for i, (value, goal) in enumerate(zip(final[symbol], final[f"{symbol}_goal"], strict=True)):
            print(f"  {symbol}{i + 1:<10d} {value:10.6f}  {goal:10.6f}  {value - goal:10.2e}")
    for segment in summary["segments"]:
        print(
            f"\n  from t = {segment['start_time']:.2f} s (Y^f = {segment['y_goal']}): "
            f"settling (2 %) {fmt(segment['settling_time'])} s after the step, "
            f"overshoot {fmt(segment['overshoot_percent'])} % (worst variable)"
        )
        for name, metrics in segment.get("per_variable", {}).items():
            print(
                f"    {name:<4} settles in {fmt(metrics['settling_time'])} s, "
                f"overshoot {fmt(metrics['overshoot_percent'])} %"
            )
    peaks = ", ".join(f"{name} {value:.3f}" for name, value in summary["peak_effort"].items())
    print(f"  peak effort: {peaks}")


def loop_line(loop: dict) -> str:
    """One line on how the loop ran (scheduling, missed ticks, brakes, round trip)."""
    schedulings = set(loop["scheduling"].values())
    parts = [
        "both nodes " + schedulings.pop()
        if len(schedulings) == 1
        else ", ".join(f"{name} {value}" for name, value in loop["scheduling"].items())
    ]
    if "missed_percent" in loop:
        parts.append(f"{loop['missed']} ticks missed ({loop['missed_percent']:.2f} %)")
    if loop.get("resends"):
        parts.append(f"{loop['resends']} states published again")
    if loop.get("brakes"):
        parts.append(f"{loop['brakes']} brake stops")
    latency = loop.get("latency", {})
    if latency.get("count"):
        parts.append(f"round trip p50 {latency['p50_ms']:.2f} ms, p99 {latency['p99_ms']:.2f} ms")
    return "; ".join(parts)


def fmt(value) -> str:
    return "n/a" if value is None else f"{value:.3f}"


def _terminate_as_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    # SIGTERM stops the demo like Ctrl-C: the nodes are stopped and the bag is closed.
    signal.signal(signal.SIGTERM, _terminate_as_interrupt)
    try:
        domain = ensure_domain()
    except (ValueError, RuntimeError) as error:
        print(f"demo: {error}", file=sys.stderr, flush=True)
        return 2
    from rhothetaphi_ros.ros_parameters import discovery_wait

    processes: dict[str, ManagedProcess] = {}
    observer = None
    try:
        observer = Observer()
        refuse_busy_domain(observer, domain, discovery_wait())
        run_dir = new_run_dir(args.out, args.lockstep)
        bag = run_dir / "bag"
        print(
            f"demo: writing {run_dir} (ROS_DOMAIN_ID={domain}, discovery "
            f"{os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']})",
            flush=True,
        )
        processes = start_processes(args, bag)
        # The demo's own loop (it re-targets on the state it sees) below the nodes' 50; set
        # after the children started, so none of them inherits it.
        demo_scheduling = set_realtime_priority(DEMO_PRIORITY)
        if demo_scheduling.warning:
            print(f"demo: {demo_scheduling.warning}", file=sys.stderr, flush=True)
        wait_until_connected(observer, processes, timeout=60.0)
        run_experiment(args, observer, processes)
    except KeyboardInterrupt:
        print("demo: interrupted; stopping the nodes and closing the bag", flush=True)
        stop_processes(processes)
        return 130
    except DemoError as error:
        print(f"demo: {error}", file=sys.stderr, flush=True)
        stop_processes(processes)
        return 2 if isinstance(error, DomainInUseError) else 1
    finally:
        if observer is not None:
            observer.close()
    codes = stop_processes(processes)
    normal_scheduling()  # the report and the plot are not real-time work
    failed = {name: code for name, code in codes.items() if code != 0}
    if failed:
        print(f"demo: unclean exit of {failed}", file=sys.stderr)

    from rhothetaphi_recording.plot import draw_transient
    from rhothetaphi_recording.transient import load_transient
    from rhothetaphi_recording.transient_summary import summarise

    transient = load_transient(bag)
    summary = summarise(transient)
    summary["mode"] = "lockstep" if args.lockstep else "realtime"
    summary["retarget"] = {"time": args.retarget_time, "y_goal": list(args.retarget_goal)}
    summary["recorded_messages"] = recorded_counts(processes["recorder"])
    summary["published_states"] = published_counts(processes)
    summary["recorded_states"] = {
        JOINT_TOPIC: len(transient.joint_time),
        STATE_TOPIC: len(transient.state_time),
    }
    summary["loop"] = loop_report(processes)
    lost = {
        topic: count - summary["recorded_states"].get(topic, 0)
        for topic, count in summary["published_states"].items()
        if summary["recorded_states"].get(topic, 0) != count
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    draw_transient(
        transient,
        run_dir / "transient.png",
        y_units=["m"],
        z_units=["rad", "m"],
        title=f"RHOTHETAPHI, paper section 5 ({summary['mode']})",
    )

    print_table(summary)
    published = summary["published_states"]
    recorded = ", ".join(
        f"{topic} {count}" + (f" of {published[topic]} published" if topic in published else "")
        for topic, count in sorted(summary["recorded_states"].items())
    )
    print(f"  recorded (distinct states): {recorded}")
    print(f"  loop: {loop_line(summary['loop'])}")
    if lost:
        print(f"  WARNING: published but not recorded: {lost}", file=sys.stderr)
    converged = summary["final"]["converged"]
    if not converged:
        print(
            "  WARNING: the run ended without converging (V = "
            f"{summary['final']['potential']:.3e} J); see the loop line above",
            file=sys.stderr,
        )
    print(
        f"\n  bag:      {bag}\n  plot:     {run_dir / 'transient.png'}\n"
        f"  summary:  {run_dir / 'summary.json'}"
    )
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
