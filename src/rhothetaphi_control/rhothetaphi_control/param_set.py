"""`param_set`: set ROS parameters on a running node, the way `ros2 param set` does.

For machines without the `ros2` CLI (ROS 2 from the PyPI wheels).  Usage:

    param_set /controller y_goal "[0.6]"
    param_set /controller y_goal "[0.6]" z_goal "[0.785, 0.634]"   # atomic, all or nothing

Values are parsed like `ros2 param set` parses them (YAML: `0.6`, `[0.6]`, `true`, `'text'`),
except that `1e-05` is a float (as in rcl parameter files; PyYAML alone reads a string).
One parameter goes through the node's `SetParameters` service, several through
`SetParametersAtomically`.  Prints `Set parameter successful` or
`Setting parameter failed: <reason>` (the `ros2 param set` wording) and exits 0 or 1.
"""

from __future__ import annotations

import argparse
import math
import sys

from rhothetaphi_control.service_call import ServiceUnavailableError, call_service
from rhothetaphi_model import yaml_loading

EXIT_OK = 0
EXIT_REJECTED = 1
EXIT_UNREACHABLE = 2


def parameter_value_from_text(text: str):
    """Return an rcl_interfaces/ParameterValue for `text`, parsed as `ros2 param set` does."""
    from rcl_interfaces.msg import ParameterType, ParameterValue

    try:
        value = yaml_loading.safe_load(text)
    except yaml_loading.YAMLError:
        value = text
    result = ParameterValue()
    if isinstance(value, bool):
        result.type, result.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        result.type, result.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        result.type, result.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, list) and value:
        kinds = {type(item) for item in value}
        if kinds == {bool}:
            result.type, result.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, value
        elif kinds == {int}:
            result.type = ParameterType.PARAMETER_INTEGER_ARRAY
            result.integer_array_value = value
        elif kinds <= {int, float}:
            result.type = ParameterType.PARAMETER_DOUBLE_ARRAY
            result.double_array_value = [float(item) for item in value]
        elif kinds == {str}:
            result.type, result.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, value
        else:
            result.type, result.string_value = ParameterType.PARAMETER_STRING, text
    elif value is None and text.strip() == "":
        result.type, result.string_value = ParameterType.PARAMETER_STRING, text
    else:
        result.type, result.string_value = (
            ParameterType.PARAMETER_STRING,
            str(value if isinstance(value, str) else text),
        )
    return result


def set_parameters(node_name: str, assignments: list[tuple[str, str]], timeout: float = 5.0):
    """Set `assignments` [(name, text), ...] on `node_name`; return (exit_code, message)."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters, SetParametersAtomically

    node_name = node_name if node_name.startswith("/") else "/" + node_name
    parameters = [
        Parameter(name=name, value=parameter_value_from_text(text)) for name, text in assignments
    ]
    atomic = len(parameters) > 1
    service_type = SetParametersAtomically if atomic else SetParameters
    service_name = node_name + ("/set_parameters_atomically" if atomic else "/set_parameters")

    try:
        response = call_service(
            service_type,
            service_name,
            service_type.Request(parameters=parameters),
            timeout,
            "param_set_client",
        )
    except ServiceUnavailableError as error:
        return EXIT_UNREACHABLE, f"Node not found: {error}"
    results = [response.result] if atomic else list(response.results)
    failures = [r.reason for r in results if not r.successful]
    if failures:
        reason = "; ".join(reason or "(no reason given)" for reason in failures)
        return EXIT_REJECTED, f"Setting parameter failed: {reason}"
    word = "parameters" if atomic else "parameter"
    return EXIT_OK, f"Set {word} successful"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="param_set",
        description="Set parameters on a running ROS 2 node (like `ros2 param set`).",
    )
    parser.add_argument("node", help="node name, e.g. /controller")
    parser.add_argument("pairs", nargs="+", metavar="NAME VALUE", help="parameter and value")
    parser.add_argument("--timeout", type=float, default=5.0, help="seconds to wait (default 5)")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        parser.error(f"--timeout must be a positive number of seconds, got {args.timeout}")
    if len(args.pairs) % 2:
        parser.error("parameters come in NAME VALUE pairs; the last name has no value")
    pairs = list(zip(args.pairs[0::2], args.pairs[1::2], strict=True))
    code, message = set_parameters(args.node, pairs, timeout=args.timeout)
    print(message, file=sys.stdout if code == EXIT_OK else sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
