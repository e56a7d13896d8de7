"""Which robot the nodes run (rhothetaphi_ros.robot_description), ROS-free: URDF text or a
file, at most one; the topic source; what the controller's parameter set and the simulator's
plant model and the offline loop make of it."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from rhothetaphi_bringup.offline import load_setup
from rhothetaphi_control.parameters import (
    ControllerParameters,
    robot_description_from_topic,
    robot_from_parameters,
)
from rhothetaphi_ros.parameter_files import packaged_config_file
from rhothetaphi_ros.parameter_schema import ParameterError
from rhothetaphi_ros.robot_description import load_robot_description, robot_description_source
from rhothetaphi_sim.parameters import SIMULATOR_PARAMETERS
from rhothetaphi_sim.plant_model import load_plant_backend

from rhothetaphi_description import urdf_file
from rhothetaphi_model import RhothetaphiClosedForm, RobotDescriptionError, default_robot_file

URDF = urdf_file().read_text()
HEAVY = URDF.replace('<mass value="0.772"/>', '<mass value="1.0"/>')
BROKEN = URDF.replace('effort="60.0"', 'effort="lots"')


def test_neither_text_nor_file_is_the_packaged_rhothetaphi():
    robot = load_robot_description("", "")
    assert robot.description.source == str(default_robot_file())


def test_urdf_text_or_file_gives_that_robot(tmp_path):
    robot = load_robot_description(HEAVY, "")
    assert robot.description.bodies[-1].mass == 1.0 and robot.description.source == "URDF text"
    path = tmp_path / "heavy.urdf"
    path.write_text(HEAVY)
    assert load_robot_description("", str(path)).description.bodies[-1].mass == 1.0
    assert load_robot_description("  \n", str(path)).description.source == str(path)


@pytest.mark.parametrize(
    ("text", "file", "source", "parameter", "words"),
    [
        (URDF, "robot.yaml", "parameter", "robot_description", r"'robot.yaml'\), not both"),
        (URDF, "", "topic", "robot_description", "leave robot_description empty"),
        ("", "robot.yaml", "topic", "robot_description_file", "leave robot_description_file"),
        ("", "", "latched", "robot_description_source", "expected one of parameter, topic"),
        (5, "", "parameter", "robot_description", "expected a string"),
        ("", None, "parameter", "robot_description_file", "expected a string"),
    ],
)
def test_contradictions_are_refused_naming_the_parameter(text, file, source, parameter, words):
    with pytest.raises(ParameterError, match=words) as raised:
        robot_description_source(text, file, source)
    assert raised.value.parameter == parameter


def test_malformed_urdf_text_names_the_parameter_element_and_field():
    with pytest.raises(ParameterError) as raised:
        load_robot_description(BROKEN, "")
    assert raised.value.parameter == "robot_description"
    assert str(raised.value) == (
        "parameter 'robot_description': URDF text: joint 'alpha1': field 'limit effort': "
        "must be a number, got 'lots'"
    )
    with pytest.raises(ParameterError, match="a file name goes in robot_description_file"):
        load_robot_description("config/robots/arm.urdf", "")


def test_controller_parameters_carry_and_check_the_source():
    robot = load_robot_description(URDF, "")
    p = ControllerParameters.from_dict(robot, {"robot_description": URDF}, strict=True)
    assert p.as_dict()["robot_description"] == URDF
    assert p.as_dict()["robot_description_source"] == "parameter"
    assert URDF not in repr(p)  # the text is not repeated in every log of the set
    with pytest.raises(ParameterError) as raised:
        ControllerParameters.from_dict(robot, {"robot_description_source": "file"})
    assert raised.value.parameter == "robot_description_source"


def test_the_controller_waits_on_the_topic_only_when_told():
    assert not robot_description_from_topic({})
    assert not robot_description_from_topic({"robot_description": URDF})
    assert robot_description_from_topic({"robot_description_source": "topic"})
    params = {"robot_description_source": "topic"}
    with pytest.raises(ParameterError, match="no robot description received"):
        robot_from_parameters(params)
    assert robot_from_parameters(params, received=HEAVY).description.bodies[-1].mass == 1.0
    with pytest.raises(RobotDescriptionError, match="^URDF on /robot_description: joint"):
        robot_from_parameters(params, received=BROKEN)


def test_the_simulator_declares_robot_description_and_builds_its_plant_from_it():
    assert "robot_description" in {p.name for p in SIMULATOR_PARAMETERS}
    assert isinstance(load_plant_backend("", "closed_form", URDF).model, RhothetaphiClosedForm)
    heavy = load_plant_backend("", "description", HEAVY).model
    assert heavy.description.bodies[-1].mass == 1.0
    with pytest.raises(ParameterError, match=r"robot_description \(URDF text\) is another robot"):
        load_plant_backend("", "closed_form", HEAVY)


def test_the_offline_loop_reads_robot_description_from_the_parameter_files(tmp_path):
    config = default_robot_file().parents[3] / "rhothetaphi_bringup" / "config"
    files = {}
    for node in ("controller", "simulator"):
        data = yaml.safe_load((config / f"{node}.yaml").read_text())
        if node == "simulator":
            data[node]["ros__parameters"]["robot_description"] = HEAVY
            # another robot than the paper's: the closed form would refuse it (as in the node)
            data[node]["ros__parameters"]["plant_model"] = "description"
        else:  # a controller that waits on the topic names no robot: the simulator's counts
            data[node]["ros__parameters"]["robot_description_source"] = "topic"
        files[node] = tmp_path / f"{node}.yaml"
        files[node].write_text(yaml.safe_dump(data))
    robot, parameters, _, _ = load_setup("", files["controller"], files["simulator"])
    assert robot.description.bodies[-1].mass == 1.0
    assert parameters.robot_description_source == "topic"
    paper, _, _, _ = load_setup("", config / "controller.yaml", config / "simulator.yaml")
    q = np.array([0.1, 0.4, 0.6])
    assert not np.allclose(robot.gravity(q), paper.gravity(q))


def test_a_package_uri_is_resolved_from_the_python_distribution():
    from rhothetaphi_ros.robot_description import resolve_robot_file

    path = resolve_robot_file(
        "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
    )
    assert path.endswith("share/example-robot-data/robots/panda_description/urdf/panda.urdf")
    assert resolve_robot_file("robots/arm.urdf") == "robots/arm.urdf"  # a path as it is


@pytest.mark.parametrize(
    ("uri", "words"),
    [
        ("package://no-such-package-xyz/robot.urdf", "`pip install no-such-package-xyz`"),
        ("package://example-robot-data/robots/none.urdf", "no file robots/none.urdf"),
        ("package://example-robot-data", "expected package://<package>/<path"),
    ],
)
def test_an_unresolvable_package_uri_names_the_parameter_and_the_fix(uri, words):
    with pytest.raises(ParameterError, match="robot_description_file") as error:
        load_robot_description("", uri)
    assert words in str(error.value)


def test_the_offline_loop_names_the_file_whose_package_is_missing(tmp_path):
    config = Path(packaged_config_file("panda/controller.yaml"))
    controller = tmp_path / "controller.yaml"
    controller.write_text(
        config.read_text().replace("package://example-robot-data", "package://no-such-pkg-xyz")
    )
    simulator = tmp_path / "simulator.yaml"
    simulator.write_text("simulator:\n  ros__parameters:\n    dt: 0.002\n")
    with pytest.raises(ValueError, match=f"{controller}: parameter 'robot_description_file'"):
        load_setup("", controller, simulator)
