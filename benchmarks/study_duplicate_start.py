"""How often a second /simulator or /controller is refused beside a running pair.

    ROS_DOMAIN_ID=121 python benchmarks/study_duplicate_start.py --trials 10 [--load 4]
        [--discovery-wait S] [--watch S] [--nodes simulator controller]

Starts a simulator and a controller (the shipped parameter files, realtime), then `--trials`
times per node a second instance of the same name, and counts what became of it: refused at
its start-up check (exit 2 before its ready line), refused once running (exit 2 after it:
the newcomer watch), or still running `--watch` s after its ready line (a duplicate that got
through).  `--load N` runs N CPU-bound processes beside it (test/conftest.py's hogs, the load
of `make test-load`: 2 x cores).  `--discovery-wait S` is passed to the newcomers as
$RHOTHETAPHI_DISCOVERY_WAIT: a large one measures how long discovery of the running node
took ("seen after ... s"), the number a reliable wait must cover.  Prints one JSON line per
trial and a summary line.  The machine's load is printed with it: a shared VM's numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from rhothetaphi_ros.processes import python_process

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "src" / "rhothetaphi_bringup" / "config"
MODULES = {
    "simulator": ("rhothetaphi_sim.simulator_node", CONFIG / "simulator.yaml"),
    "controller": ("rhothetaphi_control.controller_node", CONFIG / "controller.yaml"),
}
HOG = "import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end: pass"
SEEN = re.compile(r"seen after ([0-9.]+) s")


def start(node: str, env: dict | None = None):
    module, params = MODULES[node]
    return python_process(
        ["-m", module, "--ros-args", "--params-file", str(params)], name=node, env=env
    )


def trial(node: str, env: dict, watch: float) -> dict:
    began = time.monotonic()
    process = start(node, env)
    outcome, ready_at = None, None
    try:
        deadline = began + 60.0
        while time.monotonic() < deadline:
            code = process.proc.poll()
            text = "\n".join(process.lines)
            if ready_at is None and '"event": "ready"' in text:
                ready_at = time.monotonic()
            if code is not None:
                outcome = f"exit {code}" + (" after ready" if ready_at else " before ready")
                break
            if ready_at is not None and time.monotonic() - ready_at >= watch:
                outcome = "running"
                break
            time.sleep(0.02)
        else:
            outcome = "no ready line in 60 s"
    finally:
        process.stop()
    text = "\n".join(process.lines)
    seen = SEEN.search(text)
    refused = outcome.startswith("exit 2") and "already running" in text
    return {
        "node": node,
        "outcome": outcome,
        "refused": refused,
        "seen_after": float(seen.group(1)) if seen else None,
        "ready_after": None if ready_at is None else round(ready_at - began, 3),
        "load": os.getloadavg()[0],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--load", type=int, default=0, help="CPU-bound processes beside it")
    parser.add_argument("--discovery-wait", type=float, default=None)
    parser.add_argument("--watch", type=float, default=8.0, help="s after ready to wait")
    parser.add_argument("--nodes", nargs="+", default=["simulator", "controller"])
    args = parser.parse_args()
    if "ROS_DOMAIN_ID" not in os.environ:
        parser.error("set ROS_DOMAIN_ID (a free domain)")
    env = (
        {}
        if args.discovery_wait is None
        else {"RHOTHETAPHI_DISCOVERY_WAIT": str(args.discovery_wait)}
    )
    hogs = [
        subprocess.Popen([sys.executable, "-c", HOG.format(seconds=3600)]) for _ in range(args.load)
    ]
    firsts = []
    try:
        for node in ("simulator", "controller"):
            first = start(node)
            first.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
            firsts.append(first)
        time.sleep(2.0)
        results = []
        for index in range(args.trials):
            for node in args.nodes:
                result = trial(node, env, args.watch)
                result["trial"] = index
                result["first_alive"] = all(f.proc.poll() is None for f in firsts)
                print(json.dumps(result), flush=True)
                results.append(result)
        for node in args.nodes:
            mine = [r for r in results if r["node"] == node]
            seen = sorted(r["seen_after"] for r in mine if r["seen_after"] is not None)
            print(
                json.dumps(
                    {
                        "summary": node,
                        "load_hogs": args.load,
                        "discovery_wait": args.discovery_wait,
                        "refused": sum(r["refused"] for r in mine),
                        "trials": len(mine),
                        "outcomes": sorted({r["outcome"] for r in mine}),
                        "seen_after_max": seen[-1] if seen else None,
                        "seen_after": seen,
                    }
                ),
                flush=True,
            )
    finally:
        for first in firsts:
            first.stop()
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
