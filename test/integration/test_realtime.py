"""Realtime mode across processes: a killed controller leads to zero effort after the
command timeout, a restarted one takes over without restarting the simulator; ~/reset."""

import time

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import START, Observer, start_controller, start_simulator, stop_cleanly  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
COMMAND_TIMEOUT = 0.05  # s, config/simulator.yaml


def effort_is_zero(record):
    return all(value == 0.0 for value in record[3])


def test_killed_controller_gives_zero_effort_and_a_new_one_takes_over():
    observer = Observer()
    simulator = start_simulator()
    first = start_controller(name="controller-1")
    second = None
    try:
        observer.wait_for_joint_state(
            lambda r: not effort_is_zero(r), timeout=20, what="effort from the first controller"
        )
        time.sleep(1.0)
        first.proc.kill()  # a crash: no goodbye
        killed_at = time.monotonic()
        observer.wait_for_joint_state(effort_is_zero, timeout=5, what="zero effort")
        reaction = time.monotonic() - killed_at
        # Never before the timeout; the upper bound is loose because this process reads the
        # states late when the machine is loaded (the exact timeout is unit-tested:
        # test/nodes/test_simulation_core.py, CommandWatchdog).
        assert COMMAND_TIMEOUT * 0.8 < reaction < 3.0, reaction
        simulator.wait_for_line(lambda line: "applying zero effort" in line, timeout=5)
        time.sleep(0.3)
        assert effort_is_zero(observer.joint_states[-1])  # stays zero with no controller

        second = start_controller(name="controller-2")
        simulator.wait_for_line(lambda line: "commands resumed" in line, timeout=20)
        start_stamp, start_state = observer.wait_for(
            lambda s, m: True, timeout=10, what="the second controller's state"
        )
        _, later = observer.wait_for(
            lambda s, m: s > start_stamp + 2e9, timeout=20, what="two seconds of control"
        )
        assert later.potential < 0.5 * start_state.potential  # driving toward the goal

        before = np.array(observer.joint_states[-1][1])
        assert np.abs(before - START).max() > 0.1  # far from the start before the reset
        response = observer.call_trigger("/simulator/reset")
        assert response.success and "reset to the initial state" in response.message
        observer.wait_for_joint_state(
            lambda r: np.allclose(r[1], START, atol=1e-3),
            timeout=2,
            what="the initial state again after the reset",
        )
    finally:
        observer.close()
        if second is not None:
            stop_cleanly(second)
        first.stop()
        print(f"--- {first.name} ---\n{first.output()}")
        stop_cleanly(simulator, sig=__import__("signal").SIGTERM)
