"""Test helper process: publishes N JointState and N ControllerState messages at a fixed rate.

Usage: python publisher.py --count N [--rate HZ] [--wait-subscribers S] [--progress]

Waits until every publisher has a subscriber, publishes reliably (KEEP_LAST 1000) with fake
but realistic data stamped at simulated time i / rate, waits until each reliable message is
acknowledged, then prints one line per topic, ``published <count> <topic>``, and exits.
Stops early (and still prints) on SIGINT/SIGTERM.  With ``--progress`` it also prints, every
0.1 s, ``progress <messages published per topic so far> <time.time_ns()>``.
"""

import argparse
import math
import signal
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from rhothetaphi_msgs.msg import ControllerState

JOINTS = ["alpha1", "alpha2", "x3"]


def joint_state(i: int, rate: float) -> JointState:
    t = i / rate
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
    msg.name = JOINTS
    msg.position = [-math.pi / 2 * math.exp(-t), math.pi / 4 * (1 - math.exp(-t)), 0.5 + 0.1 * t]
    msg.velocity = [math.pi / 2 * math.exp(-t), math.pi / 4 * math.exp(-t), 0.1]
    msg.effort = [math.sin(t), math.cos(t), 0.1]
    return msg


def controller_state(i: int, rate: float) -> ControllerState:
    t = i / rate
    msg = ControllerState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
    msg.joint_names = JOINTS
    msg.y, msg.y_goal = [0.5 + 0.3 * math.exp(-t)], [0.5]
    msg.z, msg.z_goal = [math.pi / 4 * (1 - math.exp(-t)), 0.634], [math.pi / 4, 0.634]
    msg.potential, msg.kinetic_energy = 10 * math.exp(-2 * t), math.exp(-t) * t
    msg.effort = [math.sin(t), math.cos(t), 0.1]
    msg.effort_potential = [0.5 * math.sin(t), 0.5 * math.cos(t), 0.0]
    msg.effort_damping = [0.5 * math.sin(t), 0.5 * math.cos(t), 0.0]
    msg.effort_gravity = [0.0, 0.0, 0.1]
    msg.converged = t > 3.0
    return msg


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, required=True)
    parser.add_argument("--rate", type=float, default=500.0)
    parser.add_argument("--wait-subscribers", type=float, default=20.0)
    parser.add_argument("--progress", action="store_true")
    args = parser.parse_args()

    stop = {"requested": False}
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, lambda *_: stop.update(requested=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(requested=True))
    node = rclpy.create_node("bag_test_publisher")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE
    )
    publishers = {
        "/joint_states": (node.create_publisher(JointState, "/joint_states", qos), joint_state),
        "/controller/state": (
            node.create_publisher(ControllerState, "/controller/state", qos),
            controller_state,
        ),
    }
    published = dict.fromkeys(publishers, 0)

    deadline = time.monotonic() + args.wait_subscribers
    while any(p.get_subscription_count() == 0 for p, _ in publishers.values()):
        if time.monotonic() > deadline or stop["requested"]:
            print("no subscriber appeared", file=sys.stderr, flush=True)
            return 2
        time.sleep(0.05)
    time.sleep(0.2)  # let the reliable handshake complete on every endpoint

    period = 1.0 / args.rate
    start = time.monotonic()
    next_progress = start
    for i in range(args.count):
        if stop["requested"]:
            break
        for topic, (publisher, make) in publishers.items():
            publisher.publish(make(i, args.rate))
            published[topic] += 1
        if args.progress and time.monotonic() >= next_progress:
            print(f"progress {i + 1} {time.time_ns()}", flush=True)
            next_progress += 0.1
        pause = start + (i + 1) * period - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    for publisher, _ in publishers.values():
        publisher.wait_for_all_acked(Duration(seconds=5))
    for topic, count in published.items():
        print(f"published {count} {topic}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
