"""Issue 16: reach any reachable pose (goal_posture 'ik', posture.py) and a converged flag that
means arrived.  Targets: the tool pose at configurations drawn uniformly in the joint ranges
(rhothetaphi_bringup.reach, the study's core); start: the shipped initial pose; 10 s
simulated; success: 1 mm and 1e-3 rad (Pinocchio), at rest, converged, off the stops."""

import math

import numpy as np
import pytest
from conftest import PAPER
from rhothetaphi_bringup.offline import run_closed_loop
from rhothetaphi_bringup.reach import _robot, reach_targets, run_reach, tool_frame
from rhothetaphi_control.parameters import ParameterError
from rhothetaphi_control.posture import GoalPostureSolver, solve_goal_configuration
from rhothetaphi_control.tasks import pose_goal
from rhothetaphi_ros.parameter_files import packaged_config_file, read_ros_parameters

from rhothetaphi_control import Controller, ControllerParameters

SEED = 1  # the seed of the measurements in docs/CONTROL.md ("Reaching any pose")
DURATION = 10.0  # s simulated (issue 16)


def _files(robot_name):
    controller = read_ros_parameters(
        packaged_config_file(f"{robot_name}/controller.yaml"), "controller"
    )
    simulator = read_ros_parameters(
        packaged_config_file(f"{robot_name}/simulator.yaml"), "simulator"
    )
    robot = _robot("", controller["robot_description_file"])
    return controller, simulator, robot


def _failures(rows):
    return [
        (i, row["failure"], row["position_error"], row["orientation_error"], row["on_stop"])
        for i, row in enumerate(rows)
        if not row["success"]
    ]


@pytest.mark.slow
@pytest.mark.parametrize("robot_name", ["panda", "ur5"])
def test_ten_random_full_poses_are_reached_in_10_s(robot_name):
    """Today's main (shipped Panda file, prioritized, joints centred): 3 of these 10 Panda
    poses (stops on joints 2, 6; the centring keeping the flag false)."""
    controller, simulator, robot = _files(robot_name)
    targets = reach_targets(robot, 10, SEED, "pose", tool_frame(controller))
    rows = [run_reach(controller, simulator, target, DURATION) for target in targets]
    assert _failures(rows) == []
    assert max(row["time_to_1mm"] for row in rows) < 5.0


def _target_at(robot, controller, q):
    return {"q": list(q), "goal": "pose", "y_goal": pose_goal(robot, q, tool_frame(controller))}


@pytest.mark.slow
def test_a_target_with_a_joint_near_its_stop_is_reached_off_the_stop():
    """Target 13 of the seeded set: joint 5 0.022 rad from its stop at the target (main:
    joint 2 pinned on its stop, 11 mm and 0.018 rad away)."""
    controller, simulator, robot = _files("panda")
    target = reach_targets(robot, 20, SEED, "pose", tool_frame(controller))[13]
    q = np.asarray(target["q"])
    margin = np.minimum(q - robot.lower_limits, robot.upper_limits - q)
    assert margin[4] < 0.025
    row = run_reach(controller, simulator, target, DURATION)
    assert row["success"], row


@pytest.mark.slow
def test_a_near_singular_target_is_reached():
    """The arm almost stretched (joint 4 at -0.1 rad): smallest singular value of the 6 x 7
    pose Jacobian 0.049 at the target (main: 0.17 mm / 0.38 mrad off after 10 s, still
    moving, converged false)."""
    controller, simulator, robot = _files("panda")
    q = np.array([0.3, 0.4, -0.2, -0.1, 0.5, 1.2, 0.4, 0.02])
    target = _target_at(robot, controller, q)
    parameters = ControllerParameters.from_dict(robot, {**controller, "y_goal": target["y_goal"]})
    _, _, jacobian = parameters.y_tasks.errors(robot, q, parameters.y_goal)
    assert np.linalg.svd(jacobian, compute_uv=False).min() < 0.05
    row = run_reach(controller, simulator, target, DURATION)
    assert row["success"], row


def test_an_unreachable_pose_brings_the_arm_to_rest_at_the_closest_point():
    """1.2 m from the base (the Panda reaches ~0.85 m), every coordinate within its reach:
    the IK's best least-squares configuration becomes the posture; the arm comes to rest
    there and W = T + U falls throughout."""
    controller, simulator, robot = _files("panda")
    goal = [0.7, 0.5, 0.9, math.pi, 0.0, 0.0]
    params = {**controller, "y_goal": goal}
    trajectory = run_closed_loop(robot, params, simulator, 6.0)
    posture = trajectory.posture
    assert not posture.reached and "unreachable" in posture.message
    assert np.abs(trajectory.qd[-1]).max() < 1e-3  # at rest
    np.testing.assert_allclose(trajectory.q[-1], posture.q, atol=1e-3)  # at the closest point
    W = trajectory.potential + trajectory.kinetic_energy
    assert np.diff(W).max() <= 1e-9 * W[0]
    assert not trajectory.converged[-1]


def test_offline_loop_warns_of_an_unreachable_goal(tmp_path, capsys):
    from rhothetaphi_bringup.offline import main

    text = packaged_config_file("panda/controller.yaml").read_text()
    lines = [
        "    y_goal: [0.7, 0.5, 0.9, 3.14159, 0.0, 0.0]" if line.startswith("    y_goal:") else line
        for line in text.splitlines()
    ]
    params = tmp_path / "far.yaml"
    params.write_text("\n".join(lines) + "\n")
    sim = str(packaged_config_file("panda/simulator.yaml"))
    assert main(["--params", str(params), "--sim-params", sim, "--duration", "0.01"]) == 0
    err = capsys.readouterr().err
    assert "warning: goal_posture: goal unreachable within the joint limits" in err


def test_converged_means_arrived_while_the_null_space_still_moves(panda):
    """At the goal pose with a null-space velocity of 0.05 rad/s: the goal has arrived (J_y qd
    = 0), the flag is true (main: false until the null-space motion stops)."""
    controller, _, _ = _files("panda")
    q = np.array([0.5, -0.3, 0.2, -2.0, 0.1, 1.9, 0.5, 0.02])
    goal = pose_goal(panda, q, "panda_hand_tcp")
    parameters = ControllerParameters.from_dict(
        panda, {**controller, "y_goal": goal, "task_mode": "prioritized", "goal_posture": "none"}
    )
    control = Controller(panda, parameters)
    _, _, jacobian = parameters.y_tasks.errors(panda, q, parameters.y_goal)
    null = np.linalg.svd(jacobian)[2][-2:]  # J_y is 6 x 8: a 2-D null space
    qd = null.sum(axis=0)
    qd = 0.05 * qd / np.abs(qd).max()
    assert np.abs(jacobian @ qd).max() < 1e-9
    out = control.compute(q, qd)
    assert out.converged
    assert not control.compute(q, qd + jacobian.T @ np.full(6, 1e-2)).converged


@pytest.mark.parametrize("task_mode", ["weighted_sum", "prioritized"])
def test_w_never_increases_with_the_goal_posture(unlimited_robot, task_mode):
    """Z^f = q* changes only with the goal: between goal changes V is the paper's eq. (8) with
    fixed goals, and W = T + U is non-increasing as for any Z^f."""
    robot = unlimited_robot
    params = {
        **PAPER,
        "z_tasks": ["joint alpha1", "joint alpha2", "joint x3"],
        "z_goal": [0.0, 0.0, 0.6],
        "z_weights": [5.0, 5.0, 5.0],
        "goal_posture": "ik",
        "task_mode": task_mode,
        "control_rate": 1000.0,
    }
    sim = {
        "dt": 0.001,
        "integrator": "rk4",
        "initial_positions": [-1.5, 0.2, 0.5],
        "initial_velocities": [0.3, -0.2, 0.1],
    }
    trajectory = run_closed_loop(robot, params, sim, 3.0)
    assert trajectory.posture.reached
    W = trajectory.potential + trajectory.kinetic_energy
    assert np.diff(W).max() <= 1e-9 * W[0]
    assert abs(trajectory.y[-1, 0] - 0.5) < 1e-2  # on its way (prioritized: 2.4e-3 at 3 s)


def test_goal_configuration_prefers_the_current_branch_and_keeps_off_the_stops(panda):
    controller, _, _ = _files("panda")
    q_goal = np.array([0.5, -0.3, 0.2, -2.0, 0.1, 1.9, 0.5, 0.02])
    parameters = ControllerParameters.from_dict(
        panda, {**controller, "y_goal": pose_goal(panda, q_goal, "panda_hand_tcp")}
    )
    start = q_goal + np.array([0.1, -0.1, 0.1, 0.1, -0.1, 0.1, 0.1, 0.0])
    solution = solve_goal_configuration(
        panda, parameters.y_tasks, parameters.y_goal, parameters.y_weights, start
    )
    assert solution.reached and solution.starts == 1
    assert np.linalg.norm(solution.q - q_goal) < 0.5  # the branch the arm is on
    lower, upper = panda.lower_limits, panda.upper_limits
    assert np.all(solution.q[:7] >= lower[:7] + 0.02 * (upper - lower)[:7] - 1e-12)
    assert np.all(solution.q[:7] <= upper[:7] - 0.02 * (upper - lower)[:7] + 1e-12)
    assert solution.q[7] == start[7]  # the fingers move no pose: left where they are


def test_goal_posture_needs_joint_secondary_tasks(robot):
    with pytest.raises(ParameterError, match="goal_posture.*'joint <joint>' z_tasks"):
        ControllerParameters.from_dict(robot, {**PAPER, "goal_posture": "ik"}).with_updates(
            robot, {"z_tasks": ["limit_margin alpha2"], "z_goal": [0.1], "z_weights": [1.0]}
        )


def test_solver_runs_off_the_callers_thread_and_drops_superseded_requests(robot):
    parameters = ControllerParameters.from_dict(
        robot,
        {
            **PAPER,
            "z_tasks": ["joint alpha1", "joint alpha2", "joint x3"],
            "z_goal": [0.0, 0.0, 0.6],
            "z_weights": [5.0, 5.0, 5.0],
            "goal_posture": "ik",
        },
    )
    solver = GoalPostureSolver()
    solver.request(robot, parameters, [-1.5, 0.2, 0.5])
    newer = parameters.with_updates(robot, {"y_goal": [0.6]})
    solver.request(robot, newer, [-1.5, 0.2, 0.5], blocking=True)
    base, solved, solution = solver.take()
    assert base is newer and solution.reached
    assert solved.z_goal.tolist() == solution.q.tolist()
    assert solver.take() is None  # once
