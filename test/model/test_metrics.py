"""Transient metrics of vector goals: measured as vectors (settling on the distance, overshoot
along the line from start to goal), the issue-12 case where per-coordinate overshoot said 76 %."""

import numpy as np
import pytest
from rhothetaphi_model.metrics import overshoot_percent, transient_metrics, vector_metrics


def _straight_run():
    """A 3-D point running straight to its goal (first order, tau = 0.5 s), plus a tiny
    sideways wobble in z, whose initial error is only 1e-4 m."""
    t = np.arange(0, 6.0, 0.002)
    e0 = np.array([0.3, -0.2, 1e-4])
    error = np.outer(np.exp(-t / 0.5), e0)
    error[:, 2] += -1.76e-4 * np.sin(2 * t) * np.exp(-t)  # past the goal in z by ~76 %
    goal = np.array([0.4, 0.1, 0.5])
    return t, goal + error, goal


def test_per_coordinate_overshoot_exaggerates_a_tiny_step():
    t, values, goal = _straight_run()
    error = values - goal
    assert overshoot_percent(error[:, 2]) > 50  # what the per-coordinate metric reported
    measured = vector_metrics(t, error)
    assert measured["overshoot_percent"] < 0.1  # straight at the goal, never past it
    distance = np.linalg.norm(error, axis=1)
    limit = 0.02 * distance[0]
    assert measured["settling_time"] == pytest.approx(t[np.flatnonzero(distance > limit)[-1] + 1])


def test_transient_metrics_groups_vector_rows():
    t, values, goal = _straight_run()
    effort = np.zeros((len(t), 2))
    names = ["y_1", "y_2", "y_3"]
    alone = transient_metrics(t, values, goal, effort, 0.002, names)
    grouped = transient_metrics(t, values, goal, effort, 0.002, names, [[0, 1, 2]])
    assert set(alone["per_variable"]) == set(names)
    assert alone["overshoot_percent"] > 50
    assert list(grouped["per_variable"]) == ["y_1,y_2,y_3"]
    assert grouped["overshoot_percent"] < 0.1


def test_vector_overshoot_is_the_distance_past_the_goal_along_the_line():
    """Going 10 % of the step past the goal (along the line) is 10 %; a sideways miss of the
    same size is settling, not overshoot; one coordinate reduces to overshoot_percent."""
    t = np.linspace(0, 1, 101)
    e0 = np.array([1.0, 1.0]) / np.sqrt(2)
    s = np.concatenate([np.linspace(1, -0.1, 51), np.linspace(-0.1, 0, 50)])
    assert vector_metrics(t, np.outer(s, e0))["overshoot_percent"] == pytest.approx(10.0)
    sideways = np.outer(np.maximum(s, 0), e0) + np.outer(0.1 * np.sin(np.pi * t), [1, -1])
    assert vector_metrics(t, sideways)["overshoot_percent"] == pytest.approx(0.0)
    scalar = s * 0.3
    assert vector_metrics(t, scalar[:, None])["overshoot_percent"] == pytest.approx(
        overshoot_percent(scalar)
    )
    assert vector_metrics(t, np.zeros((101, 3))) is None
