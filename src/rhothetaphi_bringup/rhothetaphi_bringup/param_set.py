"""`param_set`: set ROS parameters on a running node, the way `ros2 param set` does.

For machines without the `ros2` CLI (ROS 2 from the PyPI wheels).  Usage:

    param_set /controller y_goal "[0.6]"
    param_set /controller y_goal "[0.6]" z_goal "[0.785, 0.634]"   # our extension: atomic

What `ros2 param set` (ros2param, Jazzy) does, and so this tool:

- The value is parsed by rclpy's own `rclpy.parameter.get_parameter_value` (YAML: `0.6` is a
  double, `1` an integer, `[0.6]` a double array, `[1, 2]` an integer array, `true` a bool,
  `'1'` or `text` a string; a list mixing types, such as `[10, 20.5]`, is the string
  `"[10, 20.5]"`, which a double-array parameter refuses).
- The node must be in the graph within `--timeout N` whole seconds (negative waits
  indefinitely), else `Node not found` on stderr and exit 1; its parameter service must then
  appear within 5 s, else `Wait for service timed out waiting for parameter services for node
  <node>` on stderr and exit 1.
- `Set parameter successful` on stdout, or `Setting parameter failed: <reason>` on stderr
  when the node refuses the value: both exit 0 (the call worked; the node said no).

Our additions and differences, each marked as such:

- Extension: several NAME VALUE pairs go together through the node's
  `SetParametersAtomically` service, all or nothing; that prints `Set parameters successful`
  or `Setting parameters failed: <reason>`, with the same exit codes.  One pair uses
  `SetParameters`, exactly as `ros2 param set`.
- The node's answer is awaited for at most 5 s (`ros2 param set` waits indefinitely); no
  answer: `Exception while calling service of node <node>: no answer ...`, exit 1.  A request
  not answered within RESEND_AFTER s is sent again from a new client (the same values: a
  parameter set is idempotent): a request sent before the node's side of discovery saw the
  client can be lost, and `ros2 param set` then waits forever (service_call.ClientSession.call).
- A value rclpy cannot turn into a parameter (`{a: 1}`, `2024-01-01`, an integer beyond 64
  bits, unbalanced quotes) ends `ros2 param set` with a Python traceback and exit 1; here with
  one line, `Cannot set parameter <name> to <value>: <why>`, and exit 1.
- No ros2 daemon, so this process discovers the graph itself: `--timeout` defaults to
  DEFAULT_TIMEOUT s (the real one: 1 s, but its daemon has discovered the graph already), and
  the message says how long it waited: `Node not found after N s (try --timeout)`.
- A refused value gets a hint, after the node's reason: an undeclared name is named with the
  nearest declared one (`Invalid access to undeclared parameter(s): y_gaol (did you mean
  y_goal?)`; rclpy's own reason lists no name), a value of the wrong type is shown written in
  the parameter's type (`... expected 'Type.DOUBLE_ARRAY' got 'Type.DOUBLE' (y_goal is a
  double array: write "[0.6]")`; `"[nan]"` is a string array, `"[.nan]"` a double one).
- No ros2 daemon: the `ros2 param set` options `--spin-time`, `--use-sim-time`,
  `--no-daemon` do not exist here.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import NamedTuple

from rhothetaphi_ros.processes import ends_bounded

EXIT_OK = 0  # the node answered: the value is set, or the node refused it (with its reason)
EXIT_FAILURE = 1  # node not found, no parameter service, no answer, a value rclpy cannot send

SERVICE_TIMEOUT = 5.0  # s, ros2param's wait for the parameter services
#: s, when an unanswered request is sent again (answers came after 3-250 ms beside a flood of
#: rejected commands on a loaded 2-core VM; a lost request never, or after 3.0 s)
RESEND_AFTER = 1.0
#: s, the default --timeout, the wait for the node once this process's own node is up.  On
#: the 2-core VM of 2026-12-21 (localhost discovery, 20 fresh processes against a running
#: node): at load ~8 (other work) the node was found 0.0-1.83 s after that point (rclpy's
#: start took 0.6-3.0 s before it); beside 4 CPU hogs (the test-load load, load 9-13) the
#: start took 4.5-13.4 s and the node was there at once (0.0-0.06 s).  Fast DDS repeats a
#: participant's announcement every few seconds once the first ones are missed, so 10 s covers
#: the worst seen (1.83 s) with two missed rounds; it is what an absent node costs.
DEFAULT_TIMEOUT = 10
DISCOVERY_SPIN = 0.5  # s, what ros2cli's DirectNode spins before it looks at the graph
NAMESAKE_WAIT = 1.0  # s more, once the node is found, to see a second node of its name


class ParamSetError(RuntimeError):
    """The parameters could not be sent: `str(error)` is the line to print (exit 1)."""


class Outcome(NamedTuple):
    """The node's answer: `successful`, and the line `ros2 param set` prints for it."""

    successful: bool
    message: str


def parameter_value_from_text(text: str):
    """Return an rcl_interfaces/ParameterValue for `text`, as `ros2 param set` parses it.

    This is rclpy's `get_parameter_value` itself.  A value it cannot represent (a YAML error
    other than a parser error, a mapping, a date, an integer beyond 64 bits) raises ValueError
    here, where `ros2 param set` fails with a traceback, in rclpy or when the request is
    serialized.
    """
    import yaml
    from rclpy.parameter import get_parameter_value
    from rclpy.serialization import serialize_message

    try:
        value = get_parameter_value(string_value=text)
    except (yaml.YAMLError, AssertionError, TypeError, ValueError, OverflowError) as error:
        raise ValueError(" ".join(str(error).split()) or type(error).__name__) from None
    try:
        serialize_message(value)
    except Exception as error:  # whatever the C serializer raises
        why = f"not representable as a ROS parameter value ({type(error).__name__})"
        raise ValueError(why) from None
    return value


_TYPE_WORDS = {
    "BOOL": "a bool",
    "INTEGER": "an integer",
    "DOUBLE": "a double",
    "STRING": "a string",
    "BYTE_ARRAY": "a byte array",
    "BOOL_ARRAY": "a bool array",
    "INTEGER_ARRAY": "an integer array",
    "DOUBLE_ARRAY": "a double array",
    "STRING_ARRAY": "a string array",
}
_YAML_FLOATS = {"nan": ".nan", "inf": ".inf", "+inf": ".inf", "-inf": "-.inf"}


def _as_double(item) -> str | None:
    if isinstance(item, str):
        return _YAML_FLOATS.get(item.strip().lower().lstrip(".").replace("+.", "+"))
    if isinstance(item, bool) or not isinstance(item, int | float):
        return None
    text = repr(float(item))
    return text if "." in text or "n" in text else text.replace("e", ".0e")  # 1e+20: a str


def _item_as(item, kind: str) -> str | None:
    """`item` (as YAML loaded it) written so that rclpy reads it as `kind`, or None."""
    if kind == "DOUBLE":
        return _as_double(item)
    if kind == "INTEGER":
        if isinstance(item, float) and item.is_integer():
            return str(int(item))
        return str(item) if isinstance(item, int) and not isinstance(item, bool) else None
    if kind == "BOOL":
        return ("true" if item else "false") if isinstance(item, bool) else None
    if kind == "STRING":
        text = item if isinstance(item, str) else str(item).lower()
        return "'" + text.replace("'", "''") + "'"
    return None


def written_as(text: str, type_name: str) -> str | None:
    """`text` rewritten so that rclpy's get_parameter_value gives a `type_name` value
    ("DOUBLE_ARRAY": `0.6` -> `[0.6]`, `[10, 20.5]` -> `[10.0, 20.5]`, `[nan]` -> `[.nan]`),
    or None when there is no such spelling of it."""
    import yaml
    from rcl_interfaces.msg import ParameterType

    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError:
        loaded = text
    kind = type_name.removesuffix("_ARRAY")
    if type_name.endswith("_ARRAY") and kind != "BYTE":
        items = [
            _item_as(item, kind) for item in (loaded if isinstance(loaded, list) else [loaded])
        ]
        suggestion = None if None in items or not items else "[" + ", ".join(items) + "]"
    elif isinstance(loaded, list):
        suggestion = None
    else:
        suggestion = _item_as(loaded, kind)
    if suggestion is None or suggestion == text:
        return None
    try:
        value = parameter_value_from_text(suggestion)
    except ValueError:
        return None
    expected = getattr(ParameterType, "PARAMETER_" + type_name, None)
    return suggestion if value.type == expected else None


def refusal_hint(reason: str, assignments, declared=None) -> str:
    """What to add to a node's refusal `reason` of `assignments` [(name, text), ...]: for a
    wrong type, the value written in the expected type; for an undeclared name (rclpy lists
    none), the name and the nearest of `declared` (the node's names, if known).  "" if none."""
    import re

    from rhothetaphi_ros.ros_parameters import undeclared_reason

    if reason.startswith("Invalid access to undeclared parameter(s)") and declared is not None:
        undeclared = [name for name, _ in assignments if name not in declared]
        if undeclared and reason.rstrip().endswith("[]"):
            return undeclared_reason(undeclared, declared)
        return ""
    match = re.search(r"expected '(?:Type\.)?([A-Z_]+)'", reason)
    if not match or match.group(1) not in _TYPE_WORDS:
        return ""
    type_name = match.group(1)
    for name, text in assignments:
        suggestion = written_as(text, type_name)
        if suggestion is not None:
            return f'{name} is {_TYPE_WORDS[type_name]}: write "{suggestion}"'
    return ""


def absolute_node_name(node_name: str) -> str:
    return node_name if node_name.startswith("/") else "/" + node_name


def set_parameters(
    node_name: str,
    assignments: list[tuple[str, str]],
    timeout: float = DEFAULT_TIMEOUT,
    *,
    include_hidden_nodes: bool = False,
    service_timeout: float = SERVICE_TIMEOUT,
) -> Outcome:
    """Set `assignments` [(name, text), ...] on `node_name`, as `ros2 param set` does.

    `timeout` is the wait for the node to appear (negative: indefinitely).  One assignment goes
    through SetParameters, several through SetParametersAtomically (our extension).  Returns
    the node's answer; raises ParamSetError when there is none (node not found, no service,
    no answer) or a value cannot be sent.
    """
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters, SetParametersAtomically
    from rhothetaphi_ros.ros_parameters import namesakes
    from rhothetaphi_ros.service_call import ClientSession, NoAnswerError, ServiceNotFoundError

    if not assignments:
        raise ValueError("no parameter to set")
    parameters = []
    for name, text in assignments:
        try:
            parameters.append(Parameter(name=name, value=parameter_value_from_text(text)))
        except ValueError as error:
            raise ParamSetError(f"Cannot set parameter {name} to {text!r}: {error}") from None
    atomic = len(parameters) > 1
    full_name = absolute_node_name(node_name)

    with ClientSession(f"_param_set_{os.getpid()}") as session:
        found = session.wait_for_node(
            full_name,
            timeout + DISCOVERY_SPIN if timeout >= 0 else timeout,
            include_hidden_nodes,
        )
        if not found:
            waited = f" after {timeout:g} s (try --timeout)" if timeout >= 0 else ""
            raise ParamSetError("Node not found" + waited)
        # a second carrier of the name is discovered a little after the first: look for
        # NAMESAKE_WAIT s more
        deadline = time.monotonic() + NAMESAKE_WAIT
        carriers = namesakes(session.node, full_name)
        while carriers < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
            carriers = namesakes(session.node, full_name)
        if carriers > 1:  # either could answer (issue 18): refuse rather than guess
            raise ParamSetError(
                f"{carriers} nodes are named {full_name} on this domain: a parameter set would "
                f"reach either one; stop or rename the one that is not yours"
            )
        if atomic:
            service_type, suffix = SetParametersAtomically, "/set_parameters_atomically"
        else:
            service_type, suffix = SetParameters, "/set_parameters"
        try:
            response = session.call(
                service_type,
                full_name + suffix,
                service_type.Request(parameters=parameters),
                service_timeout,
                resend_after=RESEND_AFTER,
            )
        except ServiceNotFoundError:
            raise ParamSetError(
                "Wait for service timed out waiting for parameter services for node " + node_name
            ) from None
        except NoAnswerError as error:
            raise ParamSetError(
                f"Exception while calling service of node {node_name}: {error}"
            ) from None
        carriers = namesakes(session.node, full_name)
        if carriers > 1:  # seen only now: the answer may be the other one's
            raise ParamSetError(
                f"{carriers} nodes are named {full_name} on this domain (seen after the call): "
                f"the parameter set may have reached the other one; stop or rename the one "
                f"that is not yours, then set it again"
            )
        result = response.result if atomic else response.results[0]
        declared = None
        if not result.successful and result.reason.rstrip().endswith("parameter(s): []"):
            declared = _declared_names(session, full_name)

    if atomic:
        words = ("Set parameters successful", "Setting parameters failed")
    else:
        words = ("Set parameter successful", "Setting parameter failed")
    message = words[0] if result.successful else words[1]
    if result.reason:
        message += ": " + result.reason
    if not result.successful:
        hint = refusal_hint(result.reason, assignments, declared)
        if hint.startswith("Invalid access"):
            message = f"{words[1]}: {hint}"
        elif hint:
            message += f" ({hint})"
    return Outcome(result.successful, message)


def _declared_names(session, full_name: str) -> list[str] | None:
    """The node's parameter names (its list_parameters service), or None without an answer."""
    from rcl_interfaces.srv import ListParameters
    from rhothetaphi_ros.service_call import ServiceUnavailableError

    try:
        response = session.call(
            ListParameters, full_name + "/list_parameters", ListParameters.Request(), 2.0
        )
    except ServiceUnavailableError:
        return None
    return list(response.result.names)


@ends_bounded  # as a program it ends within a bounded time once its work is done
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="param_set",
        description="Set parameter (like `ros2 param set`; several pairs: atomically).",
    )
    parser.add_argument("node_name", help="Name of the ROS node")
    parser.add_argument(
        "--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well"
    )
    parser.add_argument("parameter_name", help="Name of the parameter")
    parser.add_argument("value", help="Value of the parameter")
    parser.add_argument(
        "more",
        nargs="*",
        metavar="NAME VALUE",
        help="further parameters, set together with the first one atomically (our extension)",
    )
    parser.add_argument(
        "--timeout",
        metavar="N",
        type=int,
        default=DEFAULT_TIMEOUT,
        help="Wait for N seconds until node becomes available (default %(default)s sec: "
        "without a ros2 daemon this process discovers the graph itself)",
    )
    args = parser.parse_intermixed_args(argv)
    if len(args.more) % 2:
        parser.error("parameters come in NAME VALUE pairs; the last name has no value")
    pairs = [(args.parameter_name, args.value)]
    pairs += list(zip(args.more[0::2], args.more[1::2], strict=True))
    try:
        outcome = set_parameters(
            args.node_name, pairs, args.timeout, include_hidden_nodes=args.include_hidden_nodes
        )
    except ParamSetError as error:
        print(error, file=sys.stderr)
        return EXIT_FAILURE
    print(outcome.message, file=sys.stdout if outcome.successful else sys.stderr)
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
