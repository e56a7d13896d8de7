"""Scheduling and memory locking of the nodes (node_runtime): on by default, and a refusal
is one warning naming the fix, never an error."""

import os

import pytest
from rhothetaphi_ros.node_runtime import lock_memory, set_realtime_priority
from rhothetaphi_ros.ros_parameters import NODE_PARAMETERS

from rhothetaphi_ros import node_runtime


def test_controller_defaults_are_sched_fifo_50_with_memory_locked():
    defaults = {p.name: p.default for p in NODE_PARAMETERS}
    assert defaults["realtime_priority"] == 50
    assert defaults["lock_memory"] is True


def test_zero_priority_is_normal_scheduling_without_warning():
    result = set_realtime_priority(0)
    assert result.summary == "normal scheduling" and result.warning is None


def test_refused_sched_fifo_warns_with_the_fix_and_goes_on(monkeypatch):
    calls = []

    def refuse(tid, policy, param):
        calls.append(policy)
        if policy == os.SCHED_FIFO:
            raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    result = set_realtime_priority(50)
    assert result.summary == "normal scheduling"
    assert "SCHED_FIFO 50 refused (Operation not permitted)" in result.warning
    assert "rtprio" in result.warning and "CAP_SYS_NICE" in result.warning
    assert "realtime_priority: 0" in result.warning


def test_refused_memory_lock_warns_with_the_fix(monkeypatch):
    class FakeLibc:
        @staticmethod
        def mlockall(flags):
            assert flags == 3  # MCL_CURRENT | MCL_FUTURE
            return -1

    monkeypatch.setattr(node_runtime.ctypes, "CDLL", lambda *a, **k: FakeLibc())
    monkeypatch.setattr(node_runtime.ctypes, "get_errno", lambda: 12)
    result = lock_memory(True)
    assert result.summary == "memory not locked"
    assert "mlockall" in result.warning and "memlock" in result.warning
    assert "CAP_IPC_LOCK" in result.warning and "lock_memory: false" in result.warning


def test_lock_memory_disabled_does_nothing():
    assert lock_memory(False).warning is None


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to grant SCHED_FIFO here")
def test_granted_sched_fifo_in_a_child_process():
    import subprocess
    import sys

    code = (
        "import os, sys; from rhothetaphi_ros.node_runtime import set_realtime_priority;"
        "r = set_realtime_priority(50); print(r.summary);"
        "sys.exit(0 if os.sched_getscheduler(0) == os.SCHED_FIFO else 1)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
        timeout=30,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("SCHED_FIFO priority 50")


def test_throttle_lets_one_line_through_per_period(monkeypatch):
    from rhothetaphi_ros.node_runtime import Throttle

    now = [100.0]
    monkeypatch.setattr(node_runtime.time, "monotonic", lambda: now[0])
    throttle = Throttle(1.0)
    assert throttle() and not throttle()
    now[0] = 100.9
    assert not throttle()
    now[0] = 101.0
    assert throttle() and not throttle()
