"""The machine's own stall floor: a bare sleep loop on the realtime simulator's schedule.

    python benchmarks/sleep_probe.py --rate 1000 --duration 10 [--priority 50]

No ROS, no messages: the process sets itself up as the nodes do (mlockall, SCHED_FIFO
`--priority` through node_runtime, gc frozen), then sleeps until each publish tick of a
RealtimeSchedule (dt 1 ms, the simulator's counter of missed and late ticks) and wakes.  What
it misses, the loop would miss with zero work: it is the scheduler's and the machine's share
(other processes, a shared host) of every loop row.  Prints one JSON line: wake-up lateness
(wake time - tick due) p50 / p99 / max, ticks, missed, late.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time

from rhothetaphi_ros.age_log import AgeLog
from rhothetaphi_ros.node_runtime import lock_memory, set_realtime_priority
from rhothetaphi_sim.timing import RealtimeSchedule

DT = 0.001  # s
MAX_WAIT = 0.05  # s, as the nodes' longest sleep


def probe(rate: float, duration: float) -> dict:
    k = max(round(1.0 / (rate * DT)), 1)
    lateness = AgeLog()
    start = time.monotonic()
    schedule = RealtimeSchedule(DT, k, start)
    steps = 0
    end = start + duration
    while True:
        now = time.monotonic()
        if now >= end:
            break
        due = schedule.deadline()
        target = schedule.tick(now, steps)
        if target is not None:
            lateness.add(round((now - due) * 1e9))
            steps = target
            continue
        time.sleep(min(due - now, MAX_WAIT))
    return {
        "event": "stopped",
        "rate": rate,
        "duration": time.monotonic() - start,
        "wake_lateness": lateness.summary(),
        "ticks": schedule.ticks,
        "missed": schedule.missed,
        "late": schedule.late,
        "slips": schedule.slips,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=1000.0)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority, 0 = normal")
    args = parser.parse_args(argv)
    memory = lock_memory(True)
    scheduling = set_realtime_priority(args.priority)
    gc.collect()
    gc.freeze()
    result = probe(args.rate, args.duration)
    result.update(scheduling=scheduling.summary, memory=memory.summary)
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
