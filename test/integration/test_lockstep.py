"""Simulator and controller as separate processes in lockstep: convergence on the paper's
experiment, live re-targeting through SetParameters, rejected values, determinism, rogue
commands, agreement with the offline closed loop."""

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import (  # noqa: E402
    CONTROLLER_YAML,
    SIMULATOR_YAML,
    CommandRelay,
    Observer,
    final_statistics,
    lockstep_record,
    lockstep_run_under_flood,
    release_lockstep_and_wait_for_end,
    set_parameters,
    settled_at,
    start_controller,
    start_simulator,
    stop_cleanly,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
RUN_DURATION = 3.0  # s of simulation time of the determinism runs


def test_converges_retargets_live_and_rejects_bad_values():
    observer = Observer()
    simulator = start_simulator(mode="lockstep", lockstep_resend_period=0.05)
    controller = start_controller()
    try:
        stamp, msg = observer.wait_for(
            settled_at(0.5), timeout=90, what="convergence on the paper's experiment"
        )
        assert stamp <= 20e9, f"converged only at t = {stamp * 1e-9} s"
        alpha1 = observer.joint_states[-1][1][0]
        assert alpha1 == pytest.approx(-0.699, abs=5e-3)  # the minimum on the starting side

        rejected = {
            ("y_goal", "[.nan]"): "not finite",
            ("y_goal", "[0.5, 0.6]"): "wrong length",
            ("y_goal", "[5.0]"): "outside the reach",
            ("y_weights", "[-1.0]"): "negative",
            ("control_rate", "1000.0"): "read-only",
            ("damping.zeta", "-1.0"): "range",
        }
        for (name, text), words in rejected.items():
            successful, message = set_parameters("/controller", **{name: text})
            assert not successful, message
            assert message.startswith("Setting parameter failed: ") and words in message, message
        # Atomic: a good goal with a bad weight changes nothing.
        successful, message = set_parameters(
            "/controller", y_goal="[0.6]", z_weights="[10.0, -5.0]"
        )
        assert message.startswith("Setting parameters failed: "), message
        assert not successful and "z_weights" in message and "negative" in message, message
        _, after = observer.wait_for(lambda s, m: True, timeout=10, what="a state after refusals")
        assert list(after.y_goal) == [0.5]

        assert set_parameters("/controller", y_goal="[0.6]") == (True, "Set parameter successful")
        changed, _ = observer.wait_for(
            lambda s, m: list(m.y_goal) == [0.6], timeout=10, what="the new goal in force"
        )
        settled, _ = observer.wait_for(
            settled_at(0.6), timeout=90, what="re-convergence on y1 = 0.6"
        )
        assert settled - changed <= 20e9
    finally:
        observer.close()
        stop_cleanly(controller, sig=__import__("signal").SIGTERM)
        stop_cleanly(simulator)


def lockstep_run(rogue: bool):
    observer = Observer(rogue_period=0.0005 if rogue else None)
    simulator = start_simulator(
        mode="lockstep", hold_at=0.0, duration=RUN_DURATION, lockstep_resend_period=0.05
    )
    controller = start_controller()
    try:
        statistics = release_lockstep_and_wait_for_end(observer, simulator, RUN_DURATION)
    finally:
        observer.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    return statistics, lockstep_record(observer.joint_states), observer.rogue_sent


def test_lockstep_runs_are_identical_ignore_rogue_commands_and_match_offline():
    from rhothetaphi_bringup.offline import load_setup, run_closed_loop

    clean_stats, clean, _ = lockstep_run(rogue=False)
    rogue_stats, rogue, rogue_sent = lockstep_run(rogue=True)

    samples = round(RUN_DURATION / 0.002) + 1
    assert clean.shape == rogue.shape == (samples, 9)
    np.testing.assert_array_equal(clean, rogue)  # bit for bit, rogue commands or not
    assert rogue_sent > 100
    assert rogue_stats["wrong_length"] > 0 and rogue_stats["non_finite"] > 0
    assert clean_stats["wrong_length"] == clean_stats["non_finite"] == 0

    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    offline = run_closed_loop(robot, parameters, settings, RUN_DURATION)
    # Bit for bit: the offline loop is the simulator's Plant under the controller's model
    # (on main it integrated the description's generic model: ~1e-15 apart).
    assert offline.models == ("closed_form", "closed_form")
    np.testing.assert_array_equal(clean[:, 0:3], offline.q)
    np.testing.assert_array_equal(clean[:, 3:6], offline.qd)
    # JointState.effort is what was applied over the step before the state.
    np.testing.assert_array_equal(clean[1:, 6:9], offline.effort[:-1])
    assert np.abs(clean[-1, :3] - clean[0, :3]).max() > 0.1  # the arm did move


def assert_equals_offline(joint_states, duration: float) -> None:
    """Every state of a lockstep run (first copy of each stamp) equals the offline loop's."""
    from rhothetaphi_bringup.offline import load_setup, run_closed_loop

    states = {}
    for stamp, position, velocity, effort in joint_states:
        states.setdefault(stamp, np.array(position + velocity + effort))
    record = np.array([states[s] for s in sorted(states)])
    assert record.shape == (round(duration / 0.002) + 1, 9)
    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    offline = run_closed_loop(robot, parameters, settings, duration)
    np.testing.assert_array_equal(record[:, 0:3], offline.q)
    np.testing.assert_array_equal(record[:, 3:6], offline.qd)


def test_a_lost_answer_changes_nothing_in_a_lockstep_run():
    """The answer to the state at t = 1 s is lost on its way (a relay drops it).  The
    simulator publishes that state again after lockstep_resend_period; meanwhile the
    controller's state_timeout (0.1 s) has passed.  The run must still equal the offline loop
    (on main the controller's watchdog sent zero effort tagged with that very stamp and the
    simulator integrated a period with it)."""
    duration = 2.0
    lost = 1_000_000_000
    observer = Observer()
    relay = CommandRelay("/relay/commands", drop_stamps_ns=[lost])
    simulator = start_simulator(
        mode="lockstep", hold_at=0.0, duration=duration, lockstep_resend_period=0.3
    )
    controller = start_controller(ros_args=["-r", "/effort_controller/commands:=/relay/commands"])
    try:
        statistics = release_lockstep_and_wait_for_end(observer, simulator, duration)
    finally:
        observer.close()
        relay.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    assert relay.dropped == [lost]
    assert statistics["resends"] >= 1
    assert_equals_offline(observer.joint_states, duration)


def test_a_flood_of_rejected_commands_changes_nothing_and_starves_no_service():
    """Another process floods the command topic with wrong-length commands as fast as it
    can.  The lockstep run still equals the offline loop, and the simulator's parameter
    service answers promptly during the flood (on main: 49 resends of 0.5 s, y1 off by 1e-6,
    and a second run stopped with '/simulator did not answer a parameter change in 10 s')."""
    duration = 2.0
    observer = Observer()
    simulator = start_simulator(mode="lockstep", hold_at=0.0, duration=duration)
    controller = start_controller()
    try:
        statistics, answered_in, flood = lockstep_run_under_flood(
            observer, simulator, lambda: final_statistics(simulator, timeout=90), duration
        )
    finally:
        observer.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    print(f"flood: {flood}; simulator: {statistics}; hold_at answered in {answered_in} s")
    assert answered_in < 2.0, answered_in  # on main: no answer within 5 s
    assert statistics["wrong_length"] > 1000
    assert_equals_offline(observer.joint_states, duration)
