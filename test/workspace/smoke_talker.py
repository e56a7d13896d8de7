"""Smoke-test process: publishes rhothetaphi_msgs/ControllerState; y is its `gains` parameter."""

import json

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node

from rhothetaphi_msgs.msg import ControllerState


class Talker(Node):
    def __init__(self):
        super().__init__("smoke_talker")
        self.declare_parameter(
            "gains",
            [1.0, 2.0],
            ParameterDescriptor(
                type=ParameterType.PARAMETER_DOUBLE_ARRAY, description="published as y"
            ),
        )
        self.publisher = self.create_publisher(ControllerState, "smoke/state", 10)
        self.count = 0
        self.create_timer(0.02, self.publish)

    def publish(self):
        message = ControllerState()
        message.header.stamp = self.get_clock().now().to_msg()
        message.joint_names = ["alpha1", "alpha2", "x3"]
        message.y = list(self.get_parameter("gains").value)
        message.potential = 0.5 * self.count
        message.converged = self.count % 2 == 0
        self.publisher.publish(message)
        self.count += 1


def main():
    rclpy.init()
    node = Talker()
    print(json.dumps({"ready": True}), flush=True)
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
