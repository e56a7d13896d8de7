"""`make bench`: run every benchmark of the project and write docs/PERFORMANCE.md.

Each benchmark prints its own tables, with its reference measured in the same run (Pinocchio
for the model, a reference computation for the controller, the targets for the loop).  This
script runs them one after the other (never two at once: they would share the 2 cores),
collects what they print, and writes one report with the machine and the date.

    python benchmarks/run_all.py [--quick]
        [--only model,controller,offline_step,recorder,plant,loop,loop_panda]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

#: name -> (script, arguments for a full run, arguments for --quick, what it measures)
BENCHMARKS = {
    "model": (
        "bench_model.py",
        [],
        ["--quick"],
        "Dynamics per call (us) against Pinocchio's crba / rnea / aba / computeCoriolisMatrix",
    ),
    "controller": (
        "bench_controller.py",
        [],
        ["--quick"],
        "Controller compute per step (us), each damping mode",
    ),
    "offline_step": (
        "bench_offline_step.py",
        ["--robot", "panda", "--duration", "10"],
        ["--robot", "panda", "--rounds", "2"],
        "Offline closed loop (no ROS), Panda: steps per CPU second with the controller's fast "
        "path against its reference (compute_reference), same run",
    ),
    "recorder": (
        "bench_recorder.py",
        [],
        ["--quick"],
        "Recorder: rosbags Writer.write per message against a plain file write",
    ),
    "plant": (
        "bench_plant.py",
        [],
        ["--quick"],
        "Plant step cost (us) of each plant_model (ours, MuJoCo) beside pin.aba and mj_step",
    ),
    "loop": (
        "bench_loop.py",
        ["--priority", "0", "50"],
        ["--duration", "10", "--priority", "0", "50"],
        "ROS 2 loop between processes and in one process (composed) beside its floor (bare "
        "rclpy ping-pong) and the sleep probe: latency, missed ticks, CPU per message; "
        "lockstep rate",
    ),
    "loop_panda": (
        "bench_loop.py",
        ["--robot", "panda", "--rates", "1000", "--priority", "0", "50"],
        ["--robot", "panda", "--rates", "1000", "--duration", "10", "--priority", "50"],
        "The same loop on the Franka Panda (config/panda/: pose goal, prioritized, joint "
        "centring; model_backend auto = pinocchio where installed) at 1 kHz",
    ),
}


def machine_description() -> list[str]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy

    try:
        import pinocchio

        pin_version = pinocchio.__version__
    except ImportError:
        pin_version = "not installed"
    return [
        f"- date: {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}",
        f"- CPU: {cpu}, {os.cpu_count()} cores; {platform.system()} {platform.release()}",
        f"- Python {platform.python_version()}, numpy {numpy.__version__}, Pinocchio {pin_version}",
    ]


def run(name: str, quick: bool) -> tuple[str, int, float]:
    script, full_args, quick_args, _ = BENCHMARKS[name]
    argv = [sys.executable, str(HERE / script), *(quick_args if quick else full_args)]
    started = time.monotonic()
    result = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, check=False)
    elapsed = time.monotonic() - started
    output = result.stdout.strip()
    if result.returncode != 0:
        output += f"\n\n(exit {result.returncode})\n{result.stderr.strip()[-3000:]}"
    return output, result.returncode, elapsed


def as_markdown(output: str) -> str:
    """A benchmark's printout for the report: markdown tables as they are, the rest fenced."""
    if "| ---" in output:
        return output
    return f"```text\n{output}\n```"


#: the markers of the "Studies on Dask" section (kept, like the soak's)
STUDY_SECTION = ("<!-- study-scale: measured by hand, see its text -->", "<!-- /study-scale -->")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (fewer repeats)")
    parser.add_argument(
        "--only",
        default=",".join(BENCHMARKS),
        help=f"comma-separated subset of {', '.join(BENCHMARKS)}",
    )
    parser.add_argument("--output", type=Path, default=REPO / "docs" / "PERFORMANCE.md")
    args = parser.parse_args(argv)
    selected = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = [name for name in selected if name not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark {', '.join(unknown)} (known: {', '.join(BENCHMARKS)})")

    sections = [
        "# Performance",
        "",
        "Written by `make bench` (`benchmarks/run_all.py`); every table is measured in "
        "one run, side by side with its reference.",
        "",
        "## Machine",
        "",
        *machine_description(),
        "",
    ]
    status = 0
    for name in selected:
        print(f"== {name}: {BENCHMARKS[name][3]}", flush=True)
        output, code, elapsed = run(name, args.quick)
        print(output, flush=True)
        status = status or code
        sections += [
            f"## {name.capitalize()}: {BENCHMARKS[name][3]}",
            "",
            f"`python benchmarks/{BENCHMARKS[name][0]}` ({elapsed:.0f} s"
            f"{', quick' if args.quick else ''}):",
            "",
            as_markdown(output),
            "",
        ]
    args.output.parent.mkdir(parents=True, exist_ok=True)
    # The soak section (`make bench-soak`, 10 minutes) and the study scaling section (measured
    # by hand, docs/PERFORMANCE.md says how) are kept from the previous report.
    from bench_soak import BEGIN, END

    previous = args.output.read_text() if args.output.exists() else ""
    for begin, end in ((BEGIN, END), STUDY_SECTION):
        if begin in previous and end in previous:
            sections += [begin + previous.split(begin, 1)[1].split(end, 1)[0] + end, ""]
    args.output.write_text("\n".join(sections) + "\n")
    print(f"wrote {args.output}")
    return status


if __name__ == "__main__":
    sys.exit(main())
