"""py-spy over a running lockstep loop: where the controller's and the simulator's Python
time goes, per control step (issue 10 item 2, cross-check of loop_cost.py).

    pip install py-spy   # into .venv, for profiling only
    python benchmarks/profile_lockstep.py [--seconds 8] [--rate 500]

Starts the two nodes as bench_loop.py does (lockstep, normal scheduling, ControllerState on
every sample), releases the simulator and samples both processes with `py-spy record
--nonblocking --format raw` (Python threads only: Fast DDS's own threads have no Python
frames and are not in these numbers; idle waits are not sampled).  Each sample's stack is put
in the first category, from the leaf down, whose frame it holds; the share of samples times
the process's CPU per step (/proc) gives us per step.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bench_loop  # noqa: E402 - reserves the ROS domain

#: (category, frame substrings that must all be in the stack), most specific first.
CONTROLLER_CATEGORIES = (
    ("compute (Controller.compute)", ("compute (rhothetaphi_control/controller.py",)),
    ("ControllerState publish", ("_publish_state", "publish (rclpy/publisher.py")),
    ("ControllerState fill", ("_publish_state",)),
    ("command publish", ("_publish_command", "publish (rclpy/publisher.py")),
    ("command fill", ("_publish_command",)),
    ("name matching + validation (JointStateReader.read)", ("read (rhothetaphi_control/",)),
    ("bookkeeping (rest of _on_joint_state)", ("_on_joint_state",)),
    ("deserialise: message __init__ under spin_once", ("/msg/_",)),
    ("executor: native spin_once (wake-up, take, deserialise, dispatch)", ("run (",)),
)
SIMULATOR_CATEGORIES = (
    ("plant advance (integration)", ("advance (rhothetaphi_sim/plant.py",)),
    ("JointState + /clock publish", ("publish_state", "publish (rclpy/publisher.py")),
    ("JointState fill", ("publish_state",)),
    ("validate_command", ("validate_command",)),
    ("rest of _on_command (tag, latency, watchdog)", ("_on_command",)),
    ("deserialise: message __init__ under spin_once", ("/msg/_",)),
    ("executor: native spin_once (wake-up, take, deserialise, dispatch)", ("run (",)),
)


def categorise(raw: Path, categories) -> Counter:
    counts: Counter = Counter()
    for line in raw.read_text().splitlines():
        stack, _, number = line.rpartition(" ")
        if not number.isdigit():
            continue
        frames = stack.split(";")
        name = "other (loop, logging, timers)"
        for category, needles in categories:
            if all(any(needle in frame for frame in frames) for needle in needles):
                name = category
                break
        counts[name] += int(number)
    return counts


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="sampling time")
    parser.add_argument("--rate", type=float, default=500.0, help="py-spy samples per second")
    args = parser.parse_args(argv)
    pyspy = shutil.which("py-spy")
    if pyspy is None:
        print("py-spy not found: `pip install py-spy` into .venv (profiling only)")
        return 2
    folder = Path(tempfile.mkdtemp(prefix="profile_lockstep-"))
    simulator, controller = bench_loop.run_pair(
        {"mode": "lockstep", "duration": 3600.0, "loop_qos": "best_effort"},
        {"loop_qos": "best_effort", "realtime_priority": 0, "state_publish_divider": 1},
    )
    try:
        bench_loop.release()
        time.sleep(1.0)
        procs, cpu0 = {}, {}
        for node in (simulator, controller):
            cpu0[node.name] = bench_loop.cpu_seconds(node.proc.pid)
            procs[node.name] = subprocess.Popen(
                [pyspy, "record", "--nonblocking", "--format", "raw", "-r", str(int(args.rate)),
                 "-d", str(int(args.seconds)), "-o", str(folder / f"{node.name}.txt"),
                 "-p", str(node.proc.pid)],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
        started = time.monotonic()
        load = os.getloadavg()
        for name, proc in procs.items():
            _, err = proc.communicate(timeout=args.seconds + 60)
            if proc.returncode:
                print(f"py-spy on {name} failed: {err.strip()[-500:]}")
                return 1
        wall = time.monotonic() - started
        cpu = {
            node.name: bench_loop.cpu_seconds(node.proc.pid) - cpu0[node.name]
            for node in (simulator, controller)
        }
    finally:
        bench_loop.stop(controller)
        sim_stats = bench_loop.stop(simulator)
    steps = sim_stats["published"]
    rate = steps / max(sim_stats["wall_time"], 1e-9)
    print(
        f"lockstep, {rate:.0f} steps/s over the run; py-spy {args.rate:.0f} Hz for "
        f"{args.seconds:.0f} s; load average {'/'.join(f'{x:.2f}' for x in load)}\n"
    )
    for name, categories in (
        ("controller", CONTROLLER_CATEGORIES),
        ("simulator", SIMULATOR_CATEGORIES),
    ):
        counts = categorise(folder / f"{name}.txt", categories)
        total = sum(counts.values()) or 1
        cpu_per_step = 1e6 * cpu[name] / (rate * wall)  # us, all threads
        sampled_us = 1e6 * total / args.rate / (rate * args.seconds)
        print(
            f"| {name}: {total} samples (main thread {sampled_us:.0f} us/step sampled); "
            f"process CPU {cpu_per_step:.0f} us/step, all threads | share | ~us of CPU/step |"
        )
        print("| --- | ---: | ---: |")
        for category, count in counts.most_common():
            print(
                f"| {category} | {100 * count / total:.1f} % | {cpu_per_step * count / total:.0f} |"
            )
        print()
    print(
        "~us of CPU per step = share of the main thread's samples x the process CPU per step "
        "(/proc, all threads): an estimate, since Fast DDS's own threads (not sampled) are "
        "spread over the rows, and py-spy counts a runnable-but-preempted thread as active "
        "(the sampled main-thread time exceeds the CPU time under load)."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
