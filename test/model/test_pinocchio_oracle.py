"""TreeRobot against Pinocchio (test-only oracle) and against the RHOTHETAPHI closed form."""

import numpy as np
import pytest
from model_trees import PinocchioTwin, random_tree

from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot

RTOL = 1e-9
# (n, seed, options): branching trees mixing both joint types up to 30 bodies, a serial chain,
# an all-prismatic and an all-revolute tree.
TREES = [
    (1, 10, {}),
    (2, 11, {}),
    (5, 12, {}),
    (9, 13, {}),
    (16, 14, {}),
    (30, 15, {}),
    (30, 16, {"serial": True}),
    (6, 17, {"prismatic_share": 1.0}),
    (7, 18, {"prismatic_share": 0.0, "gravity": (1.0, -2.0, -9.0)}),
]


def assert_relative(actual, expected, rtol=RTOL):
    """Agreement to rtol relative to the largest entry (floor 1e-3: exact zeros, n = 1)."""
    scale = max(float(np.abs(expected).max()), 1e-3)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


def states(n, seed, count=3):
    rng = np.random.default_rng(1000 + seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2, rng.normal(size=n) * 5


def check_against_pinocchio(robot, twin, q, qd, x):
    assert_relative(robot.inertia(q), twin.inertia(q))
    assert_relative(robot.coriolis(q, qd), twin.coriolis(q, qd))
    assert_relative(robot.gravity(q), twin.gravity(q))
    assert_relative(robot.forward_dynamics(q, qd, x), twin.forward_dynamics(q, qd, x))
    assert_relative(robot.inverse_dynamics(q, qd, x), twin.rnea(q, qd, x))


@pytest.mark.parametrize(("n", "seed", "options"), TREES)
def test_random_tree_matches_pinocchio(n, seed, options):
    robot = random_tree(n, seed, **options)
    twin = PinocchioTwin(robot)
    assert n <= 2 or robot.ancestors.sum() > n  # some coupling
    if not options.get("serial") and n >= 5:
        assert (robot.ancestors.sum(axis=1) == 1).sum() >= 2  # branching: several leaves
    for q, qd, x in states(n, seed):
        check_against_pinocchio(robot, twin, q, qd, x)
        for i in (0, n - 1):
            placement = twin.body_placement(q, i)
            offset = np.array([0.1, -0.2, 0.3])
            expected = placement.rotation @ offset + placement.translation
            assert_relative(robot.point(q, i, offset), expected)


@pytest.mark.parametrize(("n", "seed"), [(5, 41), (12, 42), (30, 43)])
def test_parents_first_branching_tree_matches_pinocchio(n, seed):
    robot = random_tree(n, seed, shuffled=False)
    assert (np.triu(robot.ancestors) == robot.ancestors).all()  # listed parents first
    assert (robot.ancestors.sum(axis=1) == 1).sum() >= 2  # branching
    twin = PinocchioTwin(robot)
    for q, qd, x in states(n, seed):
        check_against_pinocchio(robot, twin, q, qd, x)


def test_prismatic_normalisation_is_the_coordinate_scaling():
    robot = random_tree(6, 17, prismatic_share=1.0)
    assert np.all(robot.lengths != 1.0)
    twin = PinocchioTwin(robot)
    q = np.full(6, 0.3)
    # A_ours = D A_pin D with D = diag(l): the generalised coordinate is q = d / l
    A_pin_order = twin.inertia(q) / np.outer(robot.lengths, robot.lengths)
    assert not np.allclose(A_pin_order, robot.inertia(q))
    assert_relative(robot.inertia(q), twin.inertia(q))


def test_rhothetaphi_generic_and_closed_form_match_pinocchio():
    robot = load_robot(default_robot_file())
    twin = PinocchioTwin(robot)
    closed_form = RhothetaphiClosedForm()
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform([-np.pi, -np.pi, 0.0], [np.pi, np.pi, 1.268])
        qd, x = rng.normal(size=3) * 2, rng.normal(size=3) * 10
        check_against_pinocchio(robot, twin, q, qd, x)
        check_against_pinocchio(closed_form, twin, q, qd, x)


def test_generic_equals_closed_form_to_1e12():
    robot = load_robot(default_robot_file())
    closed_form = RhothetaphiClosedForm()
    rng = np.random.default_rng(8)
    offset = np.array([0.05, 0.29, -0.1])
    for _ in range(25):
        q = rng.uniform([-np.pi, -np.pi, 0.0], [np.pi, np.pi, 1.268])
        qd, x = rng.normal(size=3) * 2, rng.normal(size=3) * 10
        pairs = [
            (robot.inertia(q), closed_form.inertia(q)),
            (robot.christoffel(q), closed_form.christoffel(q)),
            (robot.coriolis(q, qd), closed_form.coriolis(q, qd)),
            (robot.gravity(q), closed_form.gravity(q)),
            (robot.forward_dynamics(q, qd, x), closed_form.forward_dynamics(q, qd, x)),
            (robot.inverse_dynamics(q, qd, x), closed_form.inverse_dynamics(q, qd, x)),
            (robot.kinetic_energy(q, qd), closed_form.kinetic_energy(q, qd)),
            (robot.potential_energy(q), closed_form.potential_energy(q)),
        ]
        for body in closed_form.body_names:
            pairs.append((robot.point(q, body, offset), closed_form.point(q, body, offset)))
            pairs.append(
                (robot.point_jacobian(q, body, offset), closed_form.point_jacobian(q, body, offset))
            )
        for generic, closed in pairs:
            np.testing.assert_allclose(generic, closed, rtol=1e-12, atol=1e-12)
