"""Weights from natural frequencies (tuning.py) and the goal configuration's whole turns
(posture.nearest_turn), issue 16."""

import math

import numpy as np
import pytest
from rhothetaphi_control.parameters import _parse_tasks
from rhothetaphi_control.posture import nearest_turn
from rhothetaphi_control.tuning import configurations, frequency_weights, group_inverse_inertia


def _tasks(robot, definitions):
    return _parse_tasks(robot, "y_tasks", definitions)


def test_each_group_gets_the_frequency_asked_for(panda):
    """Definition: sqrt(2 alpha_g mean lambda_max(J_g A^-1 J_g^T)) = omega_g, every row of a
    group weighted alike (a point's three rows, an orientation's three, one joint)."""
    tasks = _tasks(
        panda,
        [f"point panda_hand_tcp {a}" for a in "xyz"]
        + [f"orientation panda_hand_tcp {a}" for a in "xyz"]
        + ["joint panda_joint1", "joint panda_joint7"],
    )
    omega = [8.0, 12.0, 16.0, 4.0]
    weights = np.array(frequency_weights(panda, tasks, omega))
    inverse = group_inverse_inertia(panda, tasks)
    rows = [[0, 1, 2], [3, 4, 5], [6], [7]]
    for group, w, c in zip(rows, omega, inverse, strict=True):
        assert np.all(weights[group] == weights[group[0]])
        assert math.sqrt(2.0 * weights[group[0]] * c) == pytest.approx(w, rel=1e-12)
    # the light wrist joint gets a weight in proportion to its small inertia
    assert weights[7] / 16.0 < weights[6] / 4.0


def test_a_joints_weight_is_its_mean_inverse_inertia_scaled(panda):
    """Oracle, one joint: lambda_max(J A^-1 J^T) = (A^-1)_kk, so alpha = omega^2 / (2 mean
    (A^-1)_kk), recomputed here directly from the model's inertia."""
    tasks = _tasks(panda, ["joint panda_joint2"])
    qs = configurations(panda)
    mean = np.mean([np.linalg.inv(panda.inertia(q))[1, 1] for q in qs])
    (weight,) = frequency_weights(panda, tasks, 10.0)
    assert weight == pytest.approx(100.0 / (2.0 * mean), rel=1e-12)
    assert frequency_weights(panda, tasks, 20.0)[0] == pytest.approx(4.0 * weight, rel=1e-12)


def test_nearest_turn_moves_revolute_joints_by_whole_turns_only():
    revolute = np.array([True, True, True, False])
    lower = np.array([-np.inf, -2 * np.pi, -1.0, -np.inf])
    upper = np.array([np.inf, 2 * np.pi, 1.0, np.inf])
    q = np.array([-9.946, 5.5, 0.5, 7.0])
    moved = nearest_turn(q, np.zeros(4), revolute, lower, upper)
    # a continuous joint: the angle nearest 0; a +-2 pi joint: the turn that fits the range
    # nearer 0; a joint whose range spans less than a turn and a prismatic joint: unchanged
    assert moved[0] == pytest.approx(-9.946 + 4 * np.pi)
    assert moved[1] == pytest.approx(5.5 - 2 * np.pi)
    assert moved[2] == 0.5 and moved[3] == 7.0
    assert np.all(np.abs(np.remainder(moved - q + np.pi, 2 * np.pi) - np.pi) < 1e-12)
    # never out of the range: from a reference far outside it, the nearest turn inside
    far = nearest_turn(np.array([0.0]), np.array([100.0]), np.array([True]), -7.0, 7.0)
    assert far[0] == pytest.approx(2 * np.pi)
