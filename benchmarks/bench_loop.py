"""Benchmark of the ROS control loop: simulator and controller as separate processes.

    python benchmarks/bench_loop.py [--duration 60] [--rates 250 500 1000]
                                    [--qos best_effort reliable] [--lockstep-duration 10]
                                    [--json out.json]

Needs the built workspace (`source env.sh`).  For each rate and loop QoS, the realtime
simulator (publish_rate = control_rate = rate, dt = 1 ms) runs with the controller for
--duration wall seconds, then reports (from its own counters):

- state-to-command latency: wall time from publishing a JointState to receiving the command
  that answers it (answer tag), p50 / p99 / max;
- missed ticks (publish instants for which no state went out because the loop woke too late)
  and late ticks (served more than half a period after they were due);
- CPU per node: user + system time of each process over the run (/proc), in % of one core.

`--priority 0 50` repeats every realtime case with both nodes under SCHED_FIFO 50 (the
`realtime_priority` parameter), the way a real robot's control loop runs: load average is
printed per case because other processes share the cores.

Lockstep: control steps per second over --lockstep-duration s of simulation time, beside the
offline closed loop (no ROS, same classes, same process count of model/controller calls) as
the reference.  Target (issue 5): 1000 Hz with p99 < 1 ms and < 0.1 % missed ticks.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
from rhothetaphi_ros.processes import python_process  # noqa: E402
from rhothetaphi_ros.ros_domain import ensure_domain  # noqa: E402

ensure_domain()  # localhost discovery, a domain no other run uses

SIMULATOR_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "simulator.yaml")
CONTROLLER_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "controller.yaml")
TARGET_P99_MS = 1.0
TARGET_MISSED_PERCENT = 0.1


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process, s (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}"
    )


def start(module: str, params: str, overrides: dict, name: str):
    args = ["-m", module, "--ros-args", "--params-file", params]
    for key, value in overrides.items():
        args += ["-p", f"{key}:={value}"]
    process = python_process(args, name=name)
    process.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
    return process


def release(hold_at: float = -1.0) -> None:
    from rhothetaphi_bringup.param_set import set_parameters

    outcome = set_parameters("/simulator", [("hold_at", repr(hold_at))], timeout=20)
    if not outcome.successful:
        raise RuntimeError(f"could not release the simulator: {outcome.message}")


def run_pair(simulator_overrides: dict, controller_overrides: dict):
    """Start both nodes with the simulator paused; return them once connected."""
    controller = start(
        "rhothetaphi_control.controller_node", CONTROLLER_YAML, controller_overrides, "controller"
    )
    simulator = start(
        "rhothetaphi_sim.simulator_node",
        SIMULATOR_YAML,
        {"hold_at": 0.0, **simulator_overrides},
        "simulator",
    )
    time.sleep(2.0)  # discovery and endpoint matching
    return simulator, controller


def stop(process) -> dict:
    process.stop(signal.SIGINT, timeout=20.0)
    record = process.last_json(lambda r: r.get("event") == "stopped")
    if record is None:
        raise RuntimeError(f"{process.name} gave no statistics:\n{process.output()}")
    return record


def realtime_case(
    rate: float, qos: str, duration: float, priority: int = 0, divider: int = 1
) -> dict:
    simulator, controller = run_pair(
        {"mode": "realtime", "publish_rate": rate, "loop_qos": qos, "realtime_priority": priority},
        {
            "control_rate": rate,
            "loop_qos": qos,
            "realtime_priority": priority,
            "state_publish_divider": divider,
        },
    )
    try:
        release()
        cpu0 = {p.name: cpu_seconds(p.proc.pid) for p in (simulator, controller)}
        t0 = time.monotonic()
        time.sleep(duration)
        wall = time.monotonic() - t0
        cpu = {
            p.name: 100.0 * (cpu_seconds(p.proc.pid) - cpu0[p.name]) / wall
            for p in (simulator, controller)
        }
    finally:
        controller_stats = stop(controller)
        simulator_stats = stop(simulator)
    expected = simulator_stats["ticks"] + simulator_stats["missed"]
    return {
        "mode": "realtime",
        "rate": rate,
        "qos": qos,
        "duration": wall,
        "priority": priority,
        "load_average": os.getloadavg()[0],
        "latency": simulator_stats["latency"],
        "ticks": simulator_stats["ticks"],
        "missed": simulator_stats["missed"],
        "late": simulator_stats["late"],
        "slips": simulator_stats["slips"],
        "missed_percent": 100.0 * simulator_stats["missed"] / max(expected, 1),
        "cpu_percent": cpu,
        "controller_rejected": controller_stats["rejected"],
    }


def lockstep_case(sim_duration: float, qos: str, priority: int = 0, divider: int = 1) -> dict:
    simulator, controller = run_pair(
        {
            "mode": "lockstep",
            "duration": sim_duration,
            "loop_qos": qos,
            "realtime_priority": priority,
        },
        {"loop_qos": qos, "realtime_priority": priority, "state_publish_divider": divider},
    )
    try:
        release()
        stats = simulator.wait_for_json(
            lambda r: r.get("event") == "stopped", timeout=60 + 20 * sim_duration
        )
        wall = stats["wall_time"]  # first to last published state
    finally:
        stop(controller)
        stop(simulator)
    steps = stats["published"] - 1
    return {
        "mode": "lockstep",
        "qos": qos,
        "priority": priority,
        "load_average": os.getloadavg()[0],
        "sim_time": stats["sim_time"],
        "wall": wall,
        "steps_per_second": steps / wall,
        "latency": stats["latency"],
        "resends": stats["resends"],
    }


def offline_reference(sim_duration: float) -> dict:
    """The same closed loop without ROS: the floor the lockstep loop is compared with."""
    sys.path[:0] = [
        str(REPO / "src" / p)
        for p in ("rhothetaphi_model", "rhothetaphi_ros", "rhothetaphi_control", "rhothetaphi_sim")
    ]
    from rhothetaphi_control.controller import Controller
    from rhothetaphi_control.offline import load_setup
    from rhothetaphi_model.integration import integrate_step
    from rhothetaphi_ros.parameter_files import read_ros_parameters
    from rhothetaphi_sim.simulation import SimulatorSettings, load_plant_model

    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    sim = SimulatorSettings.from_dict(robot, read_ros_parameters(SIMULATOR_YAML, "simulator"))
    plant = load_plant_model(sim.robot_description_file, sim.plant_model)
    controller = Controller(robot, parameters)
    q, qd = settings.initial_positions.copy(), settings.initial_velocities.copy()
    steps = round(sim_duration * sim.publish_rate)
    t0 = time.perf_counter()
    for _ in range(steps):
        effort = controller.compute(q, qd).effort
        for _ in range(sim.steps_per_publish):
            q, qd = integrate_step(plant, q, qd, effort, sim.dt, sim.integrator)
    wall = time.perf_counter() - t0
    return {"steps_per_second": steps / wall, "plant_model": sim.plant_model}


def fmt(value, digits=3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def print_table(results: dict) -> None:
    print(
        f"\nmachine: {results['machine']}\ndate: {results['date']}  "
        f"(realtime runs of {results['duration']:.0f} s; controller state_publish_divider "
        f"{results.get('state_publish_divider', 1)}: ~/state every "
        f"{results.get('state_publish_divider', 1)}. control sample)\n"
    )
    header = (
        f"{'mode':9s} {'rate Hz':>7s} {'qos':12s} {'FIFO':>4s} {'load':>4s} "
        f"{'p50 ms':>7s} {'p99 ms':>7s} "
        f"{'max ms':>7s} {'ticks':>7s} {'missed':>6s} {'miss %':>7s} {'late':>5s} "
        f"{'sim CPU%':>8s} {'ctl CPU%':>8s}  target"
    )
    print(header)
    print("-" * len(header))
    for row in results["realtime"]:
        latency = row["latency"]
        ok = (
            latency.get("p99_ms", 1e9) < TARGET_P99_MS
            and row["missed_percent"] < TARGET_MISSED_PERCENT
        )
        print(
            f"{'realtime':9s} {row['rate']:7.0f} {row['qos']:12s} {row['priority']:4d} "
            f"{row['load_average']:4.1f} "
            f"{fmt(latency.get('p50_ms'))!s:>7s} {fmt(latency.get('p99_ms'))!s:>7s} "
            f"{fmt(latency.get('max_ms'))!s:>7s} {row['ticks']:7d} {row['missed']:6d} "
            f"{row['missed_percent']:7.3f} {row['late']:5d} "
            f"{row['cpu_percent']['simulator']:8.1f} {row['cpu_percent']['controller']:8.1f}"
            f"  p99 < {TARGET_P99_MS} ms, < {TARGET_MISSED_PERCENT} % missed: "
            f"{'met' if ok else 'NOT met'}"
        )
    reference = results["offline"]["steps_per_second"]
    for row in results["lockstep"]:
        print(
            f"\nlockstep ({row['qos']}, FIFO {row['priority']}, load "
            f"{row['load_average']:.1f}): {row['steps_per_second']:.0f} control steps/s "
            f"({row['sim_time']:.1f} s simulated in {row['wall']:.1f} s wall, "
            f"{row['sim_time'] / row['wall']:.2f}x real time; round trip p50 "
            f"{fmt(row['latency'].get('p50_ms'))} ms)   reference, offline loop without ROS: "
            f"{reference:.0f} steps/s ({results['offline']['plant_model']} plant)"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--duration", type=float, default=60.0, help="wall seconds per realtime case (default 60)"
    )
    parser.add_argument("--rates", type=float, nargs="+", default=[250.0, 500.0, 1000.0])
    parser.add_argument(
        "--qos",
        nargs="+",
        default=["best_effort"],
        choices=["best_effort", "reliable"],
        help="loop subscription QoS",
    )
    parser.add_argument(
        "--lockstep-duration",
        type=float,
        default=10.0,
        help="simulated seconds of the lockstep case (default 10)",
    )
    parser.add_argument(
        "--priority",
        type=int,
        nargs="+",
        default=[0],
        help="realtime_priority of both nodes (0 = normal scheduling, "
        "e.g. 0 50 to compare with SCHED_FIFO 50)",
    )
    parser.add_argument(
        "--state-publish-divider",
        type=int,
        default=1,
        help="controller publishes ~/state every k-th sample (default 1)",
    )
    parser.add_argument("--json", default="", help="also write the results here")
    args = parser.parse_args(argv)

    results = {
        "machine": machine(),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "duration": args.duration,
        "realtime": [],
        "lockstep": [],
        "state_publish_divider": args.state_publish_divider,
    }
    for priority in args.priority:
        for qos in args.qos:
            for rate in args.rates:
                print(
                    f"realtime {rate:.0f} Hz, {qos}, priority {priority}: "
                    f"{args.duration:.0f} s ...",
                    flush=True,
                )
                results["realtime"].append(
                    realtime_case(rate, qos, args.duration, priority, args.state_publish_divider)
                )
    for priority in args.priority:
        for qos in args.qos:
            print(
                f"lockstep, {qos}, priority {priority}: {args.lockstep_duration:.0f} s "
                f"simulated ...",
                flush=True,
            )
            results["lockstep"].append(
                lockstep_case(args.lockstep_duration, qos, priority, args.state_publish_divider)
            )
    results["offline"] = offline_reference(min(args.lockstep_duration, 4.0))
    print_table(results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
