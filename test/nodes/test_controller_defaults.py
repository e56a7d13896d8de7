"""The controller node with its built-in defaults: robot-neutral, empty arrays declared with
their types, the control law gravity compensation + damping."""

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")


def test_controller_node_starts_with_no_tasks():
    from rhothetaphi_control.controller_node import ControllerNode

    rclpy.init(args=["controller", "--ros-args", "-p", "lock_memory:=false"])
    try:
        node = ControllerNode()
        try:
            # empty arrays are declared typed but unset (rclpy would type a [] as a byte array)
            p = node.controller.parameters
            assert p.y_task_definitions == p.z_task_definitions == ()
            assert p.y_goal.size == p.damping_gains.size == 0
            assert p.damping_mode == "critical"
            robot = node.robot
            q = np.clip(np.full(robot.n, 0.3), robot.lower_limits, robot.upper_limits)
            out = node.controller.compute(q, np.zeros(robot.n))
            np.testing.assert_allclose(out.effort, robot.gravity(q))
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
