"""Realtime mode across processes: a killed controller brakes the arm after the command
timeout (held at rest, SimulatorStatus says so), a restarted one releases it without
restarting the simulator; ~/reset; the zero_effort action when chosen."""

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


def wait_for_status(observer, event, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with observer.lock:
            found = [s for s in observer.statuses if s[2] == event]
        if found:
            return found[-1]
        time.sleep(0.02)
    raise TimeoutError(f"no status {event!r} within {timeout} s: {observer.statuses}")


def test_killed_controller_brakes_the_arm_and_a_new_one_takes_over():
    observer = Observer()
    simulator = start_simulator()
    first = start_controller(name="controller-1")
    second = None
    try:
        observer.wait_for_joint_state(
            # 60 s: in a make test run at load 9-14 the controller's first command came at
            # t = 10.4 s (discovery) and the observer had read only 3.5 s of states by 20 s
            lambda r: not effort_is_zero(r),
            timeout=60,
            what="effort from the first controller",
        )
        time.sleep(1.0)
        first.proc.kill()  # a crash: no goodbye
        killed_at = time.monotonic()
        braked_stamp, braked, _ = wait_for_status(observer, "brake")
        reaction = time.monotonic() - killed_at
        # The timeout runs from the last command the simulator got, which under load may come
        # well before the kill, so only the upper bound is checked here (loose: this process
        # reads the status late on a loaded machine); the exact timeout is unit-tested
        # (test/nodes/test_simulation_core.py, CommandWatchdog).
        assert braked and reaction < 3.0, reaction
        simulator.wait_for_line(lambda line: "brake engaged" in line, timeout=5)
        time.sleep(1.0)
        # Held where it was, at rest, under gravity, for the whole second (on main the arm
        # fell: alpha2 from 0.79 to -1.80 rad, x3 to its stop).
        with observer.lock:
            held = [r for r in observer.joint_states if r[0] > braked_stamp]
        assert len(held) > 100
        positions = np.array([r[1] for r in held])
        assert np.ptp(positions, axis=0).max() == 0.0
        assert all(max(map(abs, r[2])) == 0.0 and effort_is_zero(r) for r in held)

        second = start_controller(name="controller-2")
        simulator.wait_for_line(lambda line: "brake released" in line, timeout=20)
        assert wait_for_status(observer, "release")[1] is False
        start_stamp, start_state = observer.wait_for(
            lambda s, m: True, timeout=10, what="the second controller's state"
        )
        _, later = observer.wait_for(
            lambda s, m: s > start_stamp + 2e9, timeout=20, what="two seconds of control"
        )
        assert later.potential <= start_state.potential + 1e-9  # held near the goal

        before = np.array(observer.joint_states[-1][1])
        assert np.abs(before - START).max() > 0.1  # far from the start before the reset
        # The reset state may arrive (and the controller move the arm on) before the answer:
        # look from before the call.
        since = len(observer.joint_states)
        response = observer.call_trigger("/simulator/reset")
        assert response.success and "reset to the initial state" in response.message
        observer.wait_for_joint_state(  # 30 s: the observer of a 500 Hz stream may lag (a
            lambda r: np.allclose(r[1], START, atol=1e-3),  # make test run at load 10: > 2 s)
            timeout=30,
            since=since,
            what="the initial state again after the reset",
        )
    finally:
        observer.close()
        if second is not None:
            stop_cleanly(second)
        first.stop()
        print(f"--- {first.name} ---\n{first.output()}")
        stop_cleanly(simulator, sig=__import__("signal").SIGTERM)


def test_zero_effort_action_on_request():
    """command_timeout_action zero_effort: the old behaviour, chosen explicitly."""
    observer = Observer()
    simulator = start_simulator(command_timeout_action="zero_effort")
    controller = start_controller()
    try:
        observer.wait_for_joint_state(
            lambda r: not effort_is_zero(r), timeout=20, what="effort from the controller"
        )
        controller.proc.kill()
        wait_for_status(observer, "zero_effort")
        simulator.wait_for_line(lambda line: "applying zero effort" in line, timeout=5)
        observer.wait_for_joint_state(
            lambda r: effort_is_zero(r) and max(map(abs, r[2])) > 0.0,
            timeout=30,  # the observer of the 500 Hz stream may lag (load 9-14: > 5 s)
            what="the arm moving under zero effort",
        )
    finally:
        observer.close()
        controller.stop()
        stop_cleanly(simulator)


def test_a_stall_across_the_end_still_ends_the_run():
    """The simulator stops by itself at the first state at or past `duration`, whatever ticks
    a stall made it skip (the demo relies on it: it used to wait for the state just before
    the end, which a missed tick never published, and hung)."""
    import os
    import signal

    from rosutil import final_statistics

    simulator = start_simulator(duration=1.0, realtime_priority=0)
    try:
        time.sleep(0.85)  # about t = 0.85 s
        os.kill(simulator.proc.pid, signal.SIGSTOP)
        time.sleep(0.4)  # past the end, in the middle of a stall
        os.kill(simulator.proc.pid, signal.SIGCONT)
        statistics = final_statistics(simulator, timeout=10)
    finally:
        stop_cleanly(simulator)
    assert statistics["sim_time"] >= 1.0
    assert statistics["missed"] > 0
