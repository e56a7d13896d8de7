"""The control step's fast path against its reference (issue 17, item 4: the controller step).

Controller.compute (tasks from one kinematics pass where the model offers ``frame_jacobians``,
one Cholesky factor of A shared by the critical damping and the prioritized projection) must
give every output of Controller.compute_reference (the paper's formulation step by step:
tasks one by one, N^T formed, D by the generalised eigenproblem) to 1e-10, on random states
of several arms, every model backend, both damping modes and both task modes; and
TaskSet.errors the result of TaskSet.errors_reference for every task kind.
"""

import importlib.metadata

import numpy as np
import pytest
from rhothetaphi_control.damping import (
    critical_damping,
    critical_damping_fast,
    inertia_factor,
)
from rhothetaphi_control.prioritized import prioritized_force, prioritized_force_fast
from rhothetaphi_control.tasks import TaskSet, parse_task
from rhothetaphi_model.backends import build_model, pinocchio_available
from rhothetaphi_ros.parameter_files import packaged_config_file, read_ros_parameters

from rhothetaphi_control import Controller, ControllerParameters
from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot

RTOL = 1e-10
ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"
)
PANDA = ROBOTS / "panda_description/urdf/panda.urdf"
UR5 = ROBOTS / "ur_description/urdf/ur5_robot.urdf"
PAPER = read_ros_parameters(packaged_config_file("controller.yaml"), "controller")
PANDA_DEMO = {
    **read_ros_parameters(packaged_config_file("panda/controller.yaml"), "controller"),
    "robot_description_file": "",
    "goal_posture": "none",  # the posture's IK is the lead's (posture.py); Z^f as given
}
UR5_DEMO = {
    **read_ros_parameters(packaged_config_file("ur5/controller.yaml"), "controller"),
    "robot_description_file": "",
    "goal_posture": "none",
}
#: every task kind the fast path groups: points with and without offsets (two on one body),
#: an axis, a limit margin, a joint, an orientation on a body and one on a named frame
ALL_KINDS = {
    "y_tasks": [
        "point panda_hand_tcp x",
        "point panda_hand_tcp y",
        "point panda_hand_tcp z",
        "orientation panda_link5 x",
        "orientation panda_link5 y",
        "orientation panda_link5 z",
    ],
    "y_goal": [0.4, 0.1, 0.5, 2.0, -0.5, 1.0],
    "y_weights": [100.0, 100.0, 100.0, 10.0, 10.0, 10.0],
    "z_tasks": [
        "point panda_link4 z 0.1 -0.05 0.2",
        "point panda_link4 x 0.1 -0.05 0.2",
        "axis panda_hand_tcp y 1 2 3",
        "limit_margin panda_joint4",
        "joint panda_joint2",
        "orientation panda_hand_tcp x",
        "orientation panda_hand_tcp y",
        "orientation panda_hand_tcp z",
    ],
    "z_goal": [0.6, 0.2, 0.3, 0.5, 0.1, 3.0, 0.2, -2.0],
    "z_weights": [5.0, 5.0, 2.0, 3.0, 4.0, 1.0, 1.0, 1.0],
    "gravity_compensation": True,
}
needs_pin = pytest.mark.skipif(not pinocchio_available(), reason="Pinocchio is not installed")


def _model(name):
    """(model, base parameters) of a named case."""
    if name == "closed form":
        return RhothetaphiClosedForm(), PAPER
    if name.startswith("RHOTHETAPHI yaml"):
        backend = name.split()[-1]
        return build_model(load_robot(default_robot_file()), backend)[1], PAPER
    robot, backend = name.split()
    path, mimic = {
        "panda": (PANDA, "couple"),
        "panda-fixed": (PANDA, "fixed"),
        "panda-kinds": (PANDA, "couple"),
        "ur5": (UR5, "couple"),
    }[robot]
    parameters = {"panda-kinds": ALL_KINDS, "ur5": UR5_DEMO}.get(robot, PANDA_DEMO)
    return build_model(load_robot(path, mimic=mimic), backend)[1], parameters


CASES = ["closed form", "RHOTHETAPHI yaml native"]
CASES += ["panda native", "ur5 native", "panda-kinds native"]
PIN_CASES = ["RHOTHETAPHI yaml pinocchio", "panda pinocchio", "panda-fixed pinocchio"]
PIN_CASES += ["ur5 pinocchio", "panda-kinds pinocchio"]
MODES = [
    (task, damping)
    for task in ("weighted_sum", "prioritized")
    for damping in ("critical", "diagonal")
]
FIELDS = (
    "effort",
    "effort_potential",
    "effort_damping",
    "effort_gravity",
    "y",
    "z",
    "damping_matrix",
    "saturated",
)


def _states(robot, seed, count):
    rng = np.random.default_rng(seed)
    lower = np.maximum(robot.lower_limits, -3.0)
    upper = np.minimum(robot.upper_limits, 3.0)
    return [(rng.uniform(lower, upper), 2.0 * rng.normal(size=robot.n)) for _ in range(count)]


def assert_close(actual, expected, what, rtol=RTOL):
    expected = np.asarray(expected, dtype=float)
    scale = max(float(np.abs(expected).max(initial=0.0)), 1.0)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale, err_msg=what)


def prioritized_tolerance(controller, q):
    """RTOL, or 10 eps cond(J_y A^-1 J_y^T + delta I) where that is larger: Lambda's inverse
    amplifies the rounding of any two orders of the same products by its condition number
    (prioritized.py), so two exact formulations agree only to that near a goal singularity."""
    terms = controller._potential.evaluate(controller.robot, q, reference=True)
    jacobian = terms.jacobian_y
    if jacobian.shape[0] == 0:
        return RTOL
    operational = jacobian @ np.linalg.solve(controller.robot.inertia(q), jacobian.T)
    operational += 1e-9 * np.abs(operational).max() * np.eye(len(operational))
    return max(RTOL, 10 * np.finfo(float).eps * np.linalg.cond(operational))


def _check(name, task_mode, damping_mode, count=25):
    model, base = _model(name)
    change = {"task_mode": task_mode, "damping.mode": damping_mode}
    if damping_mode == "diagonal":
        change["damping.gains"] = [0.5] * model.n
    parameters = ControllerParameters.from_dict(model, {**base, **change})
    controller = Controller(model, parameters)
    for q, qd in _states(model, len(name) + len(task_mode), count):
        fast, reference = controller.compute(q, qd), controller.compute_reference(q, qd)
        rtol = prioritized_tolerance(controller, q) if task_mode == "prioritized" else RTOL
        for field in FIELDS:
            tolerance = rtol if field in ("effort", "effort_potential") else RTOL
            what = f"{name}: {field} (rtol {tolerance:.3g})"
            assert_close(getattr(fast, field), getattr(reference, field), what, tolerance)
        for field in ("potential", "kinetic_energy"):
            assert_close(getattr(fast, field), getattr(reference, field), f"{name}: {field}")
        assert fast.converged == reference.converged


@pytest.mark.parametrize(("task_mode", "damping_mode"), MODES)
@pytest.mark.parametrize("name", CASES)
def test_compute_equals_its_reference(name, task_mode, damping_mode):
    _check(name, task_mode, damping_mode)


@needs_pin
@pytest.mark.parametrize(("task_mode", "damping_mode"), MODES)
@pytest.mark.parametrize("name", PIN_CASES)
def test_compute_equals_its_reference_on_pinocchio(name, task_mode, damping_mode):
    _check(name, task_mode, damping_mode)


@pytest.mark.parametrize("backend", ["native", pytest.param("pinocchio", marks=needs_pin)])
def test_the_grouped_tasks_equal_the_tasks_one_by_one(backend):
    """TaskSet.errors (one frame_jacobians pass on the pinocchio backend) against
    errors_reference, every kind, with a goal, a goal as a list and no goal; and the pinocchio
    backend's grouped rows against the native model's one by one."""
    native = load_robot(PANDA)
    model = build_model(native, backend)[1]
    definitions = ALL_KINDS["y_tasks"] + ALL_KINDS["z_tasks"]
    tasks = TaskSet(tuple(parse_task(model, d) for d in definitions))
    goal = np.array(ALL_KINDS["y_goal"] + ALL_KINDS["z_goal"])
    for q, _ in _states(model, 3, 20):
        for g in (goal, goal.tolist(), None):
            expected = tasks.errors_reference(native, q, g)
            for got, want, what in zip(tasks.errors(model, q, g), expected, "vej", strict=True):
                assert_close(got, want, f"{backend} {what} goal {type(g).__name__}")
            # the grouped rows from the model's own frame_jacobians, whichever path errors takes
            grouped = tasks._plan.errors(model, q, g)
            for got, want, what in zip(grouped, expected, "vej", strict=True):
                assert_close(got, want, f"{backend} grouped {what} goal {type(g).__name__}")


def test_the_shared_factor_gives_the_reference_damping_and_projection():
    """critical_damping_fast and prioritized_force_fast from inertia_factor(A) against
    critical_damping and prioritized_force, on random SPD A and PSD K of sizes 1..9,
    singular K (null-space floor) and K = 0 (floor frequency) included."""
    rng = np.random.default_rng(4)
    for n in range(1, 10):
        for rank in (0, max(n - 3, 1), n):
            root = rng.normal(size=(n, n))
            inertia = root @ root.T + 0.1 * np.eye(n)
            jacobian = rng.normal(size=(rank, n))
            weights2 = rng.uniform(1, 50, rank)
            stiffness = jacobian.T @ np.diag(weights2) @ jacobian
            factor = inertia_factor(inertia)
            # floor_ratio 0 only with K of full rank: sqrt(lambda) of a null mode's rounding
            # (~1e-16 lambda_max) is ~1e-8 omega_max in any formulation
            ratios = (0.1, 0.05, 0.0) if rank == n else (0.1, 0.05)
            for zeta, ratio, frequency in (
                (z, r, f) for z, f in ((1.0, 0.1), (0.7, 2.0)) for r in ratios
            ):
                expected = critical_damping(inertia, stiffness, zeta, ratio, frequency)
                got = critical_damping_fast(factor, jacobian, weights2, zeta, ratio, frequency)
                assert_close(got, expected, f"D n={n} rank={rank}")
            m = min(rank, n - 1)
            force_y, force_z = rng.normal(size=n), rng.normal(size=n)
            expected = prioritized_force(force_y, force_z, jacobian[:m], inertia)
            got = prioritized_force_fast(force_y + force_z, force_z, jacobian[:m], factor)
            assert_close(got, expected, f"Q_p n={n} m={m}", 1e-9)


def test_inertia_factor_refuses_an_inertia_that_is_not_positive_definite():
    assert inertia_factor(np.diag([1.0, -1.0])) is None
    assert inertia_factor(np.zeros((2, 2))) is None
