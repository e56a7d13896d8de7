"""No input crashes a node or silently stops control (issue 9, item 5): hostile answer tags,
parameter requests with unknown type codes, control-law failures, unusable descriptions."""

import math
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import (  # noqa: E402
    Observer,
    set_parameters,
    start_controller,
    start_simulator,
    stop_cleanly,
)

pytestmark = [pytest.mark.ros]

BAD_TAGS = ("answers:\u00b2.000000000", "answers:" + "9" * 5000 + ".000000000")


def send_command(observer, publisher, data, label=None):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    msg = Float64MultiArray()
    msg.data = [float(v) for v in data]
    if label is not None:
        msg.layout.dim = [MultiArrayDimension(label=label, size=len(data), stride=len(data))]
    publisher.publish(msg)


def command_publisher(observer):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
    )
    return observer.node.create_publisher(Float64MultiArray, "/effort_controller/commands", qos)


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_malformed_answer_tags_neither_kill_the_simulator_nor_answer_lockstep(mode):
    observer = Observer()
    simulator = start_simulator(mode=mode, lockstep_resend_period=0.2)
    try:
        publisher = command_publisher(observer)
        observer.wait_connected(
            publishers={"/joint_states": 1}, subscribers={"/effort_controller/commands": 1}
        )
        for label in BAD_TAGS:
            send_command(observer, publisher, [0.0, 0.0, 0.0], label)
        time.sleep(0.5)
        assert simulator.proc.poll() is None, simulator.output()
        if mode == "lockstep":
            # Never taken for the answer: the simulator still waits at t = 0 (resending it).
            with observer.lock:
                assert {record[0] for record in observer.joint_states} == {0}
            send_command(observer, publisher, [0.0, 0.0, 0.0])  # untagged: the answer
            observer.wait_for_joint_state(
                lambda record: record[0] > 0, timeout=10, what="a step after the answer"
            )
        else:
            observer.wait_for_joint_state(
                lambda record: record[0] > 0, timeout=10, what="realtime states go on"
            )
    finally:
        observer.close()
        stop_cleanly(simulator)
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["invalid_tag"] == len(BAD_TAGS)
    if mode == "lockstep":
        assert statistics["stale"] >= len(BAD_TAGS)
    assert "malformed answer tag" in simulator.output()


def call_service(observer, srv_type, name, request, timeout=10.0):
    client = observer.node.create_client(srv_type, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert future.done(), f"{name}: no response within {timeout} s"
        return future.result()
    finally:
        observer.node.destroy_client(client)


def test_unknown_parameter_type_codes_are_refused_and_both_nodes_keep_running():
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters, SetParametersAtomically

    observer = Observer()
    simulator = start_simulator()
    controller = start_controller()
    try:
        for node, name, good in (
            ("/simulator", "command_timeout", 0.06),
            ("/controller", "state_timeout", 0.2),
        ):
            bad = Parameter(name=name, value=ParameterValue(type=99))
            response = call_service(
                observer,
                SetParameters,
                f"{node}/set_parameters",
                SetParameters.Request(parameters=[bad]),
            )
            (result,) = response.results
            assert not result.successful and repr(name) in result.reason
            assert "99" in result.reason, result.reason
            response = call_service(
                observer,
                SetParametersAtomically,
                f"{node}/set_parameters_atomically",
                SetParametersAtomically.Request(parameters=[bad]),
            )
            assert not response.result.successful and "99" in response.result.reason
            value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=good)
            response = call_service(
                observer,
                SetParameters,
                f"{node}/set_parameters",
                SetParameters.Request(parameters=[Parameter(name=name, value=value)]),
            )
            assert response.results[0].successful, response.results[0].reason
        assert simulator.proc.poll() is None and controller.proc.poll() is None
    finally:
        observer.close()
        stop_cleanly(controller)
        stop_cleanly(simulator)


#: A(q) = diag(m j2^2, m): singular at j2 = 0, outside the joint range [0.2, 1].
SLIDER = (Path(__file__).resolve().parents[1] / "robots" / "slider.yaml").read_text()
SLIDER_OVERRIDES = {
    "y_tasks": "['joint j2']",
    "z_tasks": "['joint j1']",
    "y_goal": "[0.5]",
    "z_goal": "[0.0]",
    "y_weights": "[10.0]",
    "z_weights": "[10.0]",
    "damping.gains": "[1.0, 2.0]",
}


def test_a_control_law_failure_is_reported_as_such_and_the_loop_goes_on(tmp_path):
    """A state the reader accepts where the control law fails (A(q) singular): the controller
    says the control law failed (not 'rejected joint state'), sends the fallback effort tagged
    as the answer, and computes normally again for the next state; y_weights [1e308] is
    refused when set; resting on a hard stop away from the goal is warned about."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    path = tmp_path / "slider.yaml"
    path.write_text(SLIDER)
    observer = Observer()
    commands = []
    observer.node.create_subscription(
        Float64MultiArray,
        "/effort_controller/commands",
        lambda msg: commands.append((msg.layout.dim[0].label, list(msg.data))),
        10,
    )
    states = observer.node.create_publisher(JointState, "/joint_states", 10)
    controller = start_controller(robot_description_file=str(path), **SLIDER_OVERRIDES)
    try:
        observer.wait_connected(
            publishers={"/effort_controller/commands": 1}, subscribers={"/joint_states": 1}
        )

        def answer(sec, position, velocity):
            msg = JointState(name=["j1", "j2"], position=position, velocity=velocity)
            msg.header.stamp.sec = sec
            tag = f"answers:{sec}.000000000"
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                states.publish(msg)
                time.sleep(0.1)
                for label, data in list(commands):
                    if label == tag:
                        return data
            raise TimeoutError(f"no command {tag}\n{controller.output()}")

        assert answer(1, [0.0, 0.0], [0.5, 0.0]) == [-0.5, 0.0]  # fallback: braking
        controller.wait_for_line(lambda line: "control law failed" in line, timeout=10)
        successful, message = set_parameters("/controller", y_weights="[1.0e+308]")
        assert not successful and "y_weights" in message and "1e+12" in message, message
        assert answer(2, [0.0, 0.5], [0.0, 0.0]) == [0.0, 0.0]  # at the goal: computed again
        # At rest on the j2 stop (0.2), 0.3 off the goal, for more than 2 s of state time.
        for sec in (10, 11, 13):
            answer(sec, [0.0, 0.2], [0.0, 0.0])
        controller.wait_for_line(lambda line: "rested on a hard stop" in line, timeout=10)
    finally:
        observer.close()
        stop_cleanly(controller)
    assert "rejected joint state" not in "\n".join(controller.lines)
    statistics = controller.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["control_failures"] >= 1 and statistics["samples"] >= 1


def robot_file(tmp_path, name, modify):
    import copy

    import yaml

    from rhothetaphi_model import default_robot_file

    data = yaml.safe_load(default_robot_file().read_text())
    data = copy.deepcopy(data)
    modify({b["name"]: b for b in data["bodies"]})
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def refused_at_start(module, path):
    from procutil import python_process

    process = python_process(
        ["-m", module, "--ros-args", "-p", f"robot_description_file:={path}"],
        name=module.rsplit(".", 1)[-1],
    )
    code = process.proc.wait(timeout=60)
    process.stop()
    return code, process.output()


def test_descriptions_that_cannot_be_simulated_are_refused_at_start(tmp_path):
    heavy = robot_file(tmp_path, "heavy.yaml", lambda b: b["telescope"].update(mass=1e308))
    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 100_000 + "]" * 100_000 + "\n")
    for module, path, words in (
        ("rhothetaphi_sim.simulator_node", heavy, "body 'telescope': field 'mass'"),
        ("rhothetaphi_sim.simulator_node", deep, "nested too deeply"),
        ("rhothetaphi_control.controller_node", heavy, "body 'telescope': field 'mass'"),
    ):
        code, output = refused_at_start(module, path)
        name = module.rsplit(".", 1)[-1].removesuffix("_node")
        assert code == 2, output
        assert f"{name}: error: {path}: " in output and words in output, output
        assert "Traceback" not in output and '"ready"' not in output, output


def test_an_unclamped_huge_command_brakes_the_plant_and_never_publishes_nan(tmp_path):
    def unlimited(bodies):
        for b in bodies.values():
            if "joint" in b:
                b["joint"]["effort"] = float("inf")

    path = robot_file(tmp_path, "unlimited.yaml", unlimited)
    observer = Observer()
    simulator = start_simulator(robot_description_file=str(path), plant_model="description")
    try:
        publisher = command_publisher(observer)
        observer.wait_connected(
            publishers={"/joint_states": 1}, subscribers={"/effort_controller/commands": 1}
        )
        for _ in range(5):
            send_command(observer, publisher, [1e300, 1e300, 1e300])
            time.sleep(0.05)
        simulator.wait_for_line(lambda line: "plant: step refused" in line, timeout=10)
        record = observer.wait_for_joint_state(
            lambda record: True, timeout=10, what="states after the fault"
        )
        assert simulator.proc.poll() is None, simulator.output()
    finally:
        observer.close()
        stop_cleanly(simulator)
    with observer.lock:
        states = list(observer.joint_states)
    assert record in states
    assert all(
        math.isfinite(v)
        for _, position, velocity, effort in states
        for v in (*position, *velocity, *effort)
    )
    statistics = simulator.last_json(lambda r: r.get("event") == "stopped")
    assert statistics["plant_faults"] >= 1
