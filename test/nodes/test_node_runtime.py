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


def _flooded_subscription_and_a_service_request(context):
    """A node whose subscription holds 100 messages and whose service holds one request, all
    delivered before the first wait (in-process DDS): returns (node, the order of callbacks)."""
    import time

    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import Trigger

    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE
    )
    node = rclpy.create_node("fairness_probe", context=context, start_parameter_services=False)
    order = []
    node.create_subscription(Float64MultiArray, "flood", lambda msg: order.append("msg"), qos)

    def answer(request, response):
        order.append("service")
        response.success = True
        return response

    node.create_service(Trigger, "probe_service", answer)
    peer = rclpy.create_node("fairness_peer", context=context, start_parameter_services=False)
    publisher = peer.create_publisher(Float64MultiArray, "flood", qos)
    client = peer.create_client(Trigger, "probe_service")
    deadline = time.monotonic() + 10.0
    while publisher.get_subscription_count() < 1 or not client.service_is_ready():
        assert time.monotonic() < deadline, "the in-process endpoints did not match"
        time.sleep(0.01)
    for _ in range(100):
        publisher.publish(Float64MultiArray(data=[1.0, 2.0]))
    client.call_async(Trigger.Request())
    time.sleep(0.5)  # in-process delivery: everything is queued long before
    return node, order


def test_the_fair_executor_serves_a_service_beside_a_flood_whatever_the_timeouts():
    """The composed process spins with the controller's watchdog deadline as the timeout, a
    new value on every call: rclpy's SingleThreadedExecutor then starts a new wait on every
    call and hands out the first ready entity, the flooded subscription, 100 times before the
    service (on main: the request served 101st; under a lasting flood, never)."""
    rclpy = pytest.importorskip("rclpy")

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node, order = _flooded_subscription_and_a_service_request(context)
        executor = node_runtime.make_executor(fair=True, context=context)
        executor.add_node(node)
        for call in range(150):  # a timeout that differs on every call, as the loop's
            executor.spin_once(timeout_sec=0.05 - call * 1e-4)
            if "service" in order:
                break
        assert "service" in order and order.index("service") <= 1, order[:5]
        executor.shutdown()
    finally:
        rclpy.try_shutdown(context=context)
