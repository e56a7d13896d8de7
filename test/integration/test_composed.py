"""The one-process mode (`composed`): SimulatorNode and ControllerNode in one process on one
executor.  Its lockstep run is bit-identical to the two-process run and equals the offline
loop to 1e-9 (as the two-process run does);
realtime converges, re-targets through /controller's parameter service and resets through
/simulator/reset; each node reads its own parameter file section, under a remapped name too;
SIGINT and SIGTERM stop both nodes with exit 0; a recorder gets every state."""

import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import (  # noqa: E402
    CONTROLLER_YAML,
    REPO,
    SIMULATOR_YAML,
    START,
    Observer,
    lockstep_record,
    lockstep_run_under_flood,
    node_statistics,
    release_lockstep_and_wait_for_end,
    set_parameters,
    settled_at,
    start_composed,
    start_controller,
    start_simulator,
    stop_cleanly,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
RUN_DURATION = 3.0  # s of simulation time of the identity runs


def wait_for_statistics(process, node: str, timeout: float) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        record = node_statistics(process, node)
        if record is not None:
            return record
        time.sleep(0.05)
    raise TimeoutError(f"no statistics of {node} within {timeout} s\n{process.output()}")


def composed_lockstep_run():
    observer = Observer()
    composed = start_composed(mode="lockstep", hold_at=0.0, duration=RUN_DURATION)
    try:
        observer.wait_connected(
            publishers={"/joint_states": 1, "/controller/state": 1},
            subscribers={"/joint_states": 2, "/effort_controller/commands": 1},
        )
        assert set_parameters("/simulator", hold_at="-1.0").successful
        statistics = wait_for_statistics(composed, "/simulator", timeout=90)
        observer.wait_for_joint_state(
            lambda r: r[0] == round(RUN_DURATION * 1e9),
            timeout=30,
            what="the final state",
            from_start=True,
        )
        # The simulator's duration ends the process, both nodes with it, by itself.
        deadline = time.monotonic() + 30
        while not composed.exited() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert composed.exited(), "the composed process did not end with its run"
    finally:
        observer.close()
        stop_cleanly(composed)
    controller_statistics = node_statistics(composed, "/controller")
    assert controller_statistics is not None, composed.output()
    return statistics, controller_statistics, lockstep_record(observer.joint_states)


def two_process_lockstep_run():
    observer = Observer()
    simulator = start_simulator(
        mode="lockstep", hold_at=0.0, duration=RUN_DURATION, lockstep_resend_period=0.05
    )
    controller = start_controller()
    try:
        release_lockstep_and_wait_for_end(observer, simulator, RUN_DURATION)
    finally:
        observer.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    return lockstep_record(observer.joint_states)


def test_composed_lockstep_is_bit_identical_to_two_processes_and_to_the_offline_loop():
    from rhothetaphi_bringup.offline import load_setup, run_closed_loop

    statistics, controller_statistics, composed = composed_lockstep_run()
    two_processes = two_process_lockstep_run()

    samples = round(RUN_DURATION / 0.002) + 1
    assert composed.shape == two_processes.shape == (samples, 9)
    np.testing.assert_array_equal(composed, two_processes)  # bit for bit
    assert statistics["published"] == samples
    assert controller_statistics["samples"] == samples

    # Bit for bit: the offline loop is the simulator's Plant under the controller's model.
    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    offline = run_closed_loop(robot, parameters, settings, RUN_DURATION)
    assert offline.models == ("closed_form", "closed_form")
    np.testing.assert_array_equal(composed[:, 0:3], offline.q)
    np.testing.assert_array_equal(composed[:, 3:6], offline.qd)
    # JointState.effort is what was applied over the step before the state.
    np.testing.assert_array_equal(composed[1:, 6:9], offline.effort[:-1])
    assert np.abs(composed[-1, :3] - composed[0, :3]).max() > 0.1  # the arm did move


def test_composed_realtime_converges_retargets_resets_and_stops_on_sigterm():
    """Started like the other executables (tools/rtp_run, the installed console script)."""
    observer = Observer()
    # ControllerState at 100 Hz: the test process's observer, at normal scheduling, must keep
    # up with it under load (at load 16 it had read 16 s of a 500 Hz stream in 90 s).
    composed = start_composed(
        argv0=[str(REPO / "tools" / "rtp_run"), "rhothetaphi_bringup", "composed"],
        ros_args=["-p", "controller:state_publish_divider:=5"],
    )
    try:
        ready = composed.last_json(lambda r: r.get("node") == "/simulator")
        assert ready["mode"] == "realtime" and ready["publish_rate"] == 500.0
        stamp, _ = observer.wait_for(
            settled_at(0.5), timeout=90, what="convergence on the paper's experiment"
        )
        assert stamp <= 20e9, f"converged only at t = {stamp * 1e-9} s"
        # the joint state of the settled instant, not the last one received: the 500 Hz
        # /joint_states stream reaches a starved test process later than the 100 Hz state
        # stream (a make test run at load 9-14 read alpha1 = -0.7127 there, still on its way)
        settled_state = observer.wait_for_joint_state(
            lambda r: r[0] >= stamp, timeout=60, what="the settled joint state", from_start=True
        )
        alpha1 = settled_state[1][0]
        assert alpha1 == pytest.approx(-0.699, abs=5e-3)

        assert set_parameters("/controller", y_goal="[0.6]") == (True, "Set parameter successful")
        changed, _ = observer.wait_for(
            lambda s, m: list(m.y_goal) == [0.6], timeout=10, what="the new goal in force"
        )
        settled, _ = observer.wait_for(
            settled_at(0.6), timeout=90, what="re-convergence on y1 = 0.6"
        )
        assert settled - changed <= 20e9
        refused = set_parameters("/controller", y_goal="[5.0]")
        assert not refused[0] and "outside the reach" in refused[1], refused

        before_reset = len(observer.joint_states)  # its effect may arrive before the answer
        response = observer.call_trigger("/simulator/reset")
        assert response.success and "reset to the initial state" in response.message
        observer.wait_for_joint_state(
            lambda r: np.allclose(r[1], START, atol=1e-3),
            timeout=5,
            since=before_reset,
            what="the initial state again after the reset",
        )
    finally:
        observer.close()
        stop_cleanly(composed, sig=signal.SIGTERM)
    simulator = node_statistics(composed, "/simulator")
    controller = node_statistics(composed, "/controller")
    assert simulator is not None and controller is not None, composed.output()
    # A brake only from a command timeout: a stall of a busy machine (seen: 26 ms, brake
    # released 5 ms later); the run converged, re-targeted and reset above all the same.
    assert simulator["brakes"] <= simulator["timeouts"] and simulator["accepted"] > 1000
    assert controller["states"] > 1000 and controller["rejected"] == 0


def test_each_node_reads_its_own_section_under_a_remapped_name_and_sigint_stops_both(tmp_path):
    """One parameter file with both sections, the nodes renamed (node-specific remapping):
    each reads its own section only, under its new name, and SIGINT stops both (exit 0)."""
    sections = {}
    for path, old, new in (
        (SIMULATOR_YAML, "simulator", "plant"),
        (CONTROLLER_YAML, "controller", "brain"),
    ):
        sections[new] = yaml.safe_load(Path(path).read_text())[old]
    sections["plant"]["ros__parameters"].update(mode="lockstep", publish_rate=250.0, hold_at=0.0)
    sections["brain"]["ros__parameters"].update(control_rate=250.0, state_publish_divider=5)
    both = tmp_path / "both.yaml"
    both.write_text(yaml.safe_dump(sections))

    composed = start_composed(
        params_files=[str(both)],
        ros_args=["-r", "simulator:__node:=plant", "-r", "controller:__node:=brain"],
        names=("/plant", "/brain"),
    )
    try:
        simulator = composed.last_json(lambda r: r.get("node") == "/plant")
        controller = composed.last_json(lambda r: r.get("node") == "/brain")
        assert simulator["mode"] == "lockstep" and simulator["publish_rate"] == 250.0
        assert controller["control_rate"] == 250.0
        assert controller["state_publish_divider"] == 5
        assert set_parameters("/brain", y_goal="[0.55]") == (True, "Set parameter successful")
        assert set_parameters("/plant", hold_at="-1.0").successful
        time.sleep(1.0)  # the loop runs
    finally:
        stop_cleanly(composed, sig=signal.SIGINT)
    output = "\n".join(composed.lines)
    assert "ignoring parameter" not in output, output  # no section reached the other node
    assert node_statistics(composed, "/plant")["published"] > 10
    assert node_statistics(composed, "/brain")["samples"] > 10


def test_composed_lockstep_under_a_flood_of_rejected_commands():
    """As test_lockstep's flood test, in one process: the run still equals the offline loop
    and the simulator's parameter service answers promptly during the flood."""
    from test_lockstep import assert_equals_offline

    duration = 2.0
    observer = Observer()
    composed = start_composed(mode="lockstep", hold_at=0.0, duration=duration)
    try:
        statistics, answered_in, flood = lockstep_run_under_flood(
            observer,
            composed,
            lambda: wait_for_statistics(composed, "/simulator", timeout=90),
            duration,
        )
    finally:
        observer.close()
        stop_cleanly(composed)
    print(f"flood: {flood}; simulator: {statistics}; hold_at answered in {answered_in} s")
    assert answered_in < 2.0, answered_in
    assert statistics["wrong_length"] > 1000
    assert_equals_offline(observer.joint_states, duration)


def test_a_recorder_gets_every_state_of_a_composed_run(tmp_path):
    """Recordable as two processes are: a recorder on the demo's topics holds every joint
    state and every ControllerState of a composed lockstep run, the answer to the last state
    included (the process ends with the run)."""
    from procutil import python_process
    from rhothetaphi_bringup.demo_processes import RECORDED_TOPICS
    from rhothetaphi_recording.transient import load_transient

    duration = 1.0
    bag = tmp_path / "bag"
    recorder = python_process(
        ["-m", "rhothetaphi_recording.recorder", *RECORDED_TOPICS, "-o", str(bag)],
        name="recorder",
    )
    observer = Observer()
    composed = start_composed(mode="lockstep", hold_at=0.0, duration=duration)
    try:
        observer.wait_connected(
            publishers={"/joint_states": 1, "/controller/state": 1, "/clock": 1},
            subscribers={
                "/joint_states": 3,  # controller, recorder, observer
                "/controller/state": 2,
                "/effort_controller/commands": 2,
                "/clock": 1,
            },
            timeout=60,
        )
        assert set_parameters("/simulator", hold_at="-1.0").successful
        simulator = wait_for_statistics(composed, "/simulator", timeout=90)
        deadline = time.monotonic() + 30
        while not composed.exited() and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        observer.close()
        stop_cleanly(composed)
        stop_cleanly(recorder)
    controller = node_statistics(composed, "/controller")
    samples = round(duration / 0.002) + 1
    assert simulator["published"] == controller["samples"] == samples
    transient = load_transient(bag)
    assert len(transient.joint_time) == len(transient.state_time) == samples
