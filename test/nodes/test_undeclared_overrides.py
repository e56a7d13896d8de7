"""Parameter overrides a node never declares (typos) are found, so the node can name them."""

import pytest

rclpy = pytest.importorskip("rclpy")


def test_overrides_the_node_does_not_declare_are_named():
    from rhothetaphi_ros.ros_parameters import undeclared_overrides

    context = rclpy.Context()
    rclpy.init(
        args=["test", "--ros-args", "-p", "publish_rte:=250.0", "-p", "dt:=0.002"],
        context=context,
    )
    try:
        node = rclpy.create_node("simulator", context=context, start_parameter_services=False)
        node.declare_parameter("dt", 0.001)
        assert undeclared_overrides(node) == ["publish_rte"]
        node.declare_parameter("publish_rte", 1.0)
        assert undeclared_overrides(node) == []
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
