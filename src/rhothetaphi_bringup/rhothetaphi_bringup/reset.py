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
    from rhothetaphi_ros.service_call import ServiceUnavailableError, call_service
    from std_srvs.srv import Trigger

    service = (node_name if node_name.startswith("/") else "/" + node_name) + "/reset"
    try:
        response = call_service(Trigger, service, Trigger.Request(), timeout, "reset_client")
    except ServiceUnavailableError as error:
        return EXIT_UNREACHABLE, str(error)
    return (EXIT_OK if response.success else EXIT_REFUSED), response.message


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
