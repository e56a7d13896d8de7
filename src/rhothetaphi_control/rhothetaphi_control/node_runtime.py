"""What both nodes need to run a loop: the executor choice and optional real-time scheduling."""

from __future__ import annotations

import os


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
