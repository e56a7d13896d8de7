"""One ROS service call from a short-lived client, as the command-line tools make it.

The client runs in a private rclpy context, so it can be used from a process that already
runs rclpy (the demo, tests) as well as from `param_set` and `reset`.
"""

from __future__ import annotations


class ServiceUnavailableError(RuntimeError):
    """The service did not appear, or did not answer, within the timeout."""


def call_service(service_type, service_name: str, request, timeout: float, client_name: str):
    """Call `service_name` with `request`; return the response or raise ServiceUnavailableError."""
    import rclpy
    import rclpy.executors

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(client_name, context=context, start_parameter_services=False)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(service_type, service_name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise ServiceUnavailableError(f"no service {service_name} within {timeout} s")
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done() or future.result() is None:
            raise ServiceUnavailableError(f"no answer from {service_name} within {timeout} s")
        return future.result()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
