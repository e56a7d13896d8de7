"""load_robot validation: every error names the file, the body and the field."""

import copy
import math

import numpy as np
import pytest
import yaml

from rhothetaphi_model import (
    RhothetaphiClosedForm,
    RobotDescriptionError,
    TreeRobot,
    default_robot_file,
    load_robot,
)

BASE = yaml.safe_load(default_robot_file().read_text())


def body(data, name):
    return next(b for b in data["bodies"] if b["name"] == name)


def load_modified(tmp_path, modify):
    data = copy.deepcopy(BASE)
    modify(data)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, load_robot(path)


def expect_error(tmp_path, modify, body_name, field, problem):
    with pytest.raises(RobotDescriptionError) as info:
        load_modified(tmp_path, modify)
    message = str(info.value)
    assert str(tmp_path / "robot.yaml") in message
    if body_name is not None:
        assert f"body {body_name!r}" in message
    if field is not None:
        assert f"field {field!r}" in message
    assert problem in message
    return message


def test_default_file_loads_and_matches_closed_form_metadata():
    robot = load_robot(default_robot_file())
    closed_form = RhothetaphiClosedForm()
    assert isinstance(robot, TreeRobot)
    assert robot.n == 3
    assert robot.joint_names == closed_form.joint_names == ("alpha1", "alpha2", "x3")
    assert robot.body_names == closed_form.body_names
    assert robot.joint_types == closed_form.joint_types
    for limits in ("lower_limits", "upper_limits", "velocity_limits", "effort_limits"):
        np.testing.assert_array_equal(getattr(robot, limits), getattr(closed_form, limits))
    np.testing.assert_array_equal(robot.gravity_vector, [0.0, 0.0, -9.81])
    assert robot.upper_limits[0] == math.pi and robot.lower_limits[1] == -math.pi


def test_body_order_in_file_is_free_and_defines_joint_order(tmp_path):
    def reverse(data):
        data["bodies"].reverse()

    _, robot = load_modified(tmp_path, reverse)
    assert robot.joint_names == ("x3", "alpha2", "alpha1")
    reference = load_robot(default_robot_file())
    q = np.array([0.3, -0.4, 0.8])
    np.testing.assert_allclose(robot.inertia(q[::-1]), reference.inertia(q)[::-1, ::-1], atol=1e-15)


CASES = [
    # (modification, body, field, problem)
    (
        lambda d: body(d, "elevation").update(parent="nowhere"),
        "elevation",
        "parent",
        "unknown parent",
    ),
    (
        lambda d: body(d, "azimuth").update(parent="telescope"),
        "azimuth",
        "parent",
        "cycle in the tree",
    ),
    (lambda d: body(d, "telescope").update(parent="telescope"), "telescope", "parent", "cycle"),
    (
        lambda d: d["bodies"].append({"name": "second_base", "parent": None}),
        "second_base",
        "parent",
        "two roots",
    ),
    (lambda d: body(d, "base").update(parent="azimuth"), None, None, "no root body"),
    (
        lambda d: body(d, "azimuth")["joint"].update(type="spherical"),
        "azimuth",
        "joint.type",
        "unknown joint type 'spherical'",
    ),
    (
        lambda d: body(d, "elevation")["joint"].update(axis=[0.0, 0.0, 0.0]),
        "elevation",
        "joint.axis",
        "zero joint axis",
    ),
    (lambda d: body(d, "telescope").update(mass=-0.1), "telescope", "mass", "negative mass"),
    (
        lambda d: body(d, "elevation").update(inertia=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]),
        "elevation",
        "inertia",
        "not symmetric",
    ),
    (
        lambda d: body(d, "elevation")["inertia"].update(ixy=2.0),
        "elevation",
        "inertia",
        "not positive semi-definite",
    ),
    (
        lambda d: body(d, "azimuth").update(inertia={"ixx": 0.01, "iyy": 0.01, "izz": 0.05}),
        "azimuth",
        "inertia",
        "triangle inequality",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(lower=1.0, upper=0.5),
        "telescope",
        "joint.lower",
        "lower limit 1.0 > upper limit 0.5",
    ),
    (lambda d: body(d, "azimuth").update(mass=float("nan")), "azimuth", "mass", "must be finite"),
    (
        lambda d: body(d, "azimuth").update(com=[0.0, float("inf"), 0.0]),
        "azimuth",
        "com[1]",
        "must be finite",
    ),
    (
        lambda d: body(d, "elevation")["joint"].update(origin=[0.0, "x", 0.0]),
        "elevation",
        "joint.origin[1]",
        "must be a number",
    ),
    (lambda d: d.update(gravity=[0.0, 0.0, float("nan")]), None, "gravity[2]", "must be finite"),
    (lambda d: body(d, "telescope").pop("mass"), "telescope", "mass", "missing field"),
    (lambda d: body(d, "telescope")["joint"].pop("length"), "telescope", "joint.length", "missing"),
    (lambda d: body(d, "azimuth")["joint"].pop("effort"), "azimuth", "joint.effort", "missing"),
    (lambda d: body(d, "azimuth").pop("parent"), "azimuth", "parent", "missing field"),
    (lambda d: d.pop("gravity"), None, "gravity", "missing field"),
    (lambda d: body(d, "azimuth").update(colour="red"), "azimuth", "colour", "unknown field"),
    (
        lambda d: body(d, "azimuth")["joint"].update(length=2.0),
        "azimuth",
        "joint.length",
        "only prismatic joints",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(length=0.0),
        "telescope",
        "joint.length",
        "must be > 0",
    ),
    (
        lambda d: body(d, "azimuth")["joint"].update(velocity=-1.0),
        "azimuth",
        "joint.velocity",
        "must be > 0",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(name="alpha1"),
        "telescope",
        "joint.name",
        "duplicate joint name",
    ),
    (lambda d: body(d, "telescope").update(name="azimuth"), "azimuth", "name", "duplicate body"),
]


@pytest.mark.parametrize(("modify", "body_name", "field", "problem"), CASES)
def test_validation_error_names_file_body_and_field(tmp_path, modify, body_name, field, problem):
    expect_error(tmp_path, modify, body_name, field, problem)


def test_infinite_velocity_and_effort_limits_mean_none(tmp_path):
    def unlimited(data):
        body(data, "azimuth")["joint"].update(velocity=float("inf"), effort=float("inf"))

    _, robot = load_modified(tmp_path, unlimited)
    assert robot.velocity_limits[0] == math.inf and robot.effort_limits[0] == math.inf


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(RobotDescriptionError, match="cannot read robot description"):
        load_robot(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("bodies: [\n")
    with pytest.raises(RobotDescriptionError, match="invalid YAML"):
        load_robot(broken)
    misindented = tmp_path / "misindented.yaml"
    misindented.write_text("name: x\nbodies:\n  - name: a\n     mass: 1.0\n")
    with pytest.raises(RobotDescriptionError) as raised:
        load_robot(misindented)
    # one bounded line with the file, the problem, its line and column (PyYAML's own text
    # quotes the source line under a caret and names "<unicode string>")
    assert str(raised.value) == (
        f"{misindented}: invalid YAML: mapping values are not allowed here (line 4, column 10)"
    )
    scalar = tmp_path / "scalar.yaml"
    scalar.write_text("3\n")
    with pytest.raises(RobotDescriptionError, match="top level must be a mapping"):
        load_robot(scalar)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00name: x\n")
    with pytest.raises(RobotDescriptionError, match="binary.yaml: cannot read robot description"):
        load_robot(binary)


def test_errors_are_value_errors_and_nothing_is_returned(tmp_path):
    result = None
    with pytest.raises(ValueError):
        _, result = load_modified(tmp_path, lambda d: body(d, "telescope").update(mass=-1))
    assert result is None


def test_model_arrays_cannot_be_mutated_by_callers():
    robot = load_robot(default_robot_file())
    with pytest.raises(ValueError):
        robot.effort_limits[0] = 1.0
    q = np.array([0.1, 0.2, 0.3])
    A = robot.inertia(q)
    A[:] = 0.0  # a returned array is the caller's own: the cached kinematics is untouched
    assert robot.inertia(q)[2, 2] == pytest.approx(0.772)


def massless_telescope(data):
    body(data, "telescope").update(
        mass=0.0, inertia={"ixx": 0.0, "iyy": 0.0, "izz": 0.0}, com=[0.0, 0.0, 0.0]
    )


def test_singular_inertia_gives_a_clear_error_for_any_sequence_type(tmp_path):
    """A massless, inertia-free telescope makes A singular: forward_dynamics names the problem
    (LinAlgError) whether q is an array or a plain list (load_robot refuses such a file; the
    model built without that check still fails clearly)."""
    from rhothetaphi_model import parse_robot_description

    data = copy.deepcopy(BASE)
    massless_telescope(data)
    robot = TreeRobot(parse_robot_description(data))
    for q in ([0.1, 0.2, 0.3], np.array([0.1, 0.2, 0.3])):
        with pytest.raises(np.linalg.LinAlgError, match="not positive definite at q"):
            robot.forward_dynamics(q, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    """PyYAML (YAML 1.1) reads 1e-05 as a string; our loader reads YAML 1.2 exponent floats."""
    from rhothetaphi_model.yaml_loading import safe_load

    assert yaml.safe_load("[1e-05]") == ["1e-05"]  # why the loader exists
    values = safe_load("[1e-05, 1e5, 1.0e5, .5e3, -2E+3, 1.5, 3, abc, 1e, '1e-5', .inf]")
    assert values[:7] == [1e-05, 1e5, 1e5, 500.0, -2000.0, 1.5, 3]
    assert values[7:10] == ["abc", "1e", "1e-5"] and values[10] == math.inf
    assert all(type(v) is float for v in values[:6])

    def tiny_mass(data):
        body(data, "azimuth")["mass"] = "MASS"

    data = copy.deepcopy(BASE)
    tiny_mass(data)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data).replace("MASS", "1e-05"))
    assert "mass: 1e-05" in path.read_text()
    robot = load_robot(path)
    assert robot.description.bodies[0].mass == 1e-05


def zero_masses(data):
    for b in data["bodies"][1:]:
        b.update(mass=0.0, inertia={"ixx": 0.0, "iyy": 0.0, "izz": 0.0})


UNUSABLE = [
    # (modification, body, field, problem): descriptions that passed validation but could not
    # be simulated (overflow, A singular)
    (lambda d: body(d, "telescope").update(mass=1e308), "telescope", "mass", "must be <= 1e+06"),
    (
        lambda d: body(d, "elevation")["joint"].update(axis=[1e308, 1e308, 0.0]),
        "elevation",
        "joint.axis",
        "overflow",
    ),
    (
        lambda d: body(d, "elevation")["joint"].update(axis=[1e-200, 0.0, 0.0]),
        "elevation",
        "joint.axis",
        "zero joint axis",
    ),
    (
        lambda d: body(d, "elevation")["joint"].update(origin=[1e200, 0.0, 0.0]),
        "elevation",
        "joint.origin[0]",
        "must be <= 10000",
    ),
    (
        lambda d: body(d, "azimuth").update(com=[0.0, -1e5, 0.0]),
        "azimuth",
        "com[1]",
        "must be <= 10000",
    ),
    (
        lambda d: body(d, "elevation")["inertia"].update(ixx=1e300, izz=1e300),
        "elevation",
        "inertia.ixx",
        "must be <= 1e+09",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(length=1e300),
        "telescope",
        "joint.length",
        "must be <= 10000",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(upper=1e300),
        "telescope",
        "joint.upper",
        "must be <= 1e+06",
    ),
    (
        lambda d: body(d, "telescope")["joint"].update(effort=1e300),
        "telescope",
        "joint.effort",
        "must be <= 1e+12 in magnitude or .inf",
    ),
    (
        lambda d: d.update(gravity=[0.0, 0.0, -1e300]),
        None,
        "gravity[2]",
        "must be <= 1000 in magnitude",
    ),
    (lambda d: body(d, "telescope").update(mass=10**400), "telescope", "mass", "too large"),
    (zero_masses, "azimuth", "inertia", "singular"),
    (massless_telescope, "telescope", "mass", "singular"),
]


@pytest.mark.parametrize(("modify", "body_name", "field", "problem"), UNUSABLE)
def test_descriptions_that_cannot_be_simulated_are_refused(
    tmp_path, modify, body_name, field, problem
):
    expect_error(tmp_path, modify, body_name, field, problem)


def test_bounds_are_inclusive(tmp_path):
    from rhothetaphi_model.description import MAX_LENGTH, MAX_MASS

    load_modified(tmp_path, lambda d: body(d, "telescope").update(mass=MAX_MASS))
    load_modified(
        tmp_path, lambda d: body(d, "elevation")["joint"].update(origin=[MAX_LENGTH, 0.0, 0.0])
    )


def test_deeply_nested_and_huge_yaml_are_refused(tmp_path):
    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(RobotDescriptionError, match="deep.yaml: .*nested too deeply"):
        load_robot(deep)
    digits = tmp_path / "digits.yaml"
    digits.write_text("name: x\ngravity: [0, 0, " + "9" * 5000 + "]\nbodies: []\n")
    with pytest.raises(RobotDescriptionError, match="digits.yaml: "):
        load_robot(digits)
