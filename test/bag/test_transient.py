"""load_transient and summarise on synthetic bags whose laws are known in closed form."""

import math

import numpy as np
import pytest
from bag_synthetic import JOINTS, Response, write_synthetic_bag
from rhothetaphi_recording.bag_reader import BagError
from rhothetaphi_recording.transient import load_transient
from rhothetaphi_recording.transient_summary import goal_segments, summarise
from rosbags.rosbag2 import StoragePlugin, Writer

RATE = 200.0


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_arrays_match_what_was_written(tmp_path, storage):
    bag = tmp_path / "bag"
    law = write_synthetic_bag(bag, storage, duration=2.0, rate=RATE)
    tr = load_transient(bag)
    assert tr.joint_names == JOINTS
    assert tr.time_source == "header"
    np.testing.assert_allclose(tr.joint_time, law["t"], atol=1e-9)
    np.testing.assert_allclose(tr.state_time, law["t"], atol=1e-9)
    np.testing.assert_allclose(tr.position, law["position"])
    np.testing.assert_allclose(tr.y[:, 0], law["y"])
    np.testing.assert_allclose(tr.z, np.column_stack([law["z1"], law["z2"]]))
    np.testing.assert_allclose(tr.effort, law["effort"])
    np.testing.assert_allclose(
        tr.effort, tr.effort_potential + tr.effort_damping + tr.effort_gravity, atol=1e-12
    )
    np.testing.assert_allclose(tr.potential, law["potential"])


def test_simulation_time_from_zero_is_a_header_time_base(tmp_path):
    # The simulator stamps with simulation time: the first stamp is exactly 0.
    bag = tmp_path / "bag"
    law = write_synthetic_bag(bag, duration=1.0, rate=RATE, start_ns=0)
    tr = load_transient(bag)
    assert tr.time_source == "header"
    np.testing.assert_allclose(tr.joint_time, law["t"], atol=1e-9)
    np.testing.assert_allclose(tr.state_time, law["t"], atol=1e-9)


def test_receive_time_is_used_when_messages_carry_no_stamp(tmp_path):
    bag = tmp_path / "bag"
    law = write_synthetic_bag(bag, duration=1.0, rate=RATE, header_stamps=False)
    tr = load_transient(bag)
    assert tr.time_source == "receive"
    # Joint states are received first (t = 0); the controller state 0.1 ms after each.
    np.testing.assert_allclose(tr.joint_time, law["t"], atol=1e-9)
    np.testing.assert_allclose(tr.state_time, law["t"] + 1e-4, atol=1e-9)


def test_summary_matches_the_second_order_closed_form(tmp_path):
    bag = tmp_path / "bag"
    response = Response(w=4.0, zeta=0.3)
    law = write_synthetic_bag(bag, duration=8.0, rate=RATE, response=response)
    summary = summarise(load_transient(bag))
    (segment,) = summary["segments"]
    # Sampling at 200 Hz misses the true peak by at most a fraction of a percent.
    for name in ("y1", "z1", "z2"):
        assert segment["per_variable"][name]["overshoot_percent"] == pytest.approx(
            response.overshoot_percent(), abs=0.1
        )
    # 2 % settling: the first sample after the last one outside the band, from the law itself.
    e = law["y"] - 0.5
    last_out = np.flatnonzero(np.abs(e) > 0.02 * abs(e[0]))[-1]
    assert segment["per_variable"]["y1"]["settling_time"] == pytest.approx(law["t"][last_out + 1])
    assert summary["final"]["y_error"][0] == pytest.approx(law["y"][-1] - 0.5)
    assert summary["peak_effort"] == pytest.approx(
        dict(zip(JOINTS, np.max(np.abs(law["effort"]), axis=0), strict=True))
    )


def test_a_goal_change_starts_a_new_segment_measuring_only_what_moved(tmp_path):
    bag = tmp_path / "bag"
    response = Response(w=4.0, zeta=0.5)
    write_synthetic_bag(bag, duration=12.0, rate=RATE, goal_change_at=6.0, response=response)
    summary = summarise(load_transient(bag))
    first, second = summary["segments"]
    assert second["start_time"] == pytest.approx(6.0)
    assert first["y_goal"] == [0.5] and second["y_goal"] == [0.6]
    assert set(first["per_variable"]) == {"y1", "z1", "z2"}
    assert set(second["per_variable"]) == {"y1"}
    assert second["per_variable"]["y1"]["overshoot_percent"] == pytest.approx(
        response.overshoot_percent(), abs=0.2
    )
    # Settling is counted from the goal change, not from the start of the run.
    assert 0 < second["settling_time"] < 6.0
    assert summary["final"]["y_goal"] == [0.6]


def test_groups_are_measured_as_vectors_in_each_segment(tmp_path):
    bag = tmp_path / "bag"
    write_synthetic_bag(bag, duration=12.0, rate=RATE, goal_change_at=6.0, response=Response())
    summary = summarise(load_transient(bag), groups=[[0], [1, 2]])
    first, second = summary["segments"]
    assert set(first["per_variable"]) == {"y1", "z1,z2"}
    assert set(second["per_variable"]) == {"y1"}  # z1, z2 did not move


def test_goal_segments():
    goals = np.array([[0.5, 1.0], [0.5, 1.0], [0.6, 1.0], [0.6, 1.0], [0.6, 2.0]])
    assert goal_segments(goals) == [(0, 2), (2, 4), (4, 5)]
    assert goal_segments(goals[:0]) == []


def test_missing_topic_is_named(tmp_path):
    bag = tmp_path / "bag"
    write_synthetic_bag(bag, duration=0.2, rate=RATE)
    with pytest.raises(BagError, match="no topic /other/state"):
        load_transient(bag, state_topic="/other/state")


def test_missing_bag_is_named(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        load_transient(tmp_path / "nothing")


def test_topic_without_messages_is_named(tmp_path):
    bag = tmp_path / "bag"
    store = pytest.importorskip("bag_synthetic").typestore_with_controller_state()
    with Writer(bag, version=9) as writer:
        writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        writer.add_connection(
            "/controller/state", "rhothetaphi_msgs/msg/ControllerState", typestore=store
        )
    with pytest.raises(BagError, match="no message on /joint_states"):
        load_transient(bag)


def test_inconsistent_array_length_is_named(tmp_path):
    from bag_synthetic import typestore_with_controller_state

    store = typestore_with_controller_state()
    JointState = store.types["sensor_msgs/msg/JointState"]
    State = store.types["rhothetaphi_msgs/msg/ControllerState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    bag = tmp_path / "bag"
    with Writer(bag, version=9) as writer:
        js = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=store)
        cs = writer.add_connection("/controller/state", State.__msgtype__, typestore=store)
        for i, n_effort in enumerate((3, 2)):
            header = Header(stamp=Time(sec=1, nanosec=i), frame_id="")
            writer.write(
                js,
                i + 1,
                store.serialize_cdr(
                    JointState(
                        header=header,
                        name=JOINTS,
                        position=np.zeros(3),
                        velocity=np.zeros(3),
                        effort=np.zeros(3),
                    ),
                    js.msgtype,
                ),
            )
            writer.write(
                cs,
                i + 1,
                store.serialize_cdr(
                    State(
                        header=header,
                        joint_names=JOINTS,
                        y=np.zeros(1),
                        y_goal=np.zeros(1),
                        z=np.zeros(2),
                        z_goal=np.zeros(2),
                        potential=0.0,
                        kinetic_energy=0.0,
                        effort=np.zeros(n_effort),
                        effort_potential=np.zeros(3),
                        effort_damping=np.zeros(3),
                        effort_gravity=np.zeros(3),
                        converged=False,
                    ),
                    cs.msgtype,
                ),
            )
    with pytest.raises(BagError, match=r"/controller/state message 1: field effort has 2"):
        load_transient(bag)


def test_state_efforts_are_reordered_to_the_joint_state_order(tmp_path):
    from bag_synthetic import typestore_with_controller_state

    store = typestore_with_controller_state()
    JointState = store.types["sensor_msgs/msg/JointState"]
    State = store.types["rhothetaphi_msgs/msg/ControllerState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        js = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=store)
        cs = writer.add_connection("/controller/state", State.__msgtype__, typestore=store)
        header = Header(stamp=Time(sec=1, nanosec=0), frame_id="")
        writer.write(
            js,
            1,
            store.serialize_cdr(
                JointState(
                    header=header,
                    name=JOINTS,
                    position=np.array([0.1, 0.2, 0.3]),
                    velocity=np.zeros(0),
                    effort=np.zeros(0),
                ),
                js.msgtype,
            ),
        )
        writer.write(
            cs,
            2,
            store.serialize_cdr(
                State(
                    header=header,
                    joint_names=JOINTS[::-1],
                    y=np.zeros(1),
                    y_goal=np.zeros(1),
                    z=np.zeros(0),
                    z_goal=np.zeros(0),
                    potential=math.e,
                    kinetic_energy=0.0,
                    effort=np.array([3.0, 2.0, 1.0]),
                    effort_potential=np.zeros(3),
                    effort_damping=np.zeros(3),
                    effort_gravity=np.zeros(3),
                    converged=True,
                ),
                cs.msgtype,
            ),
        )
    tr = load_transient(bag)
    np.testing.assert_array_equal(tr.effort[0], [1.0, 2.0, 3.0])
    assert np.all(np.isnan(tr.velocity))  # JointState without velocities: NaN, not an error
    assert tr.potential[0] == math.e


def test_a_state_published_again_is_kept_once_even_at_time_zero(tmp_path):
    """Lockstep resends repeat a stamp; at t = 0 that made the stamps 'unusable' and the
    whole run fell back to receive time (a 4 s run was summarised as 25.9 s)."""
    bag = tmp_path / "bag"
    laws = write_synthetic_bag(bag, start_ns=0, repeated_joint_states=(0, 5))
    tr = load_transient(bag)
    assert tr.time_source == "header"
    assert len(tr.joint_time) == len(laws["t"])
    np.testing.assert_allclose(tr.joint_time, laws["t"], atol=1e-9)


def test_brake_intervals_are_read_from_the_simulator_status(tmp_path):
    bag = tmp_path / "bag"
    write_synthetic_bag(bag, start_ns=0, brakes=((1.0, True), (1.5, False), (3.0, True)))
    tr = load_transient(bag)
    np.testing.assert_allclose(tr.brake_intervals, [[1.0, 1.5], [3.0, 4.0]], atol=1e-9)
    assert summarise(tr)["brake_intervals"] == [[1.0, 1.5], [3.0, 4.0]]
    assert load_transient(tmp_path / "bag").brake_intervals  # and the plot draws them:
    from rhothetaphi_recording.plot import draw_transient

    assert draw_transient(tr, tmp_path / "t.png").stat().st_size > 10_000


def test_start_up_holds_are_told_apart_from_the_safe_stops(tmp_path):
    """Issue 18 item 2: the hold until the first command ('awaiting_command', also after a
    reset) is its own list, so brake_intervals still counts only the lost-command stops."""
    bag = tmp_path / "bag"
    statuses = (
        (0.0, True, "awaiting_command"),
        (0.5, False, "release"),
        (1.0, True, "brake"),
        (1.5, False, "release"),
        (2.0, True, "awaiting_command"),  # a reset
        (2.25, False, "release"),
    )
    write_synthetic_bag(bag, start_ns=0, brakes=statuses)
    tr = load_transient(bag)
    np.testing.assert_allclose(tr.brake_intervals, [[1.0, 1.5]], atol=1e-9)
    np.testing.assert_allclose(tr.start_holds, [[0.0, 0.5], [2.0, 2.25]], atol=1e-9)
    summary = summarise(tr)
    assert summary["brake_intervals"] == [[1.0, 1.5]]
    assert summary["start_holds"] == [[0.0, 0.5], [2.0, 2.25]]
    from rhothetaphi_recording.plot import draw_transient

    assert draw_transient(tr, tmp_path / "t.png").stat().st_size > 10_000


def test_task_panels_one_per_vector_group_and_one_for_the_scalar_rows():
    from rhothetaphi_recording.plot import task_panels

    names = [f"point tcp {a}" for a in "xyz"] + [f"orientation tcp {a}" for a in "xyz"]
    panels = task_panels(
        "y", 7, [*names, "joint j1"], ["m"] * 3 + ["rad"] * 4, [[0, 1, 2], [3, 4, 5], [6]]
    )
    assert [p["columns"] for p in panels] == [[0, 1, 2], [3, 4, 5], [6]]
    assert panels[0]["title"] == "$y_{1, 2, 3}$: tcp point [m]"
    assert panels[1]["labels"] == ["$y_{4}$ roll x", "$y_{5}$ pitch y", "$y_{6}$ yaw z"]
    assert panels[2]["labels"] == ["$y_{7}$ joint j1 [rad]"]
    assert [p["columns"] for p in task_panels("z", 3)] == [[0, 1, 2]]  # no groups: one panel
    assert task_panels("z", 0) == []


def test_a_goal_posture_set_after_the_goal_change_starts_no_step_of_its_own(tmp_path):
    """goal_posture 'ik' (the Panda demo): Z^f, solved in a worker thread, changes ~50 ms
    after each Y^f change.  Measured on y only (the demo's groups), the steps are cut on Y^f
    alone: on main the posture change cut the real step after 50 ms, and the summary printed
    "settling n/a" for it and measured the rest as a second step."""
    import dataclasses

    bag = tmp_path / "bag"
    response = Response(w=4.0, zeta=0.5)
    write_synthetic_bag(bag, duration=12.0, rate=RATE, goal_change_at=6.0, response=response)
    transient = load_transient(bag)
    z_goal = transient.z_goal.copy()
    z_goal[transient.state_time >= 6.05] += 0.1  # the solved posture, 50 ms later
    transient = dataclasses.replace(transient, z_goal=z_goal)

    summary = summarise(transient, groups=[[0]])  # y1 only, as the demo measures with 'ik'
    first, second = summary["segments"]
    assert second["start_time"] == pytest.approx(6.0)
    assert second["end_time"] == pytest.approx(12.0, abs=2.0 / RATE)
    assert 0 < second["settling_time"] < 6.0
    assert second["per_variable"]["y1"]["overshoot_percent"] == pytest.approx(
        response.overshoot_percent(), abs=0.2
    )
    # every goal measured: the posture change is a step of z, as before
    assert len(summarise(transient)["segments"]) == 3
