"""`reset`: return the simulator to its initial state (its `~/reset` std_srvs/Trigger service).

For machines without the `ros2` CLI; with it this is
`ros2 service call /simulator/reset std_srvs/srv/Trigger`.

    reset                 # /simulator/reset
    reset /my_sim         # another simulator node

Prints the service's message; exits 0 on success, 1 if the simulator refused, 2 if it did not
answer within --timeout seconds.
"""

from __future__ import annotations

import argparse
import math
import sys

EXIT_OK, EXIT_REFUSED, EXIT_UNREACHABLE = 0, 1, 2


def call_reset(node_name: str, timeout: float) -> tuple[int, str]:
    """Call `<node_name>/reset`; return (exit code, message)."""
    import rclpy
    import rclpy.executors
    from std_srvs.srv import Trigger

    service = (node_name if node_name.startswith("/") else "/" + node_name) + "/reset"
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("reset_client", context=context, start_parameter_services=False)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(Trigger, service)
        if not client.wait_for_service(timeout_sec=timeout):
            return EXIT_UNREACHABLE, f"no service {service} within {timeout} s"
        future = client.call_async(Trigger.Request())
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done() or future.result() is None:
            return EXIT_UNREACHABLE, f"no answer from {service} within {timeout} s"
        response = future.result()
        return (EXIT_OK if response.success else EXIT_REFUSED), response.message
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="reset", description=__doc__.split("\n\n")[0])
    parser.add_argument("node", nargs="?", default="/simulator", help="simulator node name")
    parser.add_argument("--timeout", type=float, default=5.0, help="seconds (default 5)")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        parser.error(f"--timeout must be a positive number of seconds, got {args.timeout}")
    code, message = call_reset(args.node, args.timeout)
    print(message, file=sys.stdout if code == EXIT_OK else sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
