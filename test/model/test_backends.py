"""The model backends (rhothetaphi_model.backends): PinocchioRobot equals the native model to
1e-9 on every example-robot-data arm the native model loads and on random trees, and
build_model's choice (auto / pinocchio / native / closed_form), with and without Pinocchio."""

import importlib.metadata
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from model_trees import random_tree
from rhothetaphi_model.backends import MODEL_BACKENDS, ModelBackendError, build_model

from rhothetaphi_model import (
    CoupledRobot,
    RhothetaphiClosedForm,
    TreeRobot,
    backends,
    default_robot_file,
    load_robot,
    pinocchio_robot,
)

needs_pin = pytest.mark.skipif(
    not pinocchio_robot.available(), reason="Pinocchio (PyPI pin) is not installed"
)
RTOL = 1e-9
ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"
)
PANDA = ROBOTS / "panda_description/urdf/panda.urdf"


def _loadable_arms():
    """Every example-robot-data URDF the native model loads (60 of 69 with 6.0.0)."""
    arms = []
    for path in sorted(ROBOTS.rglob("*.urdf")):
        try:
            load_robot(path)
        except (ValueError, np.linalg.LinAlgError):
            continue
        arms.append(path)
    return arms


ARMS = _loadable_arms()
OFFSET = np.array([0.1, -0.05, 0.2])


def assert_relative(actual, expected, what, rtol=RTOL):
    """Agreement to rtol relative to the largest entry (floor 1e-3: exact zeros)."""
    expected = np.asarray(expected)
    scale = max(float(np.abs(expected).max()), 1e-3)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale, err_msg=what)


def states(robot, seed, count=3):
    rng = np.random.default_rng(seed)
    lower = np.maximum(robot.lower_limits, -3.0)
    upper = np.minimum(robot.upper_limits, 3.0)
    for _ in range(count):
        q = rng.uniform(lower, np.maximum(upper, lower))
        yield q, rng.normal(size=robot.n) * 2, rng.normal(size=robot.n) * 5


def check_equal(native, fast, seed, names=True):
    """Every RobotModel method (and the dynamics extras) of `fast` against `native`."""
    for attr in (
        ()
        if not names
        else (
            "joint_names",
            "joint_types",
            "body_names",
            "frame_names",
            "lower_limits",
            "upper_limits",
            "effort_limits",
            "velocity_limits",
            "joint_damping",
            "joint_friction",
        )
    ):
        np.testing.assert_array_equal(getattr(fast, attr), getattr(native, attr), err_msg=attr)
    assert fast.n == native.n
    for q, qd, tau in states(native, seed):
        assert_relative(fast.inertia(q), native.inertia(q), "inertia")
        assert_relative(fast.coriolis(q, qd), native.coriolis(q, qd), "coriolis")
        assert_relative(fast.gravity(q), native.gravity(q), "gravity")
        assert_relative(
            fast.forward_dynamics(q, qd, tau), native.forward_dynamics(q, qd, tau), "aba"
        )
        assert_relative(
            fast.inverse_dynamics(q, qd, tau), native.inverse_dynamics(q, qd, tau), "rnea"
        )
        assert_relative(fast.potential_energy(q), native.potential_energy(q), "U")
        assert_relative(fast.kinetic_energy(q, qd), native.kinetic_energy(q, qd), "T")
        # every frame in one pass (the control law's path): placements and [J_v; J_w]
        rotations, origins, stacked = fast.frame_jacobians(q, tuple(native.frame_names))
        for k, frame in enumerate(native.frame_names):
            what = f"frame_jacobians {frame} at q = {q.tolist()}"
            transform = native.frame_transform(q, frame)
            assert_relative(rotations[k], transform[:3, :3], what)
            assert_relative(origins[k], transform[:3, 3], what)
            linear = native.point_jacobian(q, frame, np.zeros(3))
            assert_relative(stacked[6 * k : 6 * k + 3], linear, what)
            angular = native.frame_angular_jacobian(q, frame)
            assert_relative(stacked[6 * k + 3 : 6 * k + 6], angular, what)
        for frame in native.frame_names:  # the root, every body and every merged link
            what = f"{frame} at q = {q.tolist()}"
            assert_relative(fast.point(q, frame, OFFSET), native.point(q, frame, OFFSET), what)
            assert_relative(
                fast.point_jacobian(q, frame, OFFSET),
                native.point_jacobian(q, frame, OFFSET),
                what,
            )
            assert_relative(fast.frame_transform(q, frame), native.frame_transform(q, frame), what)
            assert_relative(fast.frame_rotation(q, frame), native.frame_rotation(q, frame), what)
            assert_relative(
                fast.frame_angular_jacobian(q, frame),
                native.frame_angular_jacobian(q, frame),
                what,
            )


@needs_pin
def test_sixty_example_robot_data_arms_load():
    assert len(ARMS) == 60


@needs_pin
@pytest.mark.parametrize("path", ARMS, ids=lambda p: p.stem)
def test_pinocchio_backend_equals_native_on_example_robot_data(path):
    native = load_robot(path)
    name, fast = build_model(native, "pinocchio")
    assert name == "pinocchio" and isinstance(fast, pinocchio_robot.PinocchioRobot)
    check_equal(native, fast, seed=len(path.stem))


# (n, seed, options): branching trees with both joint types (non-unit prismatic lengths l),
# listed shuffled (a parent after its child), parents first, a serial chain, tilted gravity
TREES = [
    (1, 10, {}),
    (5, 12, {}),
    (9, 13, {}),
    (30, 15, {}),
    (30, 16, {"serial": True}),
    (6, 17, {"prismatic_share": 1.0}),
    (7, 18, {"prismatic_share": 0.0, "gravity": (1.0, -2.0, -9.0)}),
    (12, 42, {"shuffled": False}),
]


@needs_pin
@pytest.mark.parametrize(("n", "seed", "options"), TREES)
def test_pinocchio_backend_equals_native_on_random_trees(n, seed, options):
    native = random_tree(n, seed, **options)
    check_equal(native, build_model(native, "pinocchio")[1], seed)


def coupled_panda(tmp_path, multiplier, offset):
    text = PANDA.read_text().replace(
        '<mimic joint="panda_finger_joint1"/>',
        f'<mimic joint="panda_finger_joint1" multiplier="{multiplier}" offset="{offset}"/>',
    )
    path = tmp_path / "panda_coupled.urdf"
    path.write_text(text)
    return path


@needs_pin
def test_mimic_coupling_with_multiplier_and_offset_is_exact(tmp_path):
    """q_full = G q + b with G != 1 and b != 0 (the Panda's second finger at -0.7 q + 0.01):
    the affine map (1) of pinocchio_robot.py carries both."""
    native = load_robot(coupled_panda(tmp_path, -0.7, 0.01))
    assert isinstance(native, CoupledRobot) and native.coupling_offset.any()
    fast = build_model(native, "pinocchio")[1]
    check_equal(native, fast, seed=5)
    np.testing.assert_array_equal(fast.coupling, native.coupling)


def test_the_coupled_model_resolves_each_follower_once(tmp_path):
    """CoupledRobot.followers, the one home of the mimic reduction (pinocchio_robot.py builds
    Pinocchio's mimic joints from it): each follower's tree index, its independent leader's,
    multiplier and offset, with q_full = G q + b."""
    native = load_robot(coupled_panda(tmp_path, -0.7, 0.01))
    assert native.independent_joints == tuple(range(8))
    assert native.followers == ((8, 7, -0.7, 0.01),)
    q = np.linspace(-0.5, 0.5, native.n)
    full = native.full_state(q)
    for i, leader, multiplier, offset in native.followers:
        assert full[i] == pytest.approx(multiplier * full[leader] + offset, abs=1e-15)
    np.testing.assert_array_equal(full[list(native.independent_joints)], q)


@needs_pin
def test_the_paper_arm_by_pinocchio_equals_the_closed_form():
    native = load_robot(default_robot_file())
    fast = build_model(native, "pinocchio")[1]
    check_equal(RhothetaphiClosedForm(), fast, seed=3, names=False)  # no root frame there


@needs_pin
def test_the_kinematics_cache_never_changes_a_result():
    """One pass per q; a q changed in place is computed afresh; a returned array is the
    caller's (Pinocchio's results live in its Data: each is copied)."""
    native = load_robot(PANDA)
    fast = build_model(native, "pinocchio")[1]
    q = np.full(native.n, 0.2)
    other = q.copy()
    other[2] = -0.4
    first = fast.point_jacobian(q, "panda_hand_tcp", OFFSET)
    first[:] = 1e9
    inertia = fast.inertia(q)
    inertia[:] = 1e9
    qdd = fast.forward_dynamics(q, q, q)
    qdd[:] = 1e9
    assert_relative(
        fast.point_jacobian(q, "panda_hand_tcp", OFFSET),
        native.point_jacobian(q, "panda_hand_tcp", OFFSET),
        "jacobian",
    )
    assert_relative(fast.inertia(q), native.inertia(q), "inertia")
    assert_relative(fast.forward_dynamics(q, q, q), native.forward_dynamics(q, q, q), "aba")
    point = fast.point(q, "panda_hand_tcp", OFFSET)
    q[2] = -0.4  # the same array object, another q
    assert_relative(
        fast.point(q, "panda_hand_tcp", OFFSET),
        native.point(other, "panda_hand_tcp", OFFSET),
        "point",
    )
    assert np.abs(fast.point(q, "panda_hand_tcp", OFFSET) - point).max() > 1e-3
    # square, uncoupled and identity-mapped: aba's result is copied too
    arm = load_robot(ROBOTS / "ur_description/urdf/ur5_robot.urdf")
    ur5 = build_model(arm, "pinocchio")[1]
    q = np.full(arm.n, 0.3)
    a = ur5.forward_dynamics(q, q, q)
    b = ur5.forward_dynamics(q + 0.1, q, q)
    assert not np.shares_memory(a, b) and np.abs(a - b).max() > 0
    g, h = ur5.gravity(q), ur5.gravity(q + 0.1)
    assert not np.shares_memory(g, h) and np.abs(g - h).max() > 0
    c, d = ur5.coriolis(q, q), ur5.coriolis(q + 0.1, q)
    assert not np.shares_memory(c, d) and np.abs(c - d).max() > 0


@needs_pin
def test_bad_input_gets_the_native_errors():
    native = load_robot(PANDA)
    fast = build_model(native, "pinocchio")[1]
    q = np.zeros(native.n)
    for call in (
        lambda m: m.point(q, "no_such_link", OFFSET),
        lambda m: m.frame_transform(q, "no_such_link"),
        lambda m: m.inertia(np.zeros(native.n + 1)),
        lambda m: m.forward_dynamics(q, q, np.full(native.n, np.nan)),
        lambda m: m.gravity([np.inf] + [0.0] * (native.n - 1)),
    ):
        with pytest.raises(ValueError) as expected:
            call(native)
        with pytest.raises(ValueError) as got:
            call(fast)
        assert str(got.value) == str(expected.value)


# ---- the choice ----------------------------------------------------------------------------


def test_auto_picks_closed_form_for_the_paper_arm_and_the_fastest_exact_otherwise():
    paper = load_robot(default_robot_file())
    assert build_model(paper, "auto")[0] == "closed_form"
    assert isinstance(build_model(paper, "auto")[1], RhothetaphiClosedForm)
    assert build_model(paper, "auto", closed_form=False)[0] == (
        "pinocchio" if pinocchio_robot.available() else "native"
    )
    panda = load_robot(PANDA)
    name, model = build_model(panda, "auto")
    assert name == ("pinocchio" if pinocchio_robot.available() else "native")
    assert build_model(panda, "native") == ("native", panda)
    assert build_model(RhothetaphiClosedForm(), "auto")[0] == "closed_form"


def test_auto_without_pinocchio_is_native_and_pinocchio_says_how_to_install(monkeypatch):
    monkeypatch.setattr(pinocchio_robot, "pin", None)
    panda = load_robot(PANDA)
    assert build_model(panda, "auto") == ("native", panda)
    with pytest.raises(ModelBackendError, match=r"not installed \(pip install pin"):
        build_model(panda, "pinocchio")
    with pytest.raises(ImportError, match="pip install pin"):
        pinocchio_robot.PinocchioRobot(panda.description)


@pytest.mark.parametrize(
    ("robot", "backend", "message"),
    [
        ("panda", "closed_form", "'closed_form' is the paper's RHOTHETAPHI"),
        ("panda", "fast", "unknown value 'fast' (expected one of auto, pinocchio, native, "),
        ("closed", "native", "'native' needs the robot's description"),
    ],
)
def test_refused_choices_say_why(robot, backend, message):
    robot = load_robot(PANDA) if robot == "panda" else RhothetaphiClosedForm()
    with pytest.raises(ModelBackendError, match=re.escape(message)):
        build_model(robot, backend)


def test_the_backends_are_listed_once():
    assert MODEL_BACKENDS == ("auto", "pinocchio", "native", "closed_form")
    assert backends.build_model is build_model
    assert isinstance(load_robot(default_robot_file()), TreeRobot)


@needs_pin
def test_forward_dynamics_of_couplings_by_pinocchio_mimic_joints_or_the_reduction(
    tmp_path, monkeypatch
):
    """Couplings: forward dynamics by Pinocchio's own mimic joints (crba and nle of the
    reduced tree) for the Panda's finger and Talos' gripper (6 followers of one joint, +-1, on
    two branches); where Pinocchio refuses them, by the K^T A K reduction; all equal the
    native coupled model."""
    from test_urdf import talos_gripper

    talos_native = load_robot(talos_gripper(tmp_path))
    talos = build_model(talos_native, "pinocchio")[1]
    assert talos._mimic is not None and len(talos_native.mimic_joint_names) == 6
    check_equal(talos_native, talos, seed=9)
    panda = build_model(load_robot(PANDA), "pinocchio")[1]
    assert panda._mimic is not None

    def refuse(*args):
        raise RuntimeError("refused")

    monkeypatch.setattr(pinocchio_robot.pin, "transformJointIntoMimic", refuse)
    reduced = build_model(load_robot(PANDA), "pinocchio")[1]
    assert reduced._mimic is None
    for q, qd, tau in states(panda, seed=4):
        assert_relative(
            panda.forward_dynamics(q, qd, tau), reduced.forward_dynamics(q, qd, tau), "mimic"
        )
    check_equal(load_robot(PANDA), reduced, seed=8)


def test_the_closed_form_path_never_imports_pinocchio():
    """A RHOTHETAPHI node (model_backend auto: the closed form) does not pay Pinocchio's
    import at start (seconds on a loaded machine, where the nodes' start is timed)."""
    code = (
        "import sys\n"
        "from rhothetaphi_model import default_robot_file, load_robot\n"
        "from rhothetaphi_model.backends import build_model\n"
        "assert build_model(load_robot(default_robot_file()))[0] == 'closed_form'\n"
        "print('pinocchio' in sys.modules)\n"
    )
    source = str(Path(backends.__file__).resolve().parents[1])  # src/rhothetaphi_model
    environment = {**os.environ, "PYTHONPATH": source}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, check=True
    )
    assert result.stdout.strip() == "False"
