"""What both nodes need to run a loop: the executor choice, optional real-time scheduling,
and the shared life cycle of a node process (ready line, loop, clean stop, statistics)."""

from __future__ import annotations

import gc
import json
import os
import signal


def make_executor():
    """rclpy.experimental.EventsExecutor where present, else the single-threaded executor.

    Drive it with spin_once(timeout_sec=...) only: EventsExecutor.spin() without a timeout
    spins at 100 % CPU and runs no callback.
    """
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor()
    return EventsExecutor()


def set_realtime_priority(priority: int) -> str:
    """Put every thread of this process (DDS threads included) under SCHED_FIFO `priority`.

    0 leaves the scheduling alone.  Returns what was done, or why not (no permission, not
    Linux); never raises, so a node runs without the privilege too.  The kernel's real-time
    throttling (sched_rt_runtime_us) keeps a runaway loop from freezing the machine.
    """
    if priority <= 0:
        return "normal scheduling"
    if not hasattr(os, "sched_setscheduler"):
        return "SCHED_FIFO not available on this system; normal scheduling"
    param = os.sched_param(int(priority))
    try:
        threads = [int(tid) for tid in os.listdir("/proc/self/task")]
    except OSError:
        threads = [0]
    try:
        for tid in threads:
            os.sched_setscheduler(tid, os.SCHED_FIFO, param)
    except (PermissionError, OSError) as error:
        return f"SCHED_FIFO {priority} refused ({error}); normal scheduling"
    return f"SCHED_FIFO priority {priority} on {len(threads)} threads"


def run_node(node, realtime_priority: int, ready: dict) -> int:
    """Run `node` until SIGINT/SIGTERM (or until it stops by itself); return the exit code 0.

    `node` provides stop_requested, run(executor), flush_publishers() and statistics().
    Prints one JSON line {"event": "ready", "node": ..., "scheduling": ..., **ready} once set
    up, and the node's statistics as one JSON line when it stops.  The garbage collector is
    frozen after set-up (it caused the worst loop stalls).
    """
    import rclpy

    def request_stop(signum, frame):
        node.stop_requested = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    executor = make_executor()
    executor.add_node(node)
    scheduling = set_realtime_priority(realtime_priority)
    print(
        json.dumps(
            {
                "event": "ready",
                "node": node.get_fully_qualified_name(),
                "scheduling": scheduling,
                **ready,
            }
        ),
        flush=True,
    )
    gc.collect()
    gc.freeze()
    try:
        node.run(executor)
    finally:
        node.flush_publishers()
        print(json.dumps(node.statistics()), flush=True)
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
