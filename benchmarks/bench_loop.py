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

Every realtime case is measured beside its two references, in the same run, one right after
the other (the machine is shared: only numbers taken together compare):

- the floor: a bare rclpy ping-pong (benchmarks/floor_pingpong.py) with the nodes' message
  types, QoS, executor, rate and scheduling, in two processes, without control law,
  validation, /clock or ControllerState; the nodes' row is printed beside it with the ratio
  (p50, p99, missed, CPU per message);
- the machine's stall floor: a bare sleep loop on the same schedule and scheduling
  (benchmarks/sleep_probe.py), no ROS at all: the missed ticks no Python loop can avoid here.

Lockstep: control steps per second over --lockstep-duration s of simulation time, beside the
lockstep floor (the ping-pong publishing the next state on each answer) and the offline
closed loop (no ROS, same classes, same count of model/controller calls).  Targets (issue
10): round trip p50 <= 1.3 x the floor; p99 < 1 ms and < 0.1 % missed ticks with real-time
scheduling; controller CPU <= 0.25 ms per state at 1 kHz (ControllerState on every sample);
lockstep >= 2000 steps/s.  Load averages are printed per case: other processes share the
cores.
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

HERE = Path(__file__).resolve().parent
FLOOR_SCRIPT = str(HERE / "floor_pingpong.py")
PROBE_SCRIPT = str(HERE / "sleep_probe.py")
SIMULATOR_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "simulator.yaml")
CONTROLLER_YAML = str(REPO / "src" / "rhothetaphi_bringup" / "config" / "controller.yaml")
TARGET_P99_MS = 1.0
TARGET_MISSED_PERCENT = 0.1
TARGET_P50_RATIO = 1.3  # round trip p50 against the floor's
TARGET_CONTROLLER_CPU_MS = 0.25  # per state at 1 kHz, ControllerState on every sample
TARGET_LOCKSTEP = 2000.0  # control steps per second


def load_average() -> list[float]:
    """1, 5 and 15 minute load averages (what `uptime` prints)."""
    return [round(x, 2) for x in os.getloadavg()]


def log(text: str) -> None:
    """Progress on stderr: stdout is the report (run_all.py puts it in PERFORMANCE.md)."""
    print(text, file=sys.stderr, flush=True)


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
        "load_average": load_average(),
        "latency": simulator_stats["latency"],
        "ticks": simulator_stats["ticks"],
        "missed": simulator_stats["missed"],
        "late": simulator_stats["late"],
        "slips": simulator_stats["slips"],
        "missed_percent": 100.0 * simulator_stats["missed"] / max(expected, 1),
        "cpu_percent": cpu,
        "cpu_ms_per_message": cpu_per_message(cpu, rate, simulator_stats),
        "controller_rejected": controller_stats["rejected"],
        # answers older than 2 publish periods: each one also pays a throttled log call
        "late_answers": simulator_stats.get("late_answers", 0),
        "controller_response_time": controller_stats.get("response_time", {}),
    }


def cpu_per_message(cpu_percent: dict, rate: float, stats: dict) -> dict:
    """CPU ms per published state (= per answer) of each process: CPU share / states per s."""
    expected = stats["ticks"] + stats["missed"]
    served = rate * stats["ticks"] / max(expected, 1)  # states per second actually sent
    return {name: 10.0 * share / served for name, share in cpu_percent.items()}


def start_script(script: str, args: list, name: str, ready: str = "ready"):
    process = python_process([script, *args], name=name)
    process.wait_for_json(lambda r: r.get("event") == ready, timeout=60)
    return process


def floor_case(rate: float, qos: str, duration: float, priority: int = 0) -> dict:
    """The bare ping-pong (floor_pingpong.py) with the realtime case's rate, QoS, scheduling."""
    common = ["--qos", qos, "--priority", str(priority)]
    pong = start_script(FLOOR_SCRIPT, ["pong", *common], "pong")
    try:
        ping = start_script(FLOOR_SCRIPT, ["ping", "--rate", str(rate), *common], "ping")
        try:
            ping.wait_for_json(lambda r: r.get("event") == "measuring", timeout=60)
            cpu0 = {p.name: cpu_seconds(p.proc.pid) for p in (ping, pong)}
            t0 = time.monotonic()
            time.sleep(duration)
            wall = time.monotonic() - t0
            cpu = {
                p.name: 100.0 * (cpu_seconds(p.proc.pid) - cpu0[p.name]) / wall
                for p in (ping, pong)
            }
        finally:
            ping_stats = stop(ping)
    finally:
        stop(pong)
    expected = ping_stats["ticks"] + ping_stats["missed"]
    return {
        "mode": "floor",
        "rate": rate,
        "qos": qos,
        "duration": wall,
        "priority": priority,
        "load_average": load_average(),
        "latency": ping_stats["latency"],
        "ticks": ping_stats["ticks"],
        "missed": ping_stats["missed"],
        "late": ping_stats["late"],
        "missed_percent": 100.0 * ping_stats["missed"] / max(expected, 1),
        "cpu_percent": cpu,
        "cpu_ms_per_message": cpu_per_message(cpu, rate, ping_stats),
    }


def probe_case(rate: float, duration: float, priority: int = 0) -> dict:
    """The bare sleep loop (sleep_probe.py): the machine's own stall floor at this rate."""
    process = python_process(
        [
            PROBE_SCRIPT,
            "--rate",
            str(rate),
            "--duration",
            str(duration),
            "--priority",
            str(priority),
        ],
        name="sleep_probe",
    )
    record = process.wait_for_json(lambda r: r.get("event") == "stopped", timeout=60 + duration)
    process.stop(signal.SIGINT, timeout=5.0)
    expected = record["ticks"] + record["missed"]
    return {
        "mode": "sleep_probe",
        "rate": rate,
        "priority": priority,
        "load_average": load_average(),
        "latency": record["wake_lateness"],
        "ticks": record["ticks"],
        "missed": record["missed"],
        "late": record["late"],
        "missed_percent": 100.0 * record["missed"] / max(expected, 1),
        "scheduling": record["scheduling"],
    }


def floor_lockstep(qos: str, duration: float, priority: int = 0) -> dict:
    """The ping-pong in lockstep: next state on each answer, for `duration` wall seconds.

    Scheduling as lockstep_case: the simulator side normal, the controller side `priority`."""
    pong = start_script(FLOOR_SCRIPT, ["pong", "--qos", qos, "--priority", str(priority)], "pong")
    try:
        ping = start_script(
            FLOOR_SCRIPT, ["ping", "--lockstep", "--rate", "1000", "--qos", qos], "ping"
        )
        try:
            ping.wait_for_json(lambda r: r.get("event") == "measuring", timeout=60)
            time.sleep(duration)
        finally:
            stats = stop(ping)
    finally:
        stop(pong)
    return {
        "mode": "floor_lockstep",
        "qos": qos,
        "priority": priority,
        "load_average": load_average(),
        "wall": stats["wall_time"],
        "steps_per_second": (stats["published"] - 1) / max(stats["wall_time"], 1e-9),
        "latency": stats["latency"],
        "resends": stats["resends"],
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
        "load_average": load_average(),
        "sim_time": stats["sim_time"],
        "wall": wall,
        "steps_per_second": steps / wall,
        "latency": stats["latency"],
        "resends": stats["resends"],
    }


def offline_reference(sim_duration: float) -> dict:
    """The same closed loop without ROS (rhothetaphi_bringup.offline.run_closed_loop: the
    simulator's Plant and plant_model, the controller's model and sample-and-hold): the floor
    the lockstep loop is compared with."""
    sys.path[:0] = [
        str(REPO / "src" / p)
        for p in (
            "rhothetaphi_model",
            "rhothetaphi_ros",
            "rhothetaphi_control",
            "rhothetaphi_sim",
            "rhothetaphi_bringup",
        )
    ]
    from rhothetaphi_bringup.offline import load_setup, run_closed_loop

    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    t0 = time.perf_counter()
    trajectory = run_closed_loop(robot, parameters, settings, sim_duration)
    wall = time.perf_counter() - t0
    steps = len(trajectory.t) - 1
    return {"steps_per_second": steps / wall, "plant_model": trajectory.models[1]}


def fmt(value, digits=3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def ratio(value, reference, digits=2) -> str:
    if value is None or reference is None:
        return "-"
    if reference == 0:
        return "=" if value == 0 else "inf"
    return f"{value / reference:.{digits}f}x"


def loads(row) -> str:
    return "/".join(f"{x:.1f}" for x in row["load_average"])


def realtime_targets(node: dict, floor: dict) -> list[str]:
    """Which issue-10 targets this nodes row meets (the 1 kHz ones are judged at 1 kHz)."""
    latency, floor_latency = node["latency"], floor["latency"]
    out = []
    p50, floor_p50 = latency.get("p50_ms"), floor_latency.get("p50_ms")
    if p50 is not None and floor_p50:
        ok = p50 <= TARGET_P50_RATIO * floor_p50
        out.append(f"p50 <= {TARGET_P50_RATIO}x floor: {'met' if ok else 'NOT met'}")
    if node["priority"] > 0:
        ok = (
            latency.get("p99_ms", 1e9) < TARGET_P99_MS
            and node["missed_percent"] < TARGET_MISSED_PERCENT
        )
        out.append(
            f"p99 < {TARGET_P99_MS:g} ms and < {TARGET_MISSED_PERCENT:g} % missed: "
            f"{'met' if ok else 'NOT met'}"
        )
    if node["rate"] >= 1000.0:
        cpu = node["cpu_ms_per_message"]["controller"]
        ok = cpu <= TARGET_CONTROLLER_CPU_MS
        out.append(
            f"controller CPU <= {TARGET_CONTROLLER_CPU_MS} ms/state: {'met' if ok else 'NOT met'}"
        )
    return out


def print_table(results: dict) -> None:
    divider = results.get("state_publish_divider", 1)
    print(
        f"machine: {results['machine']}  \ndate: {results['date']}; load average (1/5/15 min) "
        f"at start {'/'.join(f'{x:.2f}' for x in results['load_start'])}, at end "
        f"{'/'.join(f'{x:.2f}' for x in results['load_end'])}  \nrealtime runs of "
        f"{results['duration']:.0f} s each; controller ~/state every {divider}. sample. "
        f"Per case, in this order and back to back: the machine's sleep probe, the floor "
        f"(bare rclpy ping-pong, same messages, QoS, executor, rate, scheduling), the nodes.\n"
    )
    print(
        "Round trip = state published -> answering command received (by the publisher of "
        "the state); for the sleep probe the columns are its wake-up lateness. CPU = ms of "
        "CPU per state of the state's publisher (simulator / ping) and of the answering "
        "side (controller / pong). Load = load average 1/5/15 min after the case.\n"
    )
    print(
        "| FIFO | rate Hz | qos | run | load | p50 ms | p99 ms | max ms | missed % | late "
        "| CPU ms/state (sim / ping) | CPU ms/state (ctl / pong) |"
    )
    print("| ---: | ---: | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    verdicts = []
    for case in results["realtime"]:
        node, floor, probe = case["nodes"], case["floor"], case["probe"]
        prefix = f"| {node['priority']} | {node['rate']:.0f} | {node['qos']} "
        lp = probe["latency"]
        print(
            f"{prefix}| sleep probe (wake lateness) | {loads(probe)} | {fmt(lp.get('p50_ms'))} "
            f"| {fmt(lp.get('p99_ms'))} | {fmt(lp.get('max_ms'))} "
            f"| {probe['missed_percent']:.3f} | {probe['late']} | - | - |"
        )
        for label, row, names in (
            ("floor ping-pong", floor, ("ping", "pong")),
            ("nodes", node, ("simulator", "controller")),
        ):
            lat, cpu = row["latency"], row["cpu_ms_per_message"]
            print(
                f"{prefix}| {label} | {loads(row)} | {fmt(lat.get('p50_ms'))} "
                f"| {fmt(lat.get('p99_ms'))} | {fmt(lat.get('max_ms'))} "
                f"| {row['missed_percent']:.3f} | {row['late']} "
                f"| {cpu[names[0]]:.3f} | {cpu[names[1]]:.3f} |"
            )
        lat, flat = node["latency"], floor["latency"]
        cpu, fcpu = node["cpu_ms_per_message"], floor["cpu_ms_per_message"]
        print(
            f"{prefix}| **nodes / floor** | | **{ratio(lat.get('p50_ms'), flat.get('p50_ms'))}** "
            f"| **{ratio(lat.get('p99_ms'), flat.get('p99_ms'))}** "
            f"| {ratio(lat.get('max_ms'), flat.get('max_ms'))} "
            f"| {ratio(node['missed_percent'], floor['missed_percent'])} "
            f"| {ratio(node['late'], floor['late'])} "
            f"| **{ratio(cpu['simulator'], fcpu['ping'])}** "
            f"| **{ratio(cpu['controller'], fcpu['pong'])}** |"
        )
        verdicts.append(
            f"- {node['rate']:.0f} Hz, {node['qos']}, FIFO {node['priority']}: "
            + "; ".join(realtime_targets(node, floor))
        )
    print("\nTargets (issue 10), per nodes row:\n")
    print("\n".join(verdicts))

    reference = results["offline"]["steps_per_second"]
    print(
        "\n| lockstep | qos | FIFO (ctl / pong) | load | control steps/s | round trip p50 ms "
        "| nodes / floor | target >= 2000 steps/s |"
    )
    print("| --- | --- | ---: | --- | ---: | ---: | ---: | --- |")
    for row, floor in zip(results["lockstep"], results["floor_lockstep"], strict=True):
        print(
            f"| floor ping-pong | {floor['qos']} | {floor['priority']} | {loads(floor)} "
            f"| {floor['steps_per_second']:.0f} | {fmt(floor['latency'].get('p50_ms'))} | | |"
        )
        ok = row["steps_per_second"] >= TARGET_LOCKSTEP
        print(
            f"| nodes ({row['sim_time']:.1f} s simulated in {row['wall']:.1f} s) | {row['qos']} "
            f"| {row['priority']} | {loads(row)} | {row['steps_per_second']:.0f} "
            f"| {fmt(row['latency'].get('p50_ms'))} "
            f"| {ratio(row['steps_per_second'], floor['steps_per_second'])} "
            f"| {'met' if ok else 'NOT met'} |"
        )
    print(
        f"| offline loop, no ROS ({results['offline']['plant_model']} plant) | | | "
        f"| {reference:.0f} | | | |"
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
        "load_start": load_average(),
        "duration": args.duration,
        "realtime": [],
        "lockstep": [],
        "floor_lockstep": [],
        "state_publish_divider": args.state_publish_divider,
    }
    for priority in args.priority:
        for qos in args.qos:
            for rate in args.rates:
                what = f"{rate:.0f} Hz, {qos}, priority {priority}, {args.duration:.0f} s"
                log(f"sleep probe {what} ...")
                probe = probe_case(rate, args.duration, priority)
                log(f"floor ping-pong {what} ...")
                floor = floor_case(rate, qos, args.duration, priority)
                log(f"nodes {what} ...")
                node = realtime_case(rate, qos, args.duration, priority, args.state_publish_divider)
                results["realtime"].append({"probe": probe, "floor": floor, "nodes": node})
    floor_wall = min(args.duration, 10.0)
    for priority in args.priority:
        for qos in args.qos:
            log(f"lockstep floor ping-pong, {qos}, priority {priority}: {floor_wall:.0f} s ...")
            results["floor_lockstep"].append(floor_lockstep(qos, floor_wall, priority))
            log(
                f"lockstep nodes, {qos}, priority {priority}: {args.lockstep_duration:.0f} s "
                f"simulated ..."
            )
            results["lockstep"].append(
                lockstep_case(args.lockstep_duration, qos, priority, args.state_publish_divider)
            )
    results["offline"] = offline_reference(min(args.lockstep_duration, 4.0))
    results["load_end"] = load_average()
    print_table(results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
