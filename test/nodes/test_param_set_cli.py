"""param_set does what `ros2 param set` (ros2param, Jazzy) does, against a running node.

Upstream (ros2param/verb/set.py, ros2cli/cli.py): `Set parameter successful[: reason]` on
stdout, exit 0; a refused value `Setting parameter failed[: reason]` on stderr, exit 0 too;
an unknown node `Node not found` on stderr, exit 1; no parameter service in 5 s `Wait for
service timed out waiting for parameter services for node <node>`, exit 1.  The value is
parsed by rclpy.parameter.get_parameter_value.  Several pairs at once (atomic) are ours.
"""

import subprocess
import sys
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from procutil import python_process  # noqa: E402

from rhothetaphi_bringup import param_set  # noqa: E402

HERE = Path(__file__).resolve().parent


def run(*args: str, timeout: str = "10") -> subprocess.CompletedProcess:
    """param_set as a user runs it: a fresh process, its exact output and exit code."""
    return subprocess.run(
        [sys.executable, "-m", "rhothetaphi_bringup.param_set", *args, "--timeout", timeout],
        capture_output=True,
        text=True,
        timeout=60,
    )


def start_target(*args: str):
    target = python_process([str(HERE / "param_target.py"), *args], name="param_target")
    target.wait_for_json(lambda r: "ready" in r, timeout=30)
    return target


@pytest.fixture(scope="module")
def target():
    process = start_target()
    try:
        yield process
    finally:
        process.stop()


# --- the command line, before any ROS call ------------------------------------------------


@pytest.mark.parametrize("timeout", ["nan", "inf", "0.5", "x"])
def test_timeout_is_whole_seconds_as_in_ros2_param_set(timeout, capsys, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("set_parameters called with a bad --timeout")

    monkeypatch.setattr(param_set, "set_parameters", must_not_run)
    with pytest.raises(SystemExit) as exit_info:
        param_set.main(["/controller", "y_goal", "[0.6]", "--timeout", timeout])
    assert exit_info.value.code == 2
    assert "--timeout: invalid int value" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["/n", "a"], ["/n", "a", "1", "b"]])
def test_a_name_without_value_is_a_usage_error(argv, capsys, monkeypatch):
    monkeypatch.setattr(param_set, "set_parameters", None)
    with pytest.raises(SystemExit) as exit_info:
        param_set.main(argv)
    assert exit_info.value.code == 2
    assert "usage: param_set" in capsys.readouterr().err


def test_options_and_negative_values_anywhere(monkeypatch):
    calls = []

    def record(node, pairs, timeout, include_hidden_nodes):
        calls.append((node, pairs, timeout, include_hidden_nodes))
        return param_set.Outcome(True, "Set parameters successful")

    monkeypatch.setattr(param_set, "set_parameters", record)
    argv = ["--timeout", "3", "/n", "a", "-1.5", "--include-hidden-nodes", "b", "-2"]
    assert param_set.main(argv) == 0
    assert calls == [("/n", [("a", "-1.5"), ("b", "-2")], 3, True)]


# --- value parsing: rclpy's own rule ------------------------------------------------------

TEXTS = [
    "0.6", "1", "-1.0", "true", "False", "'1'", "text", "", "null", ".nan", "0x10",
    "[0.6]", "[1, 2]", "[true, false]", "[a, b]", "[]", "[10, 20.5]", "[1.5, -2.25, 3]",
    "[a, 1]", "[[1]]", "[1, 2",
]  # fmt: skip


@pytest.mark.parametrize("text", TEXTS)
def test_values_are_parsed_by_rclpys_get_parameter_value(text):
    from rclpy.parameter import get_parameter_value

    ours = param_set.parameter_value_from_text(text)
    assert repr(ours) == repr(get_parameter_value(string_value=text))  # repr: nan == nan


def test_a_mixed_list_is_a_string_not_a_double_array():
    from rcl_interfaces.msg import ParameterType

    value = param_set.parameter_value_from_text("[10, 20.5]")
    assert value.type == ParameterType.PARAMETER_STRING
    assert value.string_value == "[10, 20.5]"
    value = param_set.parameter_value_from_text("[10.0, 20.5]")
    assert value.type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert list(value.double_array_value) == [10.0, 20.5]


@pytest.mark.parametrize(
    "text", ["{a: 1}", "2024-01-01", "'abc", "a: b: c", "[99999999999999999999]"]
)
def test_values_rclpy_cannot_send_are_refused_before_the_call(text):
    with pytest.raises(ValueError):
        param_set.parameter_value_from_text(text)
    result = run("/no_such_node", "label", text)  # refused before the node is looked for
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr.startswith(f"Cannot set parameter label to {text!r}: ")


# --- against a running node ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "text", "expected"),
    [
        ("flag", "true", True),
        ("count", "5", 5),
        ("ratio", "-0.25", -0.25),
        ("label", "'7'", "7"),
        ("ids", "[3, 4]", [3, 4]),
        ("gains", "[0.5, 1.5]", [0.5, 1.5]),
        ("names", "[x, 'y z']", ["x", "y z"]),
    ],
)
def test_a_value_of_each_type_is_set(target, name, text, expected):
    result = run("/param_target", name, text)
    assert (result.returncode, result.stdout, result.stderr) == (
        0,
        "Set parameter successful\n",
        "",
    )
    record = target.wait_for_json(lambda r: name in r.get("set", {}), timeout=10)
    assert record["set"] == {name: expected}


def test_a_node_name_without_slash_is_absolute(target):
    result = run("param_target", "count", "6")
    assert (result.returncode, result.stdout) == (0, "Set parameter successful\n")


def test_a_successful_set_with_a_reason_prints_it():
    node = start_target("reasons")
    try:
        result = run("/param_target_reasons", "label", "note")
        assert (result.returncode, result.stdout) == (0, "Set parameter successful: noted\n")
    finally:
        node.stop()


@pytest.mark.parametrize(
    ("name", "text", "reason"),
    [
        ("count", "-1", "count must be >= 0"),
        ("fixed", "4.0", "Trying to set a read-only parameter: fixed."),
        # a list mixing integers and doubles is a string (rclpy), and gains is a double array
        ("gains", "[10, 20.5]", "Wrong parameter type, expected 'Type.DOUBLE_ARRAY' got "),
    ],
)
def test_a_refused_value_prints_the_reason_and_exits_0(target, name, text, reason):
    result = run("/param_target", name, text)
    assert result.returncode == 0, "ros2 param set exits 0 when the node refuses"
    assert result.stdout == ""
    assert result.stderr.startswith(f"Setting parameter failed: {reason}"), result.stderr


def test_an_unknown_node_is_not_found_exit_1():
    result = run("/no_such_node", "x", "1", timeout="0")
    assert (result.returncode, result.stdout, result.stderr) == (
        1,
        "",
        "Node not found after 0 s (try --timeout)\n",
    )


def test_the_default_timeout_outlasts_discovery_under_load(monkeypatch):
    """Without a daemon this process discovers the graph itself: up to 1.83 s measured after
    its own start (param_set.DEFAULT_TIMEOUT); ros2's 1 s found a running controller 0 times
    in 10 under load."""
    calls = []
    monkeypatch.setattr(
        param_set,
        "set_parameters",
        lambda node, pairs, timeout, include_hidden_nodes: (
            calls.append(timeout) or param_set.Outcome(True, "Set parameter successful")
        ),
    )
    assert param_set.main(["/controller", "y_goal", "[0.6]"]) == 0
    assert calls == [param_set.DEFAULT_TIMEOUT] and param_set.DEFAULT_TIMEOUT >= 5


@pytest.mark.parametrize(
    ("name", "text", "hint"),
    [
        ("gains", "0.6", 'gains is a double array: write "[0.6]"'),
        ("gains", "[nan]", 'gains is a double array: write "[.nan]"'),
        ("gains", "[10, 20.5]", 'gains is a double array: write "[10.0, 20.5]"'),
        ("ratio", "1", 'ratio is a double: write "1.0"'),
        ("ids", "3", 'ids is an integer array: write "[3]"'),
        ("label", "5", "label is a string: write \"'5'\""),
    ],
)
def test_a_wrong_type_hints_the_right_syntax(target, name, text, hint):
    result = run("/param_target", name, text)
    assert result.returncode == 0
    assert result.stderr.startswith("Setting parameter failed: Wrong parameter type, expected")
    assert result.stderr.endswith(f" ({hint})\n"), result.stderr
    assert result.stderr.count("\n") == 1


def test_an_undeclared_name_is_named_with_the_nearest_declared_one(target):
    """rclpy's own reason is `Invalid access to undeclared parameter(s): []`."""
    result = run("/param_target", "gians", "[0.6]")
    assert (result.returncode, result.stdout) == (0, "")
    assert result.stderr == (
        "Setting parameter failed: Invalid access to undeclared parameter(s): gians "
        "(did you mean gains?)\n"
    )
    result = run("/param_target", "count", "2", "zzz_unknown", "1")
    assert result.stderr == (
        "Setting parameters failed: Invalid access to undeclared parameter(s): zzz_unknown\n"
    )


def test_a_hidden_node_needs_include_hidden_nodes():
    hidden = start_target("hidden")
    try:
        not_found = run("/_param_target", "count", "2", timeout="2").stderr
        assert not_found == "Node not found after 2 s (try --timeout)\n"
        result = run("/_param_target", "count", "2", "--include-hidden-nodes")
        assert (result.returncode, result.stdout) == (0, "Set parameter successful\n")
    finally:
        hidden.stop()


def test_a_node_without_parameter_services_times_out():
    mute = start_target("noservices")
    try:
        with pytest.raises(param_set.ParamSetError) as error:
            param_set.set_parameters(
                "param_target_mute", [("count", "2")], timeout=10, service_timeout=0.5
            )
        assert str(error.value) == (
            "Wait for service timed out waiting for parameter services for node param_target_mute"
        )
    finally:
        mute.stop()


# --- our extension: several pairs, atomically ---------------------------------------------


def test_several_pairs_are_set_atomically(target):
    result = run("/param_target", "count", "7", "ratio", "0.75")
    assert (result.returncode, result.stdout) == (0, "Set parameters successful\n")
    record = target.wait_for_json(lambda r: r.get("set", {}).get("count") == 7, timeout=10)
    assert record["set"] == {"count": 7, "ratio": 0.75}

    refused = run("/param_target", "ratio", "0.1", "count", "-3")
    assert (refused.returncode, refused.stdout) == (0, "")
    assert refused.stderr == "Setting parameters failed: count must be >= 0\n"
    outcome = param_set.set_parameters("/param_target", [("label", "'after'")], timeout=10)
    assert outcome == param_set.Outcome(True, "Set parameter successful")
    record = target.wait_for_json(lambda r: "set" in r, timeout=10)
    assert record["set"] == {"label": "after"}  # nothing of the refused pair came through


def test_a_lost_request_is_sent_again_and_answered(target, monkeypatch):
    """Discovery is independent on the two sides (ros2/rmw_fastrtps#392): a request sent once
    the client saw the node, before the node saw the client, can be lost (measured beside a
    flood: 5 of 315 fresh clients' requests got no answer from the composed process in 5 s).
    The first request is dropped here on purpose: on main param_set then waited its 5 s and
    failed ("no answer"); now it sends it again from a new client after RESEND_AFTER s."""
    from rclpy.client import Client
    from rclpy.task import Future

    sent = []
    call_async = Client.call_async

    def lose_the_first(self, request):
        sent.append(request)
        return Future() if len(sent) == 1 else call_async(self, request)

    monkeypatch.setattr(Client, "call_async", lose_the_first)
    outcome = param_set.set_parameters("/param_target", [("ratio", "0.25")], timeout=10)
    assert outcome == (True, "Set parameter successful") and len(sent) == 2
    target.wait_for_json(lambda r: r.get("set") == {"ratio": 0.25}, timeout=10)
