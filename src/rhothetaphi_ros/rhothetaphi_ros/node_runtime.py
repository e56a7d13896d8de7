"""What both nodes need to run a loop: the executor choice, optional real-time scheduling,
and the shared life cycle of a node process (ready line, loop, clean stop, statistics)."""

from __future__ import annotations

import contextlib
import ctypes
import gc
import json
import math
import os
import signal
import sys
import time
from dataclasses import dataclass


class Throttle:
    """At most one log line per `period` s of a kind, decided with one clock read.

    rclpy's own `throttle_duration_sec` inspects the caller's frame on every call: 162 us per
    suppressed message (docs/LOOP_COST.md), paid by exactly the messages of a flood or of a
    loop that is already behind.
    """

    def __init__(self, period: float):
        self.period = period
        self._next = -math.inf

    def __call__(self) -> bool:
        """True (and the next `period` s are silenced) when a line may be logged now."""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.period
        return True


#: Longest wait at exit for reliable subscribers (a recorder, a test) to acknowledge the last
#: messages, s, over all publishers: a subscriber starved by CPU load acks late, and what is
#: not acknowledged when the process exits is lost.
FLUSH_TIMEOUT = 5.0


def flush_publishers(publishers, timeout: float = FLUSH_TIMEOUT) -> None:
    """Wait (at most `timeout` in all) until every reliable subscriber acknowledged what
    `publishers` sent."""
    from rclpy.duration import Duration

    deadline = time.monotonic() + timeout
    for publisher in publishers:
        remaining = max(deadline - time.monotonic(), 0.0)
        publisher.wait_for_all_acked(Duration(seconds=remaining))


def make_executor(fair: bool = False, context=None):
    """The executor of a node's loop.

    `fair` False: rclpy.experimental.EventsExecutor where present (the cheapest per message).
    It queues one event per arriving message, unbounded and first come first served, so a
    flood on a subscription delays a service request queued behind it for as long as the flood
    lasts (measured: the simulator's parameter service did not answer within 5 s).  `fair`
    True: a FairExecutor, the wait-set executor that serves every entity ready at one wait
    before it waits again, so a service is answered within one round whatever a subscription
    receives, and the backlog is bounded by the subscription's keep-last depth.

    Drive either with spin_once(timeout_sec=...) only: EventsExecutor.spin() without a timeout
    spins at 100 % CPU and runs no callback.  `context`: rclpy's default if None.
    """
    if fair:
        return make_fair_executor(context)
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return make_fair_executor(context)
    return EventsExecutor(context=context)


def make_fair_executor(context=None):
    """A SingleThreadedExecutor whose spin_once(timeout_sec=t) serves, one per call, every
    entity one wait found ready before it waits again, whatever `t` each call passes.

    rclpy's own (Jazzy) keeps the ready list of a wait only while every spin_once passes the
    same arguments: a new timeout starts a new wait, which hands out the first ready entity
    in its fixed order (timers, subscriptions, guards, clients, services).  A loop whose
    timeout varies (the composed process's: the controller's watchdog deadline, whenever no
    state came for 50 ms) then serves a flooded subscription on every call and a service
    only once the subscription's queue is empty (test/nodes/test_node_runtime.py: a request
    behind 100 queued messages was served 101st).  Here a call with other arguments finishes
    the last wait's list first; the new timeout applies to the next wait.
    """
    from rclpy.executors import SingleThreadedExecutor

    class FairExecutor(SingleThreadedExecutor):
        def wait_for_ready_callbacks(self, *args, **kwargs):
            if getattr(self, "_cb_iter", None) is not None:  # the last wait's list goes on
                self._last_args, self._last_kwargs = args, kwargs
            return super().wait_for_ready_callbacks(*args, **kwargs)

        def remove_node(self, node) -> None:
            super().remove_node(node)
            self._cb_iter = None  # no callback of a removed node from the last wait's list

    return FairExecutor(context=context)


#: Default SCHED_FIFO priority of the loop nodes (ros2_control's controller manager uses 50).
DEFAULT_REALTIME_PRIORITY = 50

#: What to do when the kernel refuses real-time scheduling or memory locking (one warning).
RT_FIX_HINT = (
    "grant it with an rtprio limit (`ulimit -r 99`, or `@realtime - rtprio 99` in "
    "/etc/security/limits.conf) or CAP_SYS_NICE (`setcap cap_sys_nice+ep` on the Python "
    "interpreter); set realtime_priority: 0 to run with normal scheduling without this warning"
)
MEMLOCK_FIX_HINT = (
    "grant it with a memlock limit (`ulimit -l unlimited`, or `@realtime - memlock unlimited` "
    "in /etc/security/limits.conf) or CAP_IPC_LOCK; set lock_memory: false to silence this"
)


@dataclass(frozen=True)
class SchedulingResult:
    """What set_realtime_priority / lock_memory did: `summary` for the ready line, and a
    `warning` (None when everything asked for was granted, or nothing was asked)."""

    summary: str
    warning: str | None = None


def set_realtime_priority(priority: int) -> SchedulingResult:
    """Put every thread of this process (DDS threads included) under SCHED_FIFO `priority`.

    0 leaves the scheduling alone.  Threads created later inherit the policy (the default
    pthread attributes inherit the creator's scheduling).  Never raises: without the
    privilege the node runs with normal scheduling and the result carries one warning naming
    the fix.  The kernel's real-time throttling (sched_rt_runtime_us) keeps a runaway loop
    from freezing the machine; no loop of ours busy-waits.
    """
    if priority <= 0:
        return SchedulingResult("normal scheduling")
    if not hasattr(os, "sched_setscheduler"):
        return SchedulingResult(
            "normal scheduling",
            f"SCHED_FIFO {priority} is not available on this system: running with normal "
            f"scheduling (the loop may miss ticks under CPU load)",
        )
    param = os.sched_param(int(priority))
    try:
        threads = [int(tid) for tid in os.listdir("/proc/self/task")]
    except OSError:
        threads = [0]
    try:
        for tid in threads:
            os.sched_setscheduler(tid, os.SCHED_FIFO, param)
    except OSError as error:
        normal_scheduling()  # back to normal for the threads already changed
        return SchedulingResult(
            "normal scheduling",
            f"real-time scheduling SCHED_FIFO {priority} refused ({error.strerror or error}): "
            f"running with normal scheduling, so the loop may miss ticks under CPU load; "
            f"{RT_FIX_HINT}",
        )
    return SchedulingResult(f"SCHED_FIFO priority {priority} on {len(threads)} threads")


def normal_scheduling() -> None:
    """Back to SCHED_OTHER for every thread of this process (e.g. before heavy plotting)."""
    if not hasattr(os, "sched_setscheduler"):
        return
    with contextlib.suppress(OSError):
        for tid in os.listdir("/proc/self/task"):
            os.sched_setscheduler(int(tid), os.SCHED_OTHER, os.sched_param(0))


_MCL_CURRENT, _MCL_FUTURE = 1, 2


def lock_memory(enabled: bool = True) -> SchedulingResult:
    """mlockall(MCL_CURRENT | MCL_FUTURE), like ros2_control's `lock_memory`: no page fault
    to disk in the loop.  Never raises; a refusal gives one warning naming the fix."""
    if not enabled:
        return SchedulingResult("memory not locked")
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        failed = libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0
        errno = ctypes.get_errno()
    except (OSError, AttributeError) as error:
        return SchedulingResult("memory not locked", f"mlockall is not available ({error})")
    if failed:
        return SchedulingResult(
            "memory not locked",
            f"locking the process memory (mlockall) refused ({os.strerror(errno)}): pages "
            f"may be swapped out and stall the loop; {MEMLOCK_FIX_HINT}",
        )
    return SchedulingResult("memory locked")


def restore_interrupt() -> None:
    """Let SIGINT interrupt this process (KeyboardInterrupt) even where it started ignored.

    A shell without job control (a script: ``bash -c 'rtp_run ... & kill -INT $!'``) starts
    background jobs with SIGINT ignored, and Python then leaves it ignored: the node would run
    on.  Every executable calls this first (ros2's own nodes get rclpy's handler at init)."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def start_nodes(makers, label: str, args=None, node_names=None):
    """Check the ROS arguments, initialise rclpy (no signal handlers of its own: run_node
    installs them), create the nodes (each ``make_node()`` in order) and refuse a second node
    of any of their names on the graph (the discovery wait once, for the first: the graph was
    watched just then).

    Before rclpy.init, every --params-file and -p rule is checked
    (parameter_files.check_ros_arguments: rcl would end a malformed one in an RCLError
    traceback), and a file section for none of `node_names` (default: [label]) is warned
    (``<label>: warning: <file>: section ...``); whatever rcl still refuses is one line too.

    Returns the nodes, or None after printing ``<label>: error: <reason>`` (a malformed
    parameter file or rule, a bad parameter, a missing file, a duplicate node: every one a
    ValueError or FileNotFoundError), destroying those created and shutting rclpy down: the
    caller then exits with code 2.  SIGINT (also where the shell started the process with it
    ignored, restore_interrupt) stops the start: nodes destroyed, exit 0 without a word; once
    the nodes exist it sets their stop_requested, so the caller's wait or loop ends at once
    (run_nodes: exit 0).
    """
    restore_interrupt()
    args = args if args is not None else sys.argv
    try:  # a SIGINT from here on ends the start quietly (exit 0)
        import rclpy
        from rclpy.impl.implementation_singleton import rclpy_implementation
        from rclpy.signals import SignalHandlerOptions

        from .parameter_files import check_ros_arguments
        from .ros_parameters import NamesakeGuard, refuse_duplicate_node

        warnings = check_ros_arguments(args, node_names or [label])
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except KeyboardInterrupt:
        if "rclpy" in sys.modules:
            sys.modules["rclpy"].try_shutdown()
        raise SystemExit(0) from None
    except (ValueError, rclpy_implementation.RCLError) as error:
        reason = " ".join(str(error).split())[:500]
        print(f"{label}: error: {reason}", file=sys.stderr, flush=True)
        return None
    for warning in warnings:
        print(f"{label}: warning: {warning}", file=sys.stderr, flush=True)
    nodes = []
    try:
        for make_node in makers:
            nodes.append(make_node())
            nodes[-1].namesake_guard = NamesakeGuard(nodes[-1])  # GraphWatch consults it
        for index, node in enumerate(nodes):
            # DuplicateNodeError is a ValueError: exit 2
            refuse_duplicate_node(node, wait=None if index == 0 else 0.0)
    except (ValueError, FileNotFoundError, KeyboardInterrupt) as error:
        if not isinstance(error, KeyboardInterrupt):
            print(f"{label}: error: {error}", file=sys.stderr, flush=True)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        if isinstance(error, KeyboardInterrupt):
            raise SystemExit(0) from None
        return None

    def request_stop(signum, frame):
        for node in nodes:
            node.stop_requested = True

    signal.signal(signal.SIGINT, request_stop)
    return nodes


def start_node(make_node, label: str, args=None):
    """One node's start_nodes: the node, or None (the caller exits with code 2)."""
    nodes = start_nodes([make_node], label, args)
    return None if nodes is None else nodes[0]


def print_statistics(node) -> None:
    """The node's statistics as one JSON line on stdout, with its name ("node")."""
    print(json.dumps({**node.statistics(), "node": node.get_fully_qualified_name()}), flush=True)


def stop_before_loop(nodes, code: int) -> int:
    """End a process whose loop never started (e.g. stopped while waiting for its robot):
    each node's statistics line as run_node prints it, the nodes destroyed, rclpy shut down;
    returns `code`."""
    import rclpy

    for node in nodes:
        if code == 0:
            print_statistics(node)
        node.destroy_node()
    rclpy.try_shutdown()
    return code


def run_node(
    node, realtime_priority: int, ready: dict, memory_lock: bool = True, fair: bool = False
) -> int:
    """Run `node` until SIGINT/SIGTERM (or until it stops by itself); return the exit code:
    0, or 2 when it stopped for an older node of its name (ros_parameters.GraphWatch).

    `node` provides stop_requested, run(executor), flush_publishers() and statistics().
    Locks the memory (`memory_lock`) and requests SCHED_FIFO `realtime_priority` (0 = normal
    scheduling), logging one warning for each that the system refuses.  Prints one JSON line
    {"event": "ready", "node": ..., "scheduling": ..., "memory": ..., **ready} once set up,
    and the node's statistics as one JSON line when it stops.  The garbage collector is
    frozen after set-up (it caused the worst loop stalls).
    """
    return run_nodes([(node, ready)], node.run, realtime_priority, memory_lock, fair)


def run_nodes(
    nodes, run, realtime_priority: int, memory_lock: bool = True, fair: bool = False
) -> int:
    """run_node for several nodes in one process on one executor (the component-container
    way): `nodes` are (node, ready) pairs, `run(executor)` is the loop that drives them all.

    SIGINT/SIGTERM set every node's stop_requested; the process stops when `run` returns.
    One ready line per node (in order) once all are set up, and one statistics line per node
    ({"event": "stopped", "node": ..., ...}) at the end; the scheduling and the memory lock
    are the process's, so every ready line names the same.
    """
    import rclpy

    def request_stop(signum, frame):
        for node, _ in nodes:
            node.stop_requested = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    exit_code = 0

    def stop_process(code: int) -> None:
        """A node's reason to end the whole process with `code` (an older namesake)."""
        nonlocal exit_code
        exit_code = max(exit_code, code)
        request_stop(None, None)

    for node, _ in nodes:
        node.stop_process = stop_process
    executor = make_executor(fair)
    for node, _ in nodes:
        executor.add_node(node)
    memory = lock_memory(memory_lock)
    scheduling = set_realtime_priority(realtime_priority)
    for result in (scheduling, memory):
        if result.warning:
            nodes[0][0].get_logger().warning(result.warning)
    for node, ready in nodes:
        print(
            json.dumps(
                {
                    "event": "ready",
                    "node": node.get_fully_qualified_name(),
                    "scheduling": scheduling.summary,
                    "memory": memory.summary,
                    **ready,
                }
            ),
            flush=True,
        )
    gc.collect()
    gc.freeze()
    try:
        run(executor)
    finally:
        # Stopping: a further SIGINT/SIGTERM (a supervisor's second signal while the last
        # messages are acknowledged) must not kill the process mid-teardown (exit -2).
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        for node, _ in nodes:
            node.flush_publishers()
        for node, _ in nodes:
            print_statistics(node)
        executor.shutdown(timeout_sec=1.0)
        for node, _ in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return exit_code
