"""Glue between the control core's parameter descriptions and ROS 2 parameters.

The control core (parameters.py) owns names, defaults, descriptions and validation; this
module turns a ParameterDescription into an rcl_interfaces ParameterDescriptor (type,
description, read_only, FloatingPointRange for bounded doubles) and ROS parameter values into
the plain Python values ControllerParameters reads.  NODE_PARAMETERS are the node's own
(timing and QoS), declared the same way.  guard_parameter_services makes both nodes'
SetParameters services answer every request (see there).
"""

from __future__ import annotations

import difflib
import os
import time
from array import array

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterNotDeclaredException,
)
from rclpy.parameter import Parameter

from .parameter_schema import (
    LOCK_MEMORY_PARAMETER,
    ParameterDescription,
    ParameterError,
    realtime_priority_parameter,
)

_TYPES = {
    "bool": (ParameterType.PARAMETER_BOOL, Parameter.Type.BOOL),
    "double": (ParameterType.PARAMETER_DOUBLE, Parameter.Type.DOUBLE),
    "integer": (ParameterType.PARAMETER_INTEGER, Parameter.Type.INTEGER),
    "string": (ParameterType.PARAMETER_STRING, Parameter.Type.STRING),
    "double_array": (ParameterType.PARAMETER_DOUBLE_ARRAY, Parameter.Type.DOUBLE_ARRAY),
    "string_array": (ParameterType.PARAMETER_STRING_ARRAY, Parameter.Type.STRING_ARRAY),
}

NODE_PARAMETERS = (
    ParameterDescription(
        "state_timeout",
        0.1,
        "double",
        "Wall-clock seconds without a joint state before the controller warns and stops "
        "commanding (the simulator's command_timeout then brakes the arm); control resumes "
        "with the next state.",
        minimum=1e-4,
        maximum=1e6,
    ),
    ParameterDescription(
        "loop_qos",
        "best_effort",
        "string",
        "Reliability of the /joint_states subscription: 'best_effort' (keep last 1, the "
        "freshest state) or 'reliable' (keep last 1 as well: never a backlog).",
        read_only=True,
    ),
    realtime_priority_parameter(),
    LOCK_MEMORY_PARAMETER,
    ParameterDescription(
        "state_publish_divider",
        1,
        "integer",
        "Publish ControllerState on ~/state for every k-th control sample only (1 = every "
        "sample, what the recorder and the demo need); the command goes out for every "
        "state regardless.",
        minimum=1,
        maximum=1_000_000,
    ),
)


def descriptor_for(description: ParameterDescription) -> ParameterDescriptor:
    """The ROS descriptor of one parameter."""
    ros_type, _ = _TYPES[description.type]
    descriptor = ParameterDescriptor(
        name=description.name,
        type=ros_type,
        description=description.description,
        read_only=description.read_only,
    )
    if description.type == "double" and (
        description.minimum is not None or description.maximum is not None
    ):
        lower = -1e308 if description.minimum is None else float(description.minimum)
        upper = 1e308 if description.maximum is None else float(description.maximum)
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=lower, to_value=upper, step=0.0)
        ]
    elif description.type == "integer" and description.minimum is not None:
        descriptor.integer_range = [
            IntegerRange(
                from_value=int(description.minimum), to_value=int(description.maximum), step=1
            )
        ]
    return descriptor


def plain_value(value):
    """A ROS parameter value as ControllerParameters reads it (lists for arrays)."""
    if isinstance(value, array | tuple):
        return list(value)
    return value


def declare(node, descriptions) -> dict:
    """Declare every description on `node`; {name: value in force} (overrides applied).

    A file value of the wrong type (e.g. 500 for a double) raises ParameterError naming it.
    """
    values = {}
    for description in descriptions:
        default = description.default
        if isinstance(default, tuple):
            default = list(default) if default else _TYPES[description.type][1]
        try:
            parameter = node.declare_parameter(
                description.name, default, descriptor_for(description)
            )
        except InvalidParameterTypeException as error:
            raise ParameterError(
                description.name,
                f"wrong type ({error}); expected {description.type}, e.g. write 500.0 "
                f"rather than 500 for a double",
            ) from error
        except InvalidParameterValueException as error:
            raise ParameterError(description.name, str(error)) from error
        value = parameter.value
        values[description.name] = plain_value(description.default if value is None else value)
    return values


def undeclared_overrides(node) -> list[str]:
    """Names given to `node` (parameter file, ``-p``) that it has not declared.

    ROS ignores such overrides without a word, so a typo (``publish_rte``) would leave the
    default in force unnoticed; the nodes log these names (a warning, not an error: a
    ``/**`` file may rightly hold parameters of other nodes).
    """
    overrides = getattr(node, "_parameter_overrides", {})
    return sorted(
        name
        for name in overrides
        if not node.has_parameter(name) and not name.startswith("qos_overrides.")
    )


def warn_undeclared_overrides(node) -> None:
    """Log one warning naming every override `node` does not know (see undeclared_overrides)."""
    unknown = undeclared_overrides(node)
    if unknown:
        node.get_logger().warning(
            f"ignoring parameter{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}: "
            f"not a parameter of {node.get_fully_qualified_name()} (a typo?)"
        )


_TYPE_CODES = frozenset(t.value for t in Parameter.Type)

#: Most entries an array parameter of either node may have.  Every array either node takes
#: has one entry per joint or per task row (the largest arms here have a few tens of joints,
#: a task set a few tens of rows), so 4096 leaves two orders of magnitude of room.  A longer
#: array is refused by its length alone, before rclpy converts it entry by entry: a
#: 1,000,000-entry y_goal took 1.25 s to refuse on main and the loop stalled meanwhile.
MAX_ARRAY_ENTRIES = 4096

_ARRAY_FIELDS = (
    "byte_array_value",
    "bool_array_value",
    "integer_array_value",
    "double_array_value",
    "string_array_value",
)


def parameter_from_message(message) -> Parameter:
    """An rcl_interfaces/msg/Parameter as an rclpy Parameter; ParameterError naming it if its
    name is empty (rclpy's undeclared-name check lets '' through), its ParameterValue has a
    type code rclpy does not know (Parameter.Type(99) raises) or an array of more than
    MAX_ARRAY_ENTRIES entries (refused by length, before any entry is converted)."""
    if not message.name:
        raise ParameterError("", "empty parameter name: no parameter of this node has it")
    code = message.value.type
    if code not in _TYPE_CODES:
        raise ParameterError(
            message.name,
            f"unknown parameter type {code} in the request "
            f"(rcl_interfaces/msg/ParameterType is {min(_TYPE_CODES)}-{max(_TYPE_CODES)})",
        )
    for field in _ARRAY_FIELDS:
        length = len(getattr(message.value, field))
        if length > MAX_ARRAY_ENTRIES:
            raise ParameterError(
                message.name,
                f"{length} entries in {field}: more than the {MAX_ARRAY_ENTRIES} any array "
                f"parameter of this node may have (refused by length, nothing converted)",
            )
    return Parameter.from_parameter_msg(message)


def on_set_parameters(node, prepare) -> None:
    """All or nothing: `node`'s parameter changes validated as one set before any effect.

    ``prepare(changes)`` receives every parameter of one set request as {name: plain value}
    (SetParametersAtomically: the whole list, once; SetParameters: each parameter alone, as
    rclpy and rclcpp do, each with its own result).  It must not change the node: it
    validates the set against the values in force and either raises ParameterError (the
    set is refused with that reason, nothing changes: neither the parameters rclpy stores
    nor any internal state) or returns a ``commit()`` that puts the validated state in force
    (or None when nothing internal changes).  ``commit`` runs from rclpy's post-set callback,
    i.e. only once rclpy has stored the new values, so the values a GetParameters reads and
    the node's internal state change together or not at all.
    """
    pending = []

    def check(parameters) -> SetParametersResult:
        pending.clear()
        changes = {p.name: plain_value(p.value) for p in parameters}
        try:
            commit = prepare(changes)
        except ParameterError as error:
            node.get_logger().warning(f"parameter change rejected: {error}")
            return _failed(str(error))
        if commit is not None:
            pending.append(commit)
        return SetParametersResult(successful=True)

    def apply(parameters) -> None:
        while pending:
            pending.pop()()

    node.add_on_set_parameters_callback(check)
    node.add_post_set_parameters_callback(apply)


def nearest_name(name: str, names) -> str | None:
    """The declared name closest to a mistyped `name` (``y_gaol`` -> ``y_goal``), or None."""
    close = difflib.get_close_matches(name, sorted(names), n=1, cutoff=0.6)
    return close[0] if close else None


def undeclared_reason(undeclared, declared) -> str:
    """rclpy's "Invalid access to undeclared parameter(s)" with the names in (rclpy's own
    message lists none: it consumes its generator first) and the nearest declared name of each:
    ``Invalid access to undeclared parameter(s): y_gaol (did you mean y_goal?)``."""
    words = []
    for name in undeclared:
        near = nearest_name(name, declared)
        words.append(name + (f" (did you mean {near}?)" if near else ""))
    return "Invalid access to undeclared parameter(s): " + ", ".join(words)


def _failed(reason: str) -> SetParametersResult:
    return SetParametersResult(successful=False, reason=reason)


def _set_atomically(node, messages) -> SetParametersResult:
    """node.set_parameters_atomically for request messages; never raises."""
    try:
        parameters = [parameter_from_message(m) for m in messages]
    except ParameterError as error:
        node.get_logger().warning(f"parameter change rejected: {error}")
        return _failed(str(error))
    try:
        return node.set_parameters_atomically(parameters)
    except ParameterNotDeclaredException:
        undeclared = [p.name for p in parameters if not node.has_parameter(p.name)]
        return _failed(undeclared_reason(undeclared, node.list_parameters([], 0).names))
    except Exception as error:  # a bug in a callback must not kill the node: answer, log
        names = ", ".join(repr(p.name) for p in parameters)
        reason = f"parameter {names}: setting failed with {type(error).__name__}: {error}"
        node.get_logger().error(f"parameter change rejected: {reason}")
        return _failed(reason)


def guard_parameter_services(node) -> None:
    """Make `node`'s set_parameters and set_parameters_atomically services answer every
    request: call once the node is created (both nodes do).

    rclpy's ParameterService turns each request entry into a Parameter outside any try, so a
    ParameterValue with an unknown type code (e.g. 99) raises in the executor and kills the
    node; it also lets any error of an on-set callback through.  The services' callbacks are
    replaced by ones that answer such a request with a failed result whose reason names the
    parameter (and the type code), and keep the node running.  Undeclared names are refused as
    by rclpy.
    """

    def set_parameters(request, response):
        response.results = [_set_atomically(node, [m]) for m in request.parameters]
        return response

    def set_parameters_atomically(request, response):
        response.result = _set_atomically(node, request.parameters)
        return response

    callbacks = {
        SetParameters: set_parameters,
        SetParametersAtomically: set_parameters_atomically,
    }
    replaced = set()
    for service in node.services:
        if service.srv_type in callbacks and service.srv_name.startswith(node.get_name() + "/"):
            service.callback = callbacks[service.srv_type]
            replaced.add(service.srv_type)
    if replaced != callbacks.keys():
        raise RuntimeError(
            f"{node.get_fully_qualified_name()}: no parameter services to guard "
            f"(created with start_parameter_services=False?)"
        )


#: Seconds of graph discovery a starting node watches for another node of its name, unless
#: $RHOTHETAPHI_DISCOVERY_WAIT says otherwise.  On this 2-core machine (localhost discovery,
#: shared load) a running node showed up after 0.0-0.55 s, twice after 1-1.8 s (Fast DDS
#: repeats its participant announcement every few seconds once the first ones are missed):
#: the check is best effort.  Absence can only be concluded when the time is up, so this is what
#: every node start costs.
DUPLICATE_NODE_WAIT = 1.0


class DuplicateNodeError(ValueError):
    """Another node of this fully qualified name is on the graph (the message names it).

    A ValueError like a bad parameter value: a launch-configuration mistake the nodes report
    with exit code 2.
    """


def discovery_wait() -> float:
    """$RHOTHETAPHI_DISCOVERY_WAIT seconds when set (a number >= 0), else DUPLICATE_NODE_WAIT."""
    text = os.environ.get("RHOTHETAPHI_DISCOVERY_WAIT", "")
    try:
        value = float(text)
    except ValueError:
        return DUPLICATE_NODE_WAIT
    return value if value >= 0.0 else DUPLICATE_NODE_WAIT


def refuse_duplicate_node(node, wait: float | None = None) -> None:
    """Raise DuplicateNodeError when another node named like ``node`` is on the graph.

    ROS 2 lets two nodes share a name, but then their parameter services collide (a
    ``param set`` reaches either one) and two runs on one domain mix their data.  Watches
    the graph for ``wait`` (default :func:`discovery_wait`) seconds of discovery, sleeping
    (no spinning needed: the graph cache fills in the background).  Best effort: a node
    discovered later than that is not seen.  Two nodes started at the same instant both
    refuse.  A killed node stays in the graph of the processes that knew it until its DDS
    lease expires (20 s with Fast DDS), but a new process never hears from it, so a
    replacement for a crashed node starts at once.
    """
    wait = discovery_wait() if wait is None else wait
    name = node.get_fully_qualified_name()
    start = time.monotonic()
    while True:
        same = [
            (namespace, other)
            for other, namespace in node.get_node_names_and_namespaces()
            if f"{namespace.rstrip('/')}/{other}" == name
        ]
        seen_after = time.monotonic() - start
        if len(same) > 1:
            domain = node.context.get_domain_id()
            raise DuplicateNodeError(
                f"a node {name} is already running on ROS_DOMAIN_ID {domain} (seen after "
                f"{seen_after:.2f} s of discovery): stop it, use another ROS_DOMAIN_ID, or "
                f"rename this one (--ros-args -r __node:=NAME)"
            )
        if seen_after >= wait:
            return
        time.sleep(0.05)


#: s a namesake must stay on the graph before it is warned about: a newcomer that refuses at
#: its own start-up check (DUPLICATE_NODE_WAIT) leaves the graph well within it.
NAMESAKE_PERSISTS = 3.0
#: s between two looks at the graph (a cached query, tens of microseconds).
GRAPH_CHECK = 0.5
#: s between two warnings of the same kind.
GRAPH_WARNING_PERIOD = 10.0


def namesakes(node, name: str | None = None) -> int:
    """How many nodes on ``node``'s graph carry the fully qualified `name` (default: its own
    name, itself included)."""
    name = node.get_fully_qualified_name() if name is None else name
    return sum(
        f"{namespace.rstrip('/')}/{other}" == name
        for other, namespace in node.get_node_names_and_namespaces()
    )


def publisher_names(node, topic: str) -> list[str]:
    """The fully qualified names of the nodes publishing on `topic` (one per endpoint)."""
    return sorted(
        f"{info.node_namespace.rstrip('/')}/{info.node_name}"
        for info in node.get_publishers_info_by_topic(topic)
    )


#: The hidden topic (`_`: `ros2 topic list` leaves it out) under each node's name on which it
#: publishes, transient local, the wall time it started (NamesakeGuard).
STARTED_TOPIC = "~/_started"
#: Exit code of a node that finds an older namesake once running (as the start-up check's).
NAMESAKE_EXIT = 2


class NamesakeGuard:
    """Of two of our nodes carrying one name, the later-started stops: each publishes the
    wall time it started (builtin_interfaces/Time, ns) on STARTED_TOPIC, transient local, and
    listens on it, so a node hears every namesake's start whenever discovery gets there, however
    late (measured here: up to 3.2 s under load; the start-up check looks for 1 s only).

    Both sides compare the same two numbers, so exactly one of them stops, also across hosts
    with skewed clocks (then "later" is by the stamps).  Equal stamps (the same nanosecond)
    stop neither; a namesake that is not one of ours (no STARTED_TOPIC) is only warned
    about (GraphWatch).  `older_start()` is the earliest older start heard while at least
    two nodes of this name publish on the topic, else None; one heard while the graph shows
    one such publisher is forgotten when the count falls from two, or after
    NAMESAKE_PERSISTS s (it left).
    """

    def __init__(self, node, now_ns: int | None = None):
        from builtin_interfaces.msg import Time
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        qos = QoSProfile(
            depth=10,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.node = node
        self.started_ns = time.time_ns() if now_ns is None else now_ns
        #: the earliest start stamp (ns) heard before this one's (one number: a flood of
        #: stamps on the topic costs no memory)
        self.oldest: int | None = None
        self.publishers_seen = 1
        self.heard_at = 0.0
        self.publisher = node.create_publisher(Time, STARTED_TOPIC, qos)
        self.subscription = node.create_subscription(Time, STARTED_TOPIC, self.heard, qos)
        sec, nanosec = divmod(self.started_ns, 1_000_000_000)
        self.publisher.publish(Time(sec=sec, nanosec=nanosec))

    def heard(self, msg, now: float | None = None) -> None:
        stamp = msg.sec * 1_000_000_000 + msg.nanosec
        if stamp < self.started_ns:
            self.oldest = stamp if self.oldest is None else min(self.oldest, stamp)
            self.heard_at = time.monotonic() if now is None else now

    def older_start(self, now: float | None = None) -> int | None:
        now = time.monotonic() if now is None else now
        # publishers of the topic that carry this node's name: another node cannot stop it by
        # publishing an old stamp there (only a namesake can; without DDS-Security any
        # process can take a name, docs/NODES.md)
        name = self.node.get_fully_qualified_name()
        count = publisher_names(self.node, self.publisher.topic_name).count(name)
        left = self.publishers_seen >= 2 or now - self.heard_at >= NAMESAKE_PERSISTS
        if count < 2 and left:
            self.oldest = None  # the namesake left (or the graph never showed it): stale
        self.publishers_seen = count
        return self.oldest if count >= 2 else None


class GraphWatch:
    """The running node's look at the graph, every GRAPH_CHECK s (``check(now)``):

    - an older namesake of ours (its NamesakeGuard's start stamp, ``node.namesake_guard``):
      this node stops with NAMESAKE_EXIT (one error line; ``node.stop_process(code)`` when
      run_nodes provides it, else its stop_requested), whenever discovery finds it;
    - a second node of its name, on the graph for NAMESAKE_PERSISTS s: a warning every
      GRAPH_WARNING_PERIOD s that parameter calls may reach either (param_set refuses them);
    - `topic` (optional) with more than one publisher: a warning naming them (e.g. the
      controller's /joint_states: a second plant, or fake states).

    Warnings only: discovery can be one-sided for tens of seconds under load (a newcomer that
    does not see the running node, while the running node sees it), so neither side can tell
    reliably which one came second; a name or a publisher is no identity either (without
    DDS-Security any process on the domain can take one; docs/NODES.md).
    """

    def __init__(self, node, topic: str | None = None):
        from .node_runtime import Throttle

        self.node = node
        self.topic = topic
        self.next_check = 0.0
        self.throttles = {kind: Throttle(GRAPH_WARNING_PERIOD) for kind in ("name", "topic")}
        self.first_seen = None  # when the current namesake was first seen

    def check(self, now: float) -> None:
        if now < self.next_check:
            return
        self.next_check = now + GRAPH_CHECK
        node = self.node
        name = node.get_fully_qualified_name()
        guard = getattr(node, "namesake_guard", None)
        older = None if guard is None else guard.older_start()
        if older is not None:
            node.get_logger().error(
                f"a node {name} started {(guard.started_ns - older) * 1e-9:.2f} s before this "
                f"one is running on ROS_DOMAIN_ID {node.context.get_domain_id()} (found "
                f"{(time.time_ns() - guard.started_ns) * 1e-9:.2f} s after this one started): "
                f"this one stops (exit {NAMESAKE_EXIT}); stop the other, use another "
                f"ROS_DOMAIN_ID, or rename this one (--ros-args -r __node:=NAME)"
            )
            stop = getattr(node, "stop_process", None)
            if stop is not None:
                stop(NAMESAKE_EXIT)
            else:
                node.stop_requested = True
            return
        if namesakes(node) < 2:
            self.first_seen = None
        else:
            if self.first_seen is None:
                self.first_seen = now
            persists = now - self.first_seen >= NAMESAKE_PERSISTS
            if persists and self.throttles["name"]():
                node.get_logger().warning(
                    f"a second node named {name} is on ROS_DOMAIN_ID "
                    f"{node.context.get_domain_id()}: parameter calls to {name} may reach "
                    f"either (param_set refuses them); stop it, or rename one "
                    f"(--ros-args -r __node:=NAME)"
                )
        several = self.topic is not None and node.count_publishers(self.topic) > 1
        if several and self.throttles["topic"]():
            publishers = publisher_names(node, self.topic)
            node.get_logger().warning(
                f"{len(publishers)} nodes publish on {self.topic} ({', '.join(publishers)}): "
                f"one expected (a second plant, or fake data?)"
            )
