"""Pose goals: the axis and orientation task kinds (Jacobians, parsing, V) and the Panda
reaching a pose in both task modes (offline closed loop)."""

import math

import numpy as np
import pytest
from rhothetaphi_bringup.offline import run_closed_loop, summarize
from rhothetaphi_control.potential import Potential
from rhothetaphi_control.tasks import (
    TaskSet,
    parse_task,
    pose_goal,
    pose_task_definitions,
    task_groups,
)
from rhothetaphi_model.rotations import matrix_rpy, rpy_matrix
from scipy.spatial.transform import Rotation

from rhothetaphi_control import ControllerParameters, ParameterError
from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot

TCP = "panda_hand_tcp"
POSE_TASKS = pose_task_definitions(TCP)


def _random_q(robot, rng, spread=1.0):
    lower = np.maximum(robot.lower_limits, -3.0)
    upper = np.minimum(robot.upper_limits, 3.0)
    middle = (lower + upper) / 2
    return middle + spread * (upper - lower) * (rng.random(robot.n) - 0.5)


def _pose_tasks(robot, frame):
    definitions = [f"orientation {frame} {a}" for a in "xyz"]
    definitions += [f"axis {frame} {a} 1 2 3" for a in "xyz"] + [f"axis {frame} z"]
    return TaskSet(tuple(parse_task(robot, d) for d in definitions))


@pytest.mark.parametrize(
    ("which", "frame"),
    [
        ("panda", TCP),
        ("panda", "panda_link3"),
        ("tree", "telescope"),
        ("tree", "azimuth"),
        ("closed_form", "telescope"),
        ("closed_form", "elevation"),
    ],
)
def test_pose_task_jacobians_equal_finite_differences(which, frame, panda):
    """d(task error)/dq by central differences, random q and random goal orientations."""
    robot = {
        "panda": panda,
        "tree": load_robot(default_robot_file()),
        "closed_form": RhothetaphiClosedForm(),
    }[which]
    tasks = _pose_tasks(robot, frame)
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(10):
        q = _random_q(robot, rng)
        goal = np.concatenate([rng.uniform(-2.5, 2.5, 3), np.zeros(4)])
        _, error, jacobian = tasks.errors(robot, q, goal)
        assert np.linalg.norm(error[:3]) < math.pi - 1e-3  # away from the cut locus
        numeric = np.empty_like(jacobian)
        for j in range(robot.n):
            dq = np.zeros(robot.n)
            dq[j] = h
            plus, minus = tasks.errors(robot, q + dq, goal)[1], tasks.errors(robot, q - dq, goal)[1]
            numeric[:, j] = (plus - minus) / (2 * h)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-8)


def test_orientation_error_is_the_rotation_from_the_goal(panda):
    """e = log(R_f^T R) with R_f from (roll, pitch, yaw); values Y^f + e; zero at the goal,
    also for the tool pointing down (roll = pi, on the rpy wrap)."""
    tasks = TaskSet(tuple(parse_task(panda, d) for d in POSE_TASKS[3:]))
    rng = np.random.default_rng(12)
    q = _random_q(panda, rng)
    rotation = panda.frame_rotation(q, TCP)
    goal = np.array([0.3, -0.4, 1.2])
    values, error, _ = tasks.errors(panda, q, goal)
    expected = Rotation.from_matrix(rpy_matrix(goal).T @ rotation).as_rotvec()
    np.testing.assert_allclose(error, expected, atol=1e-12)
    np.testing.assert_allclose(values, goal + expected, atol=1e-15)
    down = panda.frame_rotation(np.array([0, 0, 0, -2.0, 0, 2.0, 0.785, 0.02]), TCP)
    rpy = matrix_rpy(down)
    assert abs(abs(rpy[0]) - math.pi) < 0.05  # the tool points down: roll near +-pi
    values, error, jacobian = tasks.errors(
        panda, np.array([0, 0, 0, -2.0, 0, 2.0, 0.785, 0.02]), rpy
    )
    assert np.abs(error).max() < 1e-12 and np.isfinite(jacobian).all()


def test_pose_goal_is_met_where_it_was_taken(panda):
    q = _random_q(panda, np.random.default_rng(15))
    tasks = TaskSet(tuple(parse_task(panda, d) for d in POSE_TASKS))
    _, error, _ = tasks.errors(panda, q, np.array(pose_goal(panda, q, TCP)))
    assert np.abs(error).max() < 1e-14


def test_orientation_potential_is_alpha_theta_squared(panda):
    """Equal weights alpha: V = alpha theta^2 (theta the angle from R_f to R) and Q_p = -2
    alpha J_w^T R e: the force pulls about the error axis (Jr^-T e = e)."""
    p = ControllerParameters.from_dict(
        panda,
        {
            "y_tasks": POSE_TASKS[3:],
            "y_goal": [0.1, 0.2, 0.3],
            "y_weights": [7.0, 7.0, 7.0],
            "z_tasks": [],
            "z_goal": [],
            "z_weights": [],
        },
    )
    q = _random_q(panda, np.random.default_rng(13))
    terms = Potential.from_parameters(p).evaluate(panda, q)
    rotation = panda.frame_rotation(q, TCP)
    e = Rotation.from_matrix(rpy_matrix([0.1, 0.2, 0.3]).T @ rotation).as_rotvec()
    assert terms.potential == pytest.approx(7.0 * float(e @ e), rel=1e-12)
    expected = -2 * 7.0 * panda.frame_angular_jacobian(q, TCP).T @ (rotation @ e)
    np.testing.assert_allclose(terms.force, expected, atol=1e-10)


def test_axis_task_aligns_a_frame_axis_with_a_base_direction(panda):
    """(R u)_x,y,z with u = normalised vector; V = alpha |R u - d|^2 = 2 alpha (1 - cos)."""
    q = _random_q(panda, np.random.default_rng(14))
    rotation = panda.frame_rotation(q, TCP)
    tasks = TaskSet(tuple(parse_task(panda, f"axis {TCP} {a} 0 0 2") for a in "xyz"))
    values, _ = tasks.evaluate(panda, q)
    np.testing.assert_allclose(values, rotation[:, 2], atol=1e-15)
    assert tasks.tasks[0].describe() == f"axis {TCP} x 0.0 0.0 1.0"
    assert tasks.tasks[0].reach == (-1.0, 1.0)
    p = ControllerParameters.from_dict(
        panda,
        {
            "y_tasks": [f"axis {TCP} {a}" for a in "xyz"],
            "y_goal": [0.0, 0.0, -1.0],
            "y_weights": [3.0] * 3,
            "z_tasks": [],
            "z_goal": [],
            "z_weights": [],
        },
    )
    terms = Potential.from_parameters(p).evaluate(panda, q)
    assert terms.potential == pytest.approx(2 * 3.0 * (1 + rotation[2, 2]), rel=1e-12)


BAD_TASKS = [
    (["orientation panda_hand_tcp y"], "entry 0: 'orientation panda_hand_tcp y' must follow"),
    (
        ["orientation panda_hand_tcp x", "orientation panda_hand_tcp y"],
        "entry 2: expected 'orientation panda_hand_tcp z', found the end",
    ),
    (
        ["orientation panda_hand_tcp x", "point panda_hand_tcp x", "orientation panda_hand_tcp y"],
        "entry 1: expected 'orientation panda_hand_tcp y', found 'point panda_hand_tcp x 0.0",
    ),
    (["orientation wrist x"], "entry 0: 'orientation wrist x': unknown frame 'wrist'"),
    (["orientation panda_hand_tcp roll"], "axis must be x, y or z, not 'roll'"),
    (["orientation panda_hand_tcp x 1 0 0"], "expected 'orientation <frame> <x|y|z>'"),
    (["axis panda_hand_tcp x 0 0 0"], "vector must be finite and not zero"),
    (["axis panda_hand_tcp x 0 a 0"], "vector must be three numbers"),
    (["axis panda_hand_tcp x 0 nan 0"], "vector must be finite"),
    (["axis panda_hand_tcp"], "expected 'axis <frame> <x|y|z> \\[ux uy uz\\]'"),
    (["axis wrist z"], "unknown frame 'wrist'"),
]


@pytest.mark.parametrize(("tasks", "message"), BAD_TASKS)
def test_bad_pose_task_names_the_parameter_and_entry(panda, tasks, message):
    for name in ("y_tasks", "z_tasks"):
        other = "z_tasks" if name == "y_tasks" else "y_tasks"
        params = {
            name: tasks,
            f"{name[0]}_goal": [0.0] * len(tasks),
            f"{name[0]}_weights": [1.0] * len(tasks),
            other: ["joint panda_joint1"],
            f"{other[0]}_goal": [0.0],
            f"{other[0]}_weights": [1.0],
        }
        with pytest.raises(ParameterError, match=message) as raised:
            ControllerParameters.from_dict(panda, params)
        assert raised.value.parameter == name


def test_pose_goal_outside_reach_names_the_entry(panda):
    params = {
        "y_tasks": POSE_TASKS,
        "y_goal": [0.4, 0.0, 0.5, 90.0, 0.0, 0.0],  # roll in degrees by mistake
        "y_weights": [1.0] * 6,
        "z_tasks": [],
        "z_goal": [],
        "z_weights": [],
    }
    with pytest.raises(
        ParameterError,
        match="entry 3 = 90.0 is outside the reach of task 'orientation panda_hand_tcp x'",
    ) as raised:
        ControllerParameters.from_dict(panda, params)
    assert raised.value.parameter == "y_goal"
    params["y_tasks"] = [f"axis {TCP} {a}" for a in "xyz"] + POSE_TASKS[3:]
    params["y_goal"] = [0.0, 0.0, -1.5, 0.0, 0.0, 0.0]
    with pytest.raises(ParameterError, match="entry 2 = -1.5 is outside the reach"):
        ControllerParameters.from_dict(panda, params)


def test_task_groups_gather_vectors(panda):
    tasks = [parse_task(panda, d) for d in POSE_TASKS + ["joint panda_joint1", f"axis {TCP} x"]]
    tasks.insert(1, parse_task(panda, "point panda_link3 x"))
    assert task_groups(tasks) == [[0, 2, 3], [1], [4, 5, 6], [7], [8]]


def test_point_reach_samples_in_one_batch(panda):
    """The x, y and z tasks of a point share one batched sampling of the joint box: only the
    optimiser calls point (today's main called it for every sample, 8609 per coordinate on
    the Panda, 0.8-8 s per start)."""

    class Counting:
        def __init__(self, robot):
            self.robot, self.calls = robot, 0

        def __getattr__(self, name):
            return getattr(self.robot, name)

        def point(self, *args):
            self.calls += 1
            return self.robot.point(*args)

    robot = Counting(panda)
    reaches = [parse_task(robot, f"point {TCP} {a} 0 0 0.01").reach for a in "xyz"]
    assert robot.calls < 2000  # today's main: 3 x 8609 samples + the optimiser's calls
    for axis, (lower, upper) in enumerate(reaches):
        assert lower < -0.4 and upper > 0.9 if axis < 2 else upper > 1.2


PANDA_SIM = {"dt": 0.002, "integrator": "rk4"}


def _pose_run(panda, mode, secondary, weight, seed, duration):
    """Goal: the TCP pose of a random configuration (reachable); start: another one."""
    rng = np.random.default_rng(seed)
    goal_q, start = _random_q(panda, rng, 0.35), _random_q(panda, rng, 0.35)
    goal = pose_goal(panda, goal_q, TCP)
    lower, upper = np.asarray(panda.lower_limits), np.asarray(panda.upper_limits)
    if secondary == "centre":
        z_tasks = [f"joint {j}" for j in panda.joint_names]
        z_goal = ((lower + upper) / 2).tolist()
    else:
        z_tasks = [f"limit_margin {j}" for j in panda.joint_names[:7]]
        z_tasks.append("joint panda_finger_joint1")
        z_goal = ((upper - lower)[:7] / 4).tolist() + [0.02]
    params = {
        "y_tasks": POSE_TASKS,
        "y_goal": goal,
        "y_weights": [200.0] * 3 + [20.0] * 3,  # J/m^2, J/rad^2
        "z_tasks": z_tasks,
        "z_goal": z_goal,
        "z_weights": [weight] * len(z_tasks),
        "task_mode": mode,
    }
    sim = {**PANDA_SIM, "initial_positions": start.tolist(), "initial_velocities": [0.0] * 8}
    parameters = ControllerParameters.from_dict(panda, params)
    trajectory = run_closed_loop(panda, parameters, sim, duration)
    error = trajectory.y[-1] - np.array(goal)
    summary = summarize(trajectory, parameters, panda)
    return summary, trajectory, float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))


@pytest.mark.parametrize(("secondary", "seed"), [("centre", 1), ("centre", 2), ("margin", 3)])
def test_panda_prioritized_reaches_a_pose_exactly(panda, secondary, seed):
    summary, trajectory, position, angle = _pose_run(
        panda, "prioritized", secondary, 1.0, seed, 12.0
    )
    assert position < 1e-5 and angle < 1e-5, (position, angle)
    # joint centring settles; the limit margins still drift in the null space (slowly: the
    # floor damping), which moves no pose
    assert np.abs(trajectory.qd[-1]).max() < (1e-3 if secondary == "centre" else 0.1)


def test_panda_weighted_sum_comes_near_the_pose(panda):
    """The paper's weighted sum: the secondary (centring, beta = 0.1) pulls the pose off its
    goal by millimetres; the arm comes to rest there."""
    summary, trajectory, position, angle = _pose_run(panda, "weighted_sum", "centre", 0.1, 1, 12.0)
    assert position < 1e-2 and angle < 2e-2, (position, angle)
    assert np.abs(trajectory.qd[-1]).max() < 1e-2
    # the summary measures the position and the orientation as vectors (metrics.py)
    assert {"y_1,y_2,y_3", "y_4,y_5,y_6", "z_1"} <= set(summary["per_variable"])


def test_offline_cli_runs_a_pose_goal_from_ros_parameter_files(tmp_path, capsys, panda):
    """A Panda pose goal as a ROS user writes it (YAML string arrays, rpy goal), through the
    offline command; the summary measures the position and the orientation as vectors."""
    import json

    import yaml
    from conftest import PANDA_URDF
    from rhothetaphi_bringup.offline import main

    middle = (np.asarray(panda.lower_limits) + np.asarray(panda.upper_limits)) / 2
    goal_q = middle + np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.2, 0.3, 0.0])
    controller = {
        "y_tasks": POSE_TASKS,
        "y_goal": pose_goal(panda, goal_q, TCP),
        "y_weights": [200.0] * 3 + [20.0] * 3,
        "z_tasks": [f"joint {j}" for j in panda.joint_names],
        "z_goal": middle.tolist(),
        "z_weights": [1.0] * 8,
        "task_mode": "prioritized",
    }
    simulator = {"dt": 0.002, "initial_positions": middle.tolist()}
    files = []
    for node, params in (("controller", controller), ("simulator", simulator)):
        path = tmp_path / f"{node}.yaml"
        path.write_text(yaml.safe_dump({node: {"ros__parameters": params}}))
        files.append(str(path))
    code = main(
        ["--robot", str(PANDA_URDF), "--params", files[0], "--sim-params", files[1]]
        + ["--duration", "8"]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert np.abs(summary["y_error"]).max() < 1e-4
    assert {"y_1,y_2,y_3", "y_4,y_5,y_6"} <= set(summary["per_variable"])
