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
