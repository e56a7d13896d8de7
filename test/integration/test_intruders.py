"""Intruders on the domain (issue 18 item 5, issue 19 item 4): one commander, one plant, one
node per name.  Each test plays the intruder from the test process."""

import time

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from procutil import python_process  # noqa: E402
from rosutil import TestNode as RosNode  # noqa: E402
from rosutil import start_controller, start_simulator, stop_cleanly  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
IMPOSTOR = """
import rclpy, rclpy.executors
rclpy.init()
node = rclpy.create_node("controller")
executor = rclpy.executors.SingleThreadedExecutor()
executor.add_node(node)
while rclpy.ok():
    executor.spin_once(timeout_sec=0.1)
"""


class Intruder(RosNode):
    """A node of the test process that publishes on a topic of the loop."""

    def __init__(self, name="intruder"):
        super().__init__(name)
        self.start_spinning()

    def commands(self, tag_seconds=None):
        from rhothetaphi_ros.command_tag import format_answer_tag
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension

        publisher = self.node.create_publisher(Float64MultiArray, "/effort_controller/commands", 10)
        message = Float64MultiArray(data=[0.0, 0.0, 0.0])
        if tag_seconds is not None:
            message.layout.dim = [
                MultiArrayDimension(label=format_answer_tag(tag_seconds, 0), size=3, stride=3)
            ]
        return publisher, message

    def joint_states(self):
        from sensor_msgs.msg import JointState

        publisher = self.node.create_publisher(JointState, "/joint_states", 10)
        message = JointState(name=["alpha1", "alpha2", "x3"], position=[0.0, 0.0, 0.5])
        message.velocity = [0.0, 0.0, 0.0]
        return publisher, message


def publish_until(publisher, message, process, words, timeout=60.0, then=1.0, rate=200.0):
    """Publish at `rate` until `process` prints a line with `words`, then `then` s more."""
    import threading

    stop = threading.Event()

    def run():
        while not stop.is_set():
            publisher.publish(message)
            time.sleep(1.0 / rate)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        line = process.wait_for_line(lambda line: words in line, timeout)
        time.sleep(then)
    finally:
        stop.set()
        thread.join(timeout=5.0)
    return line


def test_commands_answering_states_never_published_name_another_simulator():
    # issue 19 item 4: main said nothing (or "CPU load?" when the stamp was in its past)
    simulator = start_simulator()
    intruder = Intruder()
    try:
        publisher, message = intruder.commands(tag_seconds=1000)  # a state at t = 1000 s
        # until the simulator says it, not for a fixed 2 s: in a make test run at load 9-14
        # no command of the 2 s reached it ("accepted": 0, "foreign_answers": 0), discovery
        # of the intruder's publisher took longer
        publish_until(publisher, message, simulator, "answers a state this simulator never")
    finally:
        intruder.close()
        stop_cleanly(simulator)
    output = "\n".join(simulator.lines)
    assert "answers a state this simulator never published" in output, output[-3000:]
    assert "another simulator on this domain?" in output and "CPU load?" not in output
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["foreign_answers"] > 0 and statistics["accepted"] == 0, statistics


def test_a_second_commander_is_named_and_the_arm_braked():
    # main: a second controller under another name commanded beside ours, no warning
    simulator = start_simulator()
    controller = start_controller()
    intruder = Intruder("second_controller")
    try:
        publisher, message = intruder.commands()
        # until the warning names it: the first one may come before the publishers' node
        # names are discovered (rmw gives _NODE_NAME_UNKNOWN_ meanwhile: seen in a make test
        # run at load 9-14); the warning repeats every 5 s while both publish
        publish_until(publisher, message, simulator, "/second_controller")
    finally:
        intruder.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    output = "\n".join(simulator.lines)
    assert "2 nodes publish on /effort_controller/commands" in output, output[-3000:]
    assert "/second_controller" in output and "/controller" in output
    assert "every command refused until one remains" in output
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["multiple_commanders"] > 0 and statistics["brakes"] >= 1, statistics


def test_the_controller_names_a_second_publisher_of_joint_states():
    # main: a flood of plausible fake states moved the arm 3.84 rad, nobody warned
    simulator = start_simulator()
    controller = start_controller()
    intruder = Intruder("fake_plant")
    try:
        publisher, message = intruder.joint_states()
        # until the warning names it (the first may name _NODE_NAME_UNKNOWN_; it repeats
        # every 10 s)
        publish_until(publisher, message, controller, "/fake_plant", rate=20.0)
    finally:
        intruder.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    output = "\n".join(controller.lines)
    assert "2 nodes publish on /joint_states" in output and "/fake_plant" in output, output[-3000:]


def test_param_set_refuses_a_name_two_nodes_carry():
    # main: a foreign /controller received param_set calls meant for ours (5 of 6), silently
    from rhothetaphi_bringup.param_set import ParamSetError, set_parameters

    controller = start_controller()
    impostor = python_process(["-c", IMPOSTOR], name="impostor")  # another process, as a user's
    try:
        controller.wait_for_line(lambda line: "a second node named /controller" in line, 60)
        # best effort, as its discovery: a fresh participant may see one of the two first
        refusals = []
        for _attempt in range(5):
            try:
                set_parameters("/controller", [("y_goal", "[0.6]")], timeout=10)
            except ParamSetError as error:
                refusals.append(str(error))
                break
        print(f"param_set refused after {_attempt + 1} call(s): {refusals}")
        assert refusals and "2 nodes are named /controller" in refusals[0], refusals
    finally:
        impostor.stop()
        stop_cleanly(controller)


def test_a_second_commander_stops_the_lockstep_simulator_stepping_until_one_remains():
    """Lockstep cannot brake a step it has not taken: with two nodes publishing commands it
    integrates none and takes no step (status event 'multiple_commanders'), and steps on once
    one remains.  Main: a warning, and the first answer to each state was taken, the intruder's
    zero efforts among them (the arm driven by both)."""
    import threading

    from rosutil import Observer

    simulator = start_simulator(mode="lockstep")
    controller = start_controller()
    observer = Observer()
    intruder = Intruder("second_controller")
    stop = threading.Event()
    try:
        observer.wait_for_joint_state(lambda r: r[0] > 0, 30, "lockstep running")
        publisher, message = intruder.commands()

        def run():
            while not stop.is_set():
                publisher.publish(message)
                time.sleep(1.0 / 200.0)

        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        simulator.wait_for_line(lambda line: "nodes publish on /effort_controller" in line, 60)
        time.sleep(1.0)  # commands in flight when the check saw two publishers
        with observer.lock:
            first = len(observer.joint_states)
        time.sleep(2.0)
        with observer.lock:
            during = {r[0] for r in observer.joint_states[first:]}
        stop.set()
        thread.join(timeout=5.0)
        intruder.node.destroy_publisher(publisher)
        latest = max(r[0] for r in observer.joint_states)
        observer.wait_for_joint_state(lambda r: r[0] > latest, 30, "stepping resumed")
    finally:
        stop.set()
        intruder.close()
        observer.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)
    output = "\n".join(simulator.lines)
    assert "2 nodes publish on /effort_controller/commands" in output, output[-3000:]
    assert len(during) <= 1, sorted(during)[:5]  # resends of one state at most: no step
    assert "stepping stopped until one remains" in output
    assert any(event == "multiple_commanders" for _, _, event in observer.statuses)
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["multiple_commanders"] > 0, statistics
