"""The controller node's ROS-free bookkeeping: joint states by name, sample-and-hold, timeout."""

import math

import numpy as np
import pytest
from rhothetaphi_control.control_loop import (
    JointStateReader,
    SampleHold,
    StateRejectedError,
    StateWatchdog,
)

JOINTS = ("alpha1", "alpha2", "x3")


def test_any_order_and_extra_joints():
    reader = JointStateReader(JOINTS)
    q, qd = reader.read(
        ["x3", "gripper", "alpha1", "alpha2"], [3.0, 9.0, 1.0, 2.0], [30.0, 90.0, 10.0, 20.0]
    )
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [10.0, 20.0, 30.0])
    q, _ = reader.read(list(JOINTS), [4.0, 5.0, 6.0], [0.0, 0.0, 0.0])  # order changes
    np.testing.assert_array_equal(q, [4.0, 5.0, 6.0])


@pytest.mark.parametrize(
    ("names", "position", "velocity", "words"),
    [
        (["alpha1", "x3"], [0.0, 0.0], [0.0, 0.0], "no joint alpha2"),
        (list(JOINTS), [0.0, 0.0], [0.0, 0.0, 0.0], "3 names but 2 positions"),
        (list(JOINTS), [0.0, 0.0, 0.0], [], "0 velocities"),
        (list(JOINTS), [0.0, float("nan"), 0.0], [0.0, 0.0, 0.0], "not finite"),
        (["alpha1", "alpha2", "x3", "alpha2"], [0.0] * 4, [0.0] * 4, "alpha2 more than once"),
    ],
)
def test_unusable_states_are_rejected_with_the_reason(names, position, velocity, words):
    with pytest.raises(StateRejectedError, match=words):
        JointStateReader(JOINTS).read(names, position, velocity)


def test_sample_hold_at_the_control_rate():
    hold = SampleHold(500.0)  # 2 ms
    stamps = [0, 1_000_000, 2_000_000, 3_000_000, 4_000_000]  # states at 1 kHz
    assert [hold.due(s) for s in stamps] == [True, False, True, False, True]
    assert hold.due(0)  # time went backwards (a restarted simulator): sample at once
    every = SampleHold(500.0)
    assert all(every.due(2_000_000 * k) for k in range(5))


def test_state_watchdog():
    dog = StateWatchdog(0.1)
    assert dog.remaining(0.0) == math.inf and not dog.check(10.0)
    dog.state_arrived(1.0)
    assert dog.remaining(1.05) == pytest.approx(0.05)
    assert not dog.check(1.09) and dog.check(1.11) and not dog.check(2.0)
    assert dog.state_arrived(2.0) and dog.timeouts == 1
    with pytest.raises(ValueError, match="state_timeout"):
        StateWatchdog(0.0)


def stuck_monitor():
    from rhothetaphi_control.control_loop import HardStopMonitor

    from rhothetaphi_model import RhothetaphiClosedForm

    robot = RhothetaphiClosedForm()
    return HardStopMonitor(robot.joint_names, robot.lower_limits, robot.upper_limits, 1e-4)


PINNED = np.array([math.pi, math.pi / 4, 0.634])  # alpha1 on its +pi stop
AT_REST = np.zeros(3)
OFF = np.array([0.67])  # y - Y^f, m


def seconds(t):
    return round(t * 1e9)


def test_rest_on_a_hard_stop_away_from_the_goal_warns_once_per_episode():
    monitor = stuck_monitor()
    assert monitor.update(seconds(0.0), PINNED, AT_REST, OFF) is None
    assert monitor.update(seconds(1.9), PINNED, AT_REST, OFF) is None
    message = monitor.update(seconds(2.1), PINNED, AT_REST, OFF)
    assert "alpha1" in message and "upper" in message and "0.67" in message, message
    assert monitor.update(seconds(3.0), PINNED, AT_REST, OFF) is None  # once
    assert monitor.update(seconds(60.0), PINNED, AT_REST, OFF) is None
    assert monitor.warnings == 1
    # Off the stop: the episode ends; pinned again: a new episode warns again.
    assert monitor.update(seconds(61.0), PINNED - [0.1, 0, 0], AT_REST, OFF) is None
    assert monitor.update(seconds(62.0), PINNED, AT_REST, OFF) is None
    assert monitor.update(seconds(64.5), PINNED, AT_REST, OFF) is not None
    assert monitor.warnings == 2


def test_no_warning_when_moving_converged_off_the_stops_or_after_a_reset():
    monitor = stuck_monitor()
    moving = np.array([0.0, 0.2, 0.0])
    converged = np.array([5e-5])
    free = np.array([-0.7, math.pi / 4, 0.634])
    lower = np.array([0.3, -math.pi, 0.0])  # x3 on its lower stop
    for q, qd, error in ((PINNED, moving, OFF), (PINNED, AT_REST, converged), (free, AT_REST, OFF)):
        monitor.reset()
        for t in (0.0, 5.0, 10.0):
            assert monitor.update(seconds(t), q, qd, error) is None
    monitor.reset()
    monitor.update(seconds(0.0), lower, AT_REST, OFF)
    assert "x3" in monitor.update(seconds(2.5), lower, AT_REST, OFF)
    # A reset (e.g. a new goal) or time going backwards starts a new episode.
    monitor.reset()
    assert monitor.update(seconds(3.0), lower, AT_REST, OFF) is None
    assert monitor.update(seconds(1.0), lower, AT_REST, OFF) is None
    assert monitor.update(seconds(2.9), lower, AT_REST, OFF) is None
    assert monitor.update(seconds(3.1), lower, AT_REST, OFF) is not None
