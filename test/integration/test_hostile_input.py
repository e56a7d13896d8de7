"""No input crashes a node or silently stops control (issue 9, item 5): hostile answer tags,
parameter requests with unknown type codes, control-law failures, unusable descriptions."""

import time

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import (  # noqa: E402
    Observer,
    start_simulator,
    stop_cleanly,
)

pytestmark = [pytest.mark.ros]

BAD_TAGS = ("answers:\u00b2.000000000", "answers:" + "9" * 5000 + ".000000000")


def send_command(observer, publisher, data, label=None):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    msg = Float64MultiArray()
    msg.data = [float(v) for v in data]
    if label is not None:
        msg.layout.dim = [MultiArrayDimension(label=label, size=len(data), stride=len(data))]
    publisher.publish(msg)


def command_publisher(observer):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
    )
    return observer.node.create_publisher(Float64MultiArray, "/effort_controller/commands", qos)


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_malformed_answer_tags_neither_kill_the_simulator_nor_answer_lockstep(mode):
    observer = Observer()
    simulator = start_simulator(mode=mode, lockstep_resend_period=0.2)
    try:
        publisher = command_publisher(observer)
        observer.wait_connected(
            publishers={"/joint_states": 1}, subscribers={"/effort_controller/commands": 1}
        )
        for label in BAD_TAGS:
            send_command(observer, publisher, [0.0, 0.0, 0.0], label)
        time.sleep(0.5)
        assert simulator.proc.poll() is None, simulator.output()
        if mode == "lockstep":
            # Never taken for the answer: the simulator still waits at t = 0 (resending it).
            with observer.lock:
                assert {record[0] for record in observer.joint_states} == {0}
            send_command(observer, publisher, [0.0, 0.0, 0.0])  # untagged: the answer
            observer.wait_for_joint_state(
                lambda record: record[0] > 0, timeout=10, what="a step after the answer"
            )
        else:
            observer.wait_for_joint_state(
                lambda record: record[0] > 0, timeout=10, what="realtime states go on"
            )
    finally:
        observer.close()
        stop_cleanly(simulator)
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["invalid_tag"] == len(BAD_TAGS)
    if mode == "lockstep":
        assert statistics["stale"] >= len(BAD_TAGS)
    assert "malformed answer tag" in simulator.output()
