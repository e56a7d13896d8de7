"""The reach study's measurement core (reach_core) and its command line (study reach)."""

import numpy as np
import pytest
from rhothetaphi_bringup.reach_core import (
    goal_at,
    pinocchio_errors,
    reach_row,
    sample_configuration,
    target_rng,
)
from rhothetaphi_bringup.study import ROBOTS, reach_tasks, robot_setup, summary_table
from rhothetaphi_model.description import rpy_matrix

from rhothetaphi_bringup import study


def test_a_tasks_target_depends_on_seed_and_index_only():
    a = sample_configuration(target_rng(7, 5), -np.ones(3), np.ones(3))
    b = sample_configuration(target_rng(7, 5), -np.ones(3), np.ones(3))
    c = sample_configuration(target_rng(7, 4), -np.ones(3), np.ones(3))
    d = sample_configuration(target_rng(8, 5), -np.ones(3), np.ones(3))
    assert np.array_equal(a, b) and not np.allclose(a, c) and not np.allclose(a, d)
    free = sample_configuration(target_rng(1, 0), np.array([-np.inf, 0.0]), np.array([np.inf, 1]))
    assert -np.pi <= free[0] <= np.pi and 0 <= free[1] <= 1  # a joint without limits


@pytest.mark.parametrize("name", ["panda", "ur5", "xarm7", "kinova"])
def test_goal_and_final_errors_agree_with_pinocchio(name):
    """Oracle: the goal Y^f our model computes at q_target is Pinocchio's tool-frame pose, and
    pinocchio_errors of two configurations is the distance and angle between their poses."""
    import pinocchio

    setup = robot_setup(name, "pose")
    model = pinocchio.buildModelFromUrdf(setup.urdf)
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = sample_configuration(rng, setup.sample_lower, setup.sample_upper)
        goal = goal_at(setup.robot, setup.parameters.y_tasks, q)
        qp = pinocchio.neutral(model)
        names = list(setup.robot.joint_names)
        for j in range(1, model.njoints):
            if model.names[j] in names:
                value, start = q[names.index(model.names[j])], model.joints[j].idx_q
                if model.joints[j].nq == 2:  # continuous (kinova): cos, sin
                    qp[start : start + 2] = np.cos(value), np.sin(value)
                else:
                    qp[start] = value
        pinocchio.framesForwardKinematics(model, data, qp)
        placement = data.oMf[model.getFrameId(setup.frame)]
        np.testing.assert_allclose(goal[:3], placement.translation, atol=1e-9)
        np.testing.assert_allclose(rpy_matrix(goal[3:]), placement.rotation, atol=1e-9)
        assert pinocchio_errors(setup.urdf, names, setup.frame, q, q) == (0.0, 0.0)
        other = sample_configuration(rng, setup.sample_lower, setup.sample_upper)
        distance, _ = pinocchio_errors(setup.urdf, names, setup.frame, q, other)
        other_goal = goal_at(setup.robot, setup.parameters.y_tasks, other)
        assert distance == pytest.approx(np.linalg.norm(other_goal[:3] - goal[:3]), abs=1e-9)


def test_rhothetaphi_targets_keep_the_papers_secondary_goals_and_are_reached():
    (row,) = [reach_row(task) for task in reach_tasks("rhothetaphi", "plane", 1, 4, 10.0)]
    q_target = [float(v) for v in row["q_target"].split()]
    assert q_target[1:] == [pytest.approx(np.pi / 4), 0.634]
    assert row["success"] and row["converged"] and row["failure"] == ""
    assert row["position_error"] < 1e-3 and 0 < row["time_to_1mm"] < 10
    (short,) = [reach_row(task) for task in reach_tasks("rhothetaphi", "plane", 1, 4, 0.1)]
    assert not short["success"] and short["failure"] == "slow"  # still moving at 0.1 s


def test_position_goals_drop_the_orientation_rows():
    setup = robot_setup("panda", "position")
    assert [t.kind for t in setup.parameters.y_tasks.tasks] == ["point"] * 3
    assert len(setup.parameters.y_weights) == 3


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--robot", "ur10"], "--robot 'ur10': expected one of panda, ur5"),
        (["--robot", "rhothetaphi", "--goal", "pose"], "rhothetaphi takes plane goals"),
        (["--robot", "panda", "--goal", "plane"], "panda takes pose or position goals"),
        (["--robot", "panda", "--targets", "0"], "--targets must be >= 1"),
        (["--robot", "panda", "--serial", "--workers", "2"], "--serial runs without Dask"),
    ],
)
def test_bad_input_is_refused_before_any_run(argv, message, tmp_path, capsys):
    args = ["reach", "--targets", "3", *argv, "--out", str(tmp_path / "o.csv")]
    assert study.main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o.csv").exists()


def test_a_bad_params_file_is_named(tmp_path, capsys):
    params = tmp_path / "bad.yaml"
    params.write_text("controller:\n  ros__parameters:\n    y_weights: [1.0, -1.0]\n")
    out = tmp_path / "o.csv"
    assert (
        study.main(
            [
                "reach",
                "--robot",
                "ur5",
                "--targets",
                "2",
                "--params",
                str(params),
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert str(params) in capsys.readouterr().err
    assert not out.exists()


def test_summary_table_counts_and_times():
    def row(i, success, time, failure, position):
        return {
            "robot": "panda",
            "goal": "pose",
            "duration": "10.0",
            "success": "true" if success else "false",
            "time_to_1mm": time,
            "failure": failure,
            "position_error": position,
            "orientation_error": "1e-4",
            "index": str(i),
        }

    rows = [row(i, True, str(float(i + 1)), "", "1e-5") for i in range(8)]
    rows += [row(8, False, "", "stop", "0.02"), row(9, False, "", "slow", "0.002")]
    table = summary_table(rows)
    line = table.splitlines()[2]
    assert "| panda | pose | 10 | 10.0 | 80.0 % (8) | 4.50 / 7.65 |" in line
    assert "2.00e-02" in line and "slow 1, stop 1" in line
    assert "TRAC-IK 99.7 %" in table and "Beeson and B. Ames" in table
    assert set(ROBOTS) == {"panda", "ur5", "xarm7", "xarm7_friction", "kinova", "rhothetaphi"}


def test_an_unreachable_scheduler_is_one_clear_error(tmp_path, capsys):
    out = tmp_path / "o.csv"
    argv = ["reach", "--robot", "rhothetaphi", "--targets", "2", "--out", str(out)]
    assert study.main([*argv, "--scheduler", "tcp://127.0.0.1:9", "--quiet"]) == 2
    assert "--scheduler tcp://127.0.0.1:9: cannot connect" in capsys.readouterr().err


def test_a_run_that_ends_once_converged_is_the_full_runs_prefix():
    """run_closed_loop(converged_for): the samples are the full run's up to the first instant
    from which converged (and the arm at rest) has held for converged_for; the full run stays
    converged after it (W = T + U non-increasing), so the row's verdict is the same."""
    from rhothetaphi_bringup.offline import run_closed_loop

    setup = robot_setup("rhothetaphi", "plane")
    goal = goal_at(setup.robot, setup.parameters.y_tasks, np.array([-1.0, np.pi / 4, 0.634]))
    parameters = setup.parameters.with_updates(setup.model[1], {"y_goal": goal.tolist()})
    args = (setup.robot, parameters, setup.simulator, 10.0)
    full = run_closed_loop(*args, model=setup.model)
    early = run_closed_loop(*args, converged_for=1.0, model=setup.model)
    end = len(early.t)
    assert end < len(full.t) / 2  # it did end early
    for name in ("t", "q", "qd", "effort", "y", "potential", "converged"):
        assert np.array_equal(getattr(early, name), getattr(full, name)[:end]), name
    held = round(1.0 / early.control_period)
    assert early.converged[-held - 1 :].all() and not early.converged[: end - held - 1].all()
    assert full.converged[end:].all()
    assert np.abs(full.y[-1] - early.y[-1]).max() < parameters.convergence_tolerance
    with pytest.raises(ValueError, match="converged_for"):
        run_closed_loop(*args, converged_for=float("nan"), model=setup.model)


@pytest.mark.slow
@pytest.mark.parametrize(
    "robot, index",
    [
        # on 2115faf (prioritized, joints centred, weights 1/4 of the Panda's) 1.5 mm / 3.6e-3
        # rad away at 10 s, slow; with the goal posture but uniform weights a local minimum
        # 4.6 cm / 0.98 rad away: joint 4 (continuous) sent to -9.95 rad, the long way round
        ("kinova", 0),
        # on 2115faf 26 cm / 0.67 rad away at 10 s, still moving: every weight halved 4x for
        # the light wrist (1e-4 kg m^2), so the shoulder crawled
        ("xarm7", 0),
    ],
)
def test_the_generated_arms_reach_the_poses_they_missed(robot, index):
    row = reach_row(reach_tasks(robot, "pose", index + 1, 1, 10.0)[index])
    assert row["success"] and row["failure"] == "", row
    assert row["position_error"] < 1e-3 and row["orientation_error"] < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize(
    "index, joint, gap",
    [
        # joint 7 0.054 rad from its stop at the target: with the 2 % margin no start, and the
        # 3 best misses without it, reached any branch (before EXTRA_RESTARTS: 5.2 cm away)
        (82, 6, 0.054),
        # joint 6 0.0082 rad from its stop: the bound 0 put q* on the stop and the arm rested
        # pressed on it, the pose reached (before the 0.1 % margin: failure "stop")
        (79, 5, 0.0082),
    ],
)
def test_a_panda_target_near_a_stop_is_reached_off_the_stop(index, joint, gap):
    row = reach_row(reach_tasks("panda", "pose", index + 1, 2026, 10.0)[index])
    setup = robot_setup("panda", "pose")
    q_target = np.array([float(v) for v in row["q_target"].split()])
    lower, upper = setup.robot.lower_limits, setup.robot.upper_limits
    assert min(q_target[joint] - lower[joint], upper[joint] - q_target[joint]) < gap + 1e-3
    assert row["success"] and row["failure"] == "", row
