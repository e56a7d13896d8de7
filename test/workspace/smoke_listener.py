"""Smoke-test process: prints every received ControllerState as one JSON line."""

import json

import rclpy

from rhothetaphi_msgs.msg import ControllerState


def main():
    rclpy.init()
    node = rclpy.create_node("smoke_listener")

    def on_state(message: ControllerState):
        record = {
            "joint_names": list(message.joint_names),
            "y": list(message.y),
            "potential": message.potential,
            "converged": message.converged,
            "stamp": message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec,
        }
        print(json.dumps(record), flush=True)

    node.create_subscription(ControllerState, "smoke/state", on_state, 10)
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
