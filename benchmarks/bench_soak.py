"""`make bench-soak`: the realtime loop for 10 minutes: memory growth and missed ticks.

Starts the simulator (realtime) and the controller with the packaged parameter files (so with
their default scheduling: SCHED_FIFO 50, memory locked), re-targets the controller every
`--retarget-period` s between Y^f = 0.5 and 0.6 (the parameter service in use all along),
samples each node's resident memory (VmRSS) every `--sample-period` s and reads the
simulator's statistics at the end.  Optionally `--cpu-load N` CPU-bound processes at normal
priority run beside it.  Prints a table and replaces the soak section of docs/PERFORMANCE.md.

Targets (issue 9): RSS growth per node < 5 MB after the first minute; missed ticks < 0.1 %
with real-time scheduling.

    python benchmarks/bench_soak.py [--duration 600] [--cpu-load 0] [--no-write]
"""

from __future__ import annotations

import argparse
import os
import platform
import signal
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CONFIG = REPO / "src" / "rhothetaphi_bringup" / "config"
PERFORMANCE = REPO / "docs" / "PERFORMANCE.md"
BEGIN, END = "<!-- soak: written by benchmarks/bench_soak.py -->", "<!-- /soak -->"
RSS_GROWTH_TARGET_MB = 5.0
MISSED_TARGET_PERCENT = 0.1
WARM_UP = 60.0  # s: RSS growth is measured from here (imports, DDS discovery, first plots)


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_node(module: str, params: str):
    from rhothetaphi_ros.processes import python_process

    process = python_process(
        ["-m", module, "--ros-args", "--params-file", str(CONFIG / params)],
        name=module.rsplit(".", 1)[-1],
    )
    process.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
    return process


def soak(duration: float, retarget_period: float, sample_period: float) -> dict:
    from rhothetaphi_bringup.param_set import ParamSetError, set_parameters

    simulator = start_node("rhothetaphi_sim.simulator_node", "simulator.yaml")
    controller = start_node("rhothetaphi_control.controller_node", "controller.yaml")
    nodes = {"simulator": simulator, "controller": controller}
    samples = {name: [] for name in nodes}  # (t, rss MB)
    retargets = failed_retargets = 0
    started = time.monotonic()
    next_sample = next_retarget = started
    goal = 0.6
    try:
        while (now := time.monotonic()) - started < duration:
            for name, process in nodes.items():
                if process.proc.poll() is not None:
                    raise RuntimeError(f"{name} exited during the soak:\n{process.output()}")
            if now >= next_sample:
                for name, process in nodes.items():
                    samples[name].append((now - started, rss_mb(process.proc.pid)))
                next_sample += sample_period
            if now >= next_retarget and now - started > 5.0:
                try:
                    outcome = set_parameters("/controller", [("y_goal", f"[{goal}]")], timeout=5)
                    retargets += 1
                    failed_retargets += not outcome.successful
                except ParamSetError:
                    failed_retargets += 1
                goal = 1.1 - goal
                next_retarget += retarget_period
            time.sleep(0.2)
        cpu = {name: cpu_seconds(p.proc.pid) for name, p in nodes.items()}
    finally:
        codes = {name: p.stop(signal.SIGINT, timeout=20) for name, p in nodes.items()}
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped") or {}
    ready = {
        name: (p.last_json(lambda r: r.get("event") == "ready") or {}).get("scheduling")
        for name, p in nodes.items()
    }
    return {
        "duration": duration,
        "samples": samples,
        "cpu": cpu,
        "codes": codes,
        "statistics": statistics,
        "scheduling": ready,
        "retargets": retargets,
        "failed_retargets": failed_retargets,
    }


def growth(samples: list[tuple[float, float]]) -> tuple[float, float, float]:
    """(RSS after warm-up, RSS at the end, growth) in MB."""
    after = [rss for t, rss in samples if t >= WARM_UP] or [samples[-1][1]]
    return after[0], samples[-1][1], samples[-1][1] - after[0]


def report(result: dict, cpu_load: int) -> str:
    stats = result["statistics"]
    ticks, missed = stats.get("ticks", 0), stats.get("missed", 0)
    missed_percent = 100.0 * missed / max(ticks + missed, 1)
    latency = stats.get("latency", {})
    lines = [
        f"# soak: {result['duration']:.0f} s realtime, {cpu_load} CPU hogs beside it, "
        f"{datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}",
        f"# scheduling: {result['scheduling']}",
        f"{'node':<11} {'RSS@60s MB':>10} {'RSS end MB':>10} {'growth MB':>10} "
        f"{'target':>7} {'CPU s':>7} {'CPU %':>6}",
    ]
    verdicts = []
    for name, samples in result["samples"].items():
        start, end, grown = growth(samples)
        ok = grown < RSS_GROWTH_TARGET_MB
        verdicts.append(ok)
        cpu = result["cpu"][name]
        lines.append(
            f"{name:<11} {start:10.1f} {end:10.1f} {grown:10.2f} "
            f"{'< 5':>7} {cpu:7.1f} {100.0 * cpu / result['duration']:6.1f}"
            + ("" if ok else "  MISSED")
        )
    ok = missed_percent < MISSED_TARGET_PERCENT
    verdicts.append(ok)
    lines += [
        f"ticks {ticks}, missed {missed} ({missed_percent:.3f} %, target < "
        f"{MISSED_TARGET_PERCENT} %){'' if ok else '  MISSED'}; late {stats.get('late')}; "
        f"brakes {stats.get('brakes')}; slips {stats.get('slips')}",
        f"round trip p50 {latency.get('p50_ms', float('nan')):.3f} ms, "
        f"p99 {latency.get('p99_ms', float('nan')):.3f} ms, "
        f"max {latency.get('max_ms', float('nan')):.2f} ms over {latency.get('count', 0)} commands",
        f"re-targets {result['retargets']} ({result['failed_retargets']} failed); "
        f"exit codes {result['codes']}",
        f"verdict: {'all targets met' if all(verdicts) else 'a target MISSED'}",
    ]
    return "\n".join(lines)


def write_section(text: str, path: Path = PERFORMANCE) -> None:
    """Replace (or append) the soak section of docs/PERFORMANCE.md."""
    section = (
        f"{BEGIN}\n## Soak: the realtime loop for 10 minutes\n\n"
        f"`python benchmarks/bench_soak.py` (`make bench-soak`, not in CI):\n\n"
        f"```text\n{text}\n```\n{END}"
    )
    old = path.read_text() if path.exists() else "# Performance\n"
    if BEGIN in old and END in old:
        head, rest = old.split(BEGIN, 1)
        new = head + section + rest.split(END, 1)[1]
    else:
        new = old.rstrip("\n") + "\n\n" + section + "\n"
    path.write_text(new)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="s (default 600)")
    parser.add_argument("--retarget-period", type=float, default=10.0)
    parser.add_argument("--sample-period", type=float, default=5.0)
    parser.add_argument("--cpu-load", type=int, default=0, help="CPU hogs beside the loop")
    parser.add_argument("--no-write", action="store_true", help="do not touch PERFORMANCE.md")
    args = parser.parse_args(argv)
    from rhothetaphi_ros.ros_domain import ensure_domain

    ensure_domain()
    hog = "import time\nend = time.monotonic() + {0}\nwhile time.monotonic() < end: pass"
    hogs = [
        subprocess.Popen([sys.executable, "-c", hog.format(args.duration + 120)])
        for _ in range(args.cpu_load)
    ]
    try:
        result = soak(args.duration, args.retarget_period, args.sample_period)
    finally:
        for process in hogs:  # by PID
            process.kill()
            process.wait(timeout=10)
    text = report(result, args.cpu_load)
    print(text, flush=True)
    if not args.no_write:
        write_section(text)
        print(f"wrote the soak section of {PERFORMANCE}")
    return 0 if "all targets met" in text else 1


if __name__ == "__main__":
    sys.exit(main())
