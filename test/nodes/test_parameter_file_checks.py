"""Malformed parameter files and -p rules (issue 18, item 6): one line naming the file (or
the rule) and the problem, exit code 2 like every other bad parameter, no traceback; a file
section for no node of the process is warned.  On main each of these ended in rcl's
RCLError traceback (exit 1), and a misspelled section was ignored without a word."""

import os
import subprocess
import sys

import pytest
from rhothetaphi_ros.parameter_files import (
    ParameterFileError,
    check_parameter_file,
    check_ros_arguments,
)

GOOD = "simulator:\n  ros__parameters:\n    dt: 0.001\n    initial_positions: [0.0, 0.5, 1.0]\n"

MALFORMED = {
    "anchors": (
        "base: &b\n  ros__parameters:\n    dt: 0.001\nsimulator: *b\n",
        "YAML anchor &b at line 1: rcl's parameter parser does not support anchors",
    ),
    "top_level_list": ("- simulator\n- controller\n", "the top level is a list"),
    "mixed_array": (
        "simulator:\n  ros__parameters:\n    initial_positions: [0, 0.5, 1]\n",
        "parameter 'initial_positions': mixed-type array (line 3): entry 0 is an integer, "
        "entry 1 a double ('0.5')",
    ),
    "nested_array": (
        "simulator:\n  ros__parameters:\n    initial_positions: [[0.0], [1.0]]\n",
        "an array of arrays or mappings",
    ),
    "no_ros_parameters": ("simulator:\n  dt: 0.001\n", "section 'simulator/dt' is not a mapping"),
    "not_yaml": ("simulator: [\n", "not valid YAML"),
    "empty": ("", "empty: expected"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_are_one_line_naming_the_file(tmp_path, case):
    text, words = MALFORMED[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    with pytest.raises(ParameterFileError) as raised:
        check_parameter_file(path)
    message = str(raised.value)
    assert message.startswith(f"{path}: ") and words in message, message
    assert "\n" not in message


def test_a_directory_a_fifo_and_a_missing_relative_file(tmp_path):
    with pytest.raises(ParameterFileError, match="is a directory"):
        check_parameter_file(tmp_path)
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ParameterFileError, match="not a regular file"):
        check_parameter_file(fifo)  # never opened: it would block
    with pytest.raises(ParameterFileError) as raised:
        check_parameter_file("config/simulator.yaml", cwd=tmp_path)
    assert f"no such file (relative to the working directory {tmp_path})" in str(raised.value)
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "simulator.yaml").write_text(GOOD)
    assert check_parameter_file("config/simulator.yaml", cwd=tmp_path) == ["simulator"]


def test_well_formed_files_pass_with_their_sections(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(
        GOOD + "/**:\n  ros__parameters:\n    use_sim_time: true\n"
        "/ns:\n  controller:\n    ros__parameters:\n"
        "      damping: {mode: critical, gains: [1.0, 2.0e-3, .inf]}\n"
        "      y_tasks: ['point a y', \"joint b\"]\n      flags: [true, false]\n"
    )
    assert check_parameter_file(path) == ["simulator", "/**", "/ns/controller"]


@pytest.mark.parametrize(
    ("rule", "words"),
    [
        ("y_goal:=[", "-p 'y_goal:=[': not valid YAML"),
        ("y_goal:=[1, 2.5]", "mixed-type array"),
        ("y_goal", "expected NAME:=VALUE"),
    ],
)
def test_malformed_p_rules_are_one_line(rule, words):
    with pytest.raises(ParameterFileError) as raised:
        check_ros_arguments(["controller", "--ros-args", "-p", rule], ["controller"])
    assert words in str(raised.value)


def test_sections_for_no_node_of_the_process_are_warned(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(GOOD.replace("simulator:", "simulatr:") + GOOD)
    args = ["simulator", "--ros-args", "--params-file", str(path)]
    (warning,) = check_ros_arguments(args, ["simulator"])
    assert warning.startswith(f"{path}: section 'simulatr' matches no node of this process")
    assert check_ros_arguments([*args, "-r", "__node:=simulatr"], ["simulator"]) == [
        f"{path}: section 'simulator' matches no node of this process (simulatr): its "
        f"parameters are ignored (a typo?)"
    ]
    both = ["composed", "--ros-args", "--params-file", str(path)]
    renamed = [*both, "-r", "simulator:__node:=simulatr"]  # one node of a composed process
    (warning,) = check_ros_arguments(renamed, ["simulator", "controller"])
    assert "section 'simulator' matches no node of this process (simulatr, controller)" in warning
    # after "--" the arguments are the program's, not ROS's
    assert check_ros_arguments(["x", "--ros-args", "--", "-p", "y_goal:=["], ["x"]) == []


def run(module, args, cwd):
    env = {**os.environ, "RHOTHETAPHI_DISCOVERY_WAIT": "0"}
    return subprocess.run(
        [sys.executable, "-m", module, "--ros-args", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize("case", ["anchors", "top_level_list", "mixed_array"])
def test_the_simulator_refuses_a_malformed_file_in_one_line_with_exit_2(tmp_path, case):
    pytest.importorskip("rclpy")
    text, words = MALFORMED[case]
    (tmp_path / "p.yaml").write_text(text)
    done = run("rhothetaphi_sim.simulator_node", ["--params-file", "p.yaml"], tmp_path)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and words in done.stderr, done.stderr
    assert "simulator: error: p.yaml: " in done.stderr


def test_the_controller_refuses_a_directory_a_missing_file_and_a_bad_rule(tmp_path):
    pytest.importorskip("rclpy")
    for args, words in (
        (["--params-file", str(tmp_path)], "is a directory"),
        (["--params-file", "config/controller.yaml"], "no such file (relative to the working"),
        (["-p", "y_goal:=["], "controller: error: -p 'y_goal:=[': not valid YAML"),
    ):
        done = run("rhothetaphi_control.controller_node", args, tmp_path)
        assert done.returncode == 2, done.stderr
        assert "Traceback" not in done.stderr and words in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_the_simulator_warns_of_a_misspelled_section_and_runs(tmp_path):
    pytest.importorskip("rclpy")
    (tmp_path / "p.yaml").write_text(GOOD.replace("simulator:", "simulatr:"))
    done = run(
        "rhothetaphi_sim.simulator_node",
        ["--params-file", "p.yaml", "-p", "duration:=0.01", "-p", "lock_memory:=false"]
        + ["-p", "realtime_priority:=0"],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert (
        "simulator: warning: p.yaml: section 'simulatr' matches no node of this process "
        "(simulator)" in done.stderr
    ), done.stderr


def test_a_later_file_giving_another_type_is_refused_naming_both(tmp_path):
    # main: `publish_rate: 1e999` (strtod overflows: a string to rcl) after the shipped
    # `publish_rate: 500.0` was merged by rcl into one value of two types, and the simulator
    # ran at 500 Hz without a word
    first, second = tmp_path / "shipped.yaml", tmp_path / "mine.yaml"
    first.write_text("simulator:\n  ros__parameters:\n    publish_rate: 500.0\n")
    second.write_text("simulator:\n  ros__parameters:\n    publish_rate: 1e999\n")
    args = ["simulator", "--ros-args", "--params-file", str(first), "--params-file", str(second)]
    with pytest.raises(ParameterFileError) as raised:
        check_ros_arguments(args, ["simulator"])
    text = str(raised.value)
    assert str(second) in text and str(first) in text and "\n" not in text
    assert "publish_rate: a string ('1e999' at line 3) where" in text and "gives a double" in text
    # the same type again, another section, or another parameter: fine
    second.write_text(
        "/simulator:\n  ros__parameters:\n    publish_rate: 1000.0\n"
        "controller:\n  ros__parameters:\n    publish_rate: 1e999\n"
    )
    assert check_ros_arguments(args, ["simulator", "controller"]) == []


@pytest.mark.parametrize(
    "text, kind",
    [
        ("1e3", "double"),
        ("1e999", "string"),
        ("-1e999", "string"),
        ("1e-999", "string"),
        ("0.0e-999", "double"),
        (".inf", "double"),
        ("9223372036854775807", "integer"),
        ("9223372036854775808", "double"),
    ],
)
def test_scalar_types_are_rcls(text, kind):
    # rcl's parser: strtol, then strtod, each refused on ERANGE (the text is then a string)
    import yaml
    from rhothetaphi_ros.parameter_files import _rcl_scalar_type

    assert _rcl_scalar_type(yaml.compose(text)) == kind


#: YAML syntax errors: (text, the problem, its line and column as an editor counts them).
YAML_SYNTAX_ERRORS = {
    "unclosed_flow": (
        "controller:\n  ros__parameters:\n    y_goal: [0.5\n    z_goal: 1\n",
        "expected ',' or ']', but got ':' (line 4, column 11)",
    ),
    "bad_indent": (
        "controller:\n  ros__parameters:\n    y_goal: [0.5]\n   z_goal: 1\n",
        "(line 4, column 4)",
    ),
    "tab": ("controller:\n\tros__parameters: {}\n", "(line 2, column 1)"),
}


@pytest.mark.parametrize("case", sorted(YAML_SYNTAX_ERRORS))
def test_a_yaml_syntax_error_is_one_bounded_line_with_file_line_and_column(tmp_path, case):
    """PyYAML's own message spans 5-7 lines (context, quoted source, caret) and names
    "<unicode string>": read_ros_parameters (offline, the demo, the study) printed it as is."""
    from rhothetaphi_ros.parameter_files import read_ros_parameters

    text, words = YAML_SYNTAX_ERRORS[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    for read in (
        lambda: read_ros_parameters(path, "controller"),
        lambda: check_parameter_file(path),
    ):
        with pytest.raises(ParameterFileError) as raised:
            read()
        message = str(raised.value)
        assert message.startswith(f"{path}: not valid YAML: ") and words in message, message
        assert "\n" not in message and "unicode string" not in message, message
        assert len(message) < len(str(path)) + 250, message
