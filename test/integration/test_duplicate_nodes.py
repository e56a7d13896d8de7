"""Two nodes of one fully qualified name on one domain: the second refuses to start (exit 2)
and names the one already on the graph (ROS 2 allows duplicates, but their parameter
services collide and every `param set` may reach either)."""

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from procutil import python_process  # noqa: E402
from rosutil import (  # noqa: E402
    CONTROLLER_YAML,
    SIMULATOR_YAML,
    start_controller,
    start_simulator,
    stop_cleanly,
)

#: Discovery under this shared machine's load once took over the nodes' default 1 s.
DISCOVERY_WAIT = {"RHOTHETAPHI_DISCOVERY_WAIT": "5"}


def second_instance(module: str, params_file: str, *extra: str):
    process = python_process(
        ["-m", module, "--ros-args", "--params-file", params_file, *extra],
        name="second",
        env=DISCOVERY_WAIT,
    )
    try:
        process.proc.wait(timeout=30)
    finally:
        code = process.stop()
        print(f"--- second {module} (exit {code}) ---\n{process.output()}")
    return code, "\n".join(process.lines)


@pytest.mark.parametrize(
    "start_first, module, params_file, name",
    [
        (start_simulator, "rhothetaphi_sim.simulator_node", SIMULATOR_YAML, "/simulator"),
        (start_controller, "rhothetaphi_control.controller_node", CONTROLLER_YAML, "/controller"),
    ],
)
def test_second_node_of_the_same_name_exits_2_naming_the_first(
    start_first, module, params_file, name
):
    first = start_first()
    try:
        code, output = second_instance(module, params_file)
        assert code == 2, output
        # at its start-up check, or (discovery later than its 5 s, seen under load) once running
        assert (
            f"a node {name} is already running on ROS_DOMAIN_ID" in output
            or f"a node {name} started" in output
            and "this one stops (exit 2)" in output
        ), output
        assert "Traceback" not in output, output
        # The first one is untouched, and a second one under another name starts.
        assert first.proc.poll() is None
        renamed = python_process(
            ["-m", module, "--ros-args", "--params-file", params_file, "-r", "__node:=twin"],
            name="twin",
        )
        try:
            renamed.wait_for_json(lambda r: r.get("event") == "ready", timeout=30)
        finally:
            stop_cleanly(renamed)
    finally:
        stop_cleanly(first)


def test_a_killed_nodes_lingering_entry_does_not_block_its_replacement():
    """SIGKILL leaves the node in the graph of the processes that knew it for the DDS lease
    (20 s), but a new process never hears from it: a replacement starts at once."""
    first = start_controller()
    first.proc.kill()
    first.stop()
    replacement = python_process(
        [
            "-m",
            "rhothetaphi_control.controller_node",
            "--ros-args",
            "--params-file",
            CONTROLLER_YAML,
        ],
        name="replacement",
        env=DISCOVERY_WAIT,
    )
    try:
        replacement.wait_for_json(lambda r: r.get("event") == "ready", timeout=30)
        assert not any("already running" in line for line in replacement.lines)
    finally:
        stop_cleanly(replacement)


@pytest.mark.parametrize(
    "start_first, module, params_file, name, extra",
    [
        (start_simulator, "rhothetaphi_sim.simulator_node", SIMULATOR_YAML, "/simulator", ()),
        (
            start_simulator,
            "rhothetaphi_sim.simulator_node",
            SIMULATOR_YAML,
            "/simulator",
            ("-p", "mode:=lockstep"),
        ),
        (
            start_controller,
            "rhothetaphi_control.controller_node",
            CONTROLLER_YAML,
            "/controller",
            (),
        ),
    ],
    ids=["simulator", "lockstep-simulator", "controller"],
)
def test_a_namesake_found_only_once_running_stops_the_later_one(
    start_first, module, params_file, name, extra
):
    """Discovery under load found the running node after the newcomer's start-up check (2.8
    and 3.2 s against its 1 s, benchmarks/study_duplicate_start.py): here the check is off
    (RHOTHETAPHI_DISCOVERY_WAIT=0), so only the running newcomer can find the older node, and
    it must stop by itself (exit 2, one line) while the older one runs on (main: both ran)."""
    first = start_first()
    try:
        newcomer = python_process(
            ["-m", module, "--ros-args", "--params-file", params_file, *extra],
            name="newcomer",
            env={"RHOTHETAPHI_DISCOVERY_WAIT": "0"},
        )
        try:
            newcomer.wait_for_json(lambda r: r.get("event") == "ready", timeout=30)
            newcomer.proc.wait(timeout=60)
        finally:
            code = newcomer.stop()
            print(f"--- newcomer (exit {code}) ---\n{newcomer.output()}")
        output = newcomer.output()
        assert code == 2, output
        assert f"a node {name} started" in output and "this one stops (exit 2)" in output
        assert "Traceback" not in output, output
        assert first.proc.poll() is None
        assert not any("this one stops" in line for line in first.lines), first.output()
    finally:
        stop_cleanly(first)
