"""ROS service calls from a short-lived client, as the command-line tools make them.

The client runs in a private rclpy context, so it can be used from a process that already
runs rclpy (the demo, tests) as well as from `param_set` and `reset`.
"""

from __future__ import annotations

import math
import time


class ServiceUnavailableError(RuntimeError):
    """The service did not appear, or did not answer, within the timeout."""


class ServiceNotFoundError(ServiceUnavailableError):
    """The service did not appear within the timeout."""


class NoAnswerError(ServiceUnavailableError):
    """The service was called but did not answer within the timeout."""


class ClientSession:
    """A node and an executor in a private context: `with ClientSession(name) as session:`."""

    def __init__(self, client_name: str):
        self.client_name = client_name

    def __enter__(self) -> ClientSession:
        import rclpy
        import rclpy.executors

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(
            self.client_name, context=self.context, start_parameter_services=False
        )
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        return self

    def __exit__(self, *exc_info) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)

    def node_names(self, include_hidden_nodes: bool = False) -> set[str]:
        """Full names of the nodes in the graph (hidden ones, `_name`, only if asked)."""
        return {
            namespace + ("" if namespace.endswith("/") else "/") + name
            for name, namespace in self.node.get_node_names_and_namespaces()
            if include_hidden_nodes or (name and not name.startswith("_"))
        }

    def wait_for_node(
        self, full_name: str, timeout: float, include_hidden_nodes: bool = False
    ) -> bool:
        """True once `full_name` is in the graph; a negative timeout waits indefinitely."""
        deadline = time.monotonic() + (math.inf if timeout < 0 else timeout)
        while full_name not in self.node_names(include_hidden_nodes):
            if time.monotonic() > deadline:
                return full_name in self.node_names(include_hidden_nodes)
            time.sleep(0.1)
        return True

    def call(
        self,
        service_type,
        service_name: str,
        request,
        timeout: float,
        say=None,
        resend_after: float | None = None,
    ):
        """Call `service_name`; return the response or raise ServiceUnavailableError.

        say(line), if given, is told what `ros2 service call` prints before the response:
        "waiting for service to become available..." (only when it is not there yet) and
        "requester: making request: <request>" followed by an empty line.

        `resend_after` (s; None: never, as `ros2 service call`): a request not answered by
        then is sent again from a new client, the old one and its request destroyed first,
        until `timeout` after the first request.  For idempotent requests only (a parameter
        set): discovery is independent on the two sides (ros2/rmw_fastrtps#392), so a
        request sent once the client saw the server, before the server saw the client, can be
        lost, then recovered by the client writer's next heartbeat (3 s) or never; on the
        2-core VM (load 5-18) beside a flood of rejected commands, 5 of 315 fresh clients'
        requests to the composed process's parameter service got no answer in 5 s (the one
        traced never reached the service's callback) and one was answered after 3.0 s, the
        others after 3-250 ms."""
        client = self.node.create_client(service_type, service_name)
        try:
            if say is not None and not client.service_is_ready():
                say("waiting for service to become available...")
            if not client.wait_for_service(timeout_sec=timeout):
                raise ServiceNotFoundError(f"no service {service_name} within {timeout} s")
            if say is not None:
                say(f"requester: making request: {request!r}\n")
            deadline = time.monotonic() + timeout
            while True:
                remaining = deadline - time.monotonic()
                wait = remaining if resend_after is None else min(resend_after, remaining)
                future = client.call_async(request)
                self.executor.spin_until_future_complete(future, timeout_sec=max(wait, 0.0))
                if future.done() and future.result() is not None:
                    return future.result()
                if time.monotonic() >= deadline - 1e-3:
                    raise NoAnswerError(f"no answer from {service_name} within {timeout} s")
                self.node.destroy_client(client)  # its unanswered request goes with it
                client = self.node.create_client(service_type, service_name)
                client.wait_for_service(timeout_sec=max(deadline - time.monotonic(), 0.0))
        finally:
            self.node.destroy_client(client)


def call_service(
    service_type, service_name: str, request, timeout: float, client_name: str, say=None
):
    """Call `service_name` with `request`; return the response or raise ServiceUnavailableError
    (`say`: see ClientSession.call)."""
    with ClientSession(client_name) as session:
        return session.call(service_type, service_name, request, timeout, say)
