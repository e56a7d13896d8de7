"""Joint damping and Coulomb friction (URDF <dynamics>) in integrate_step: the implicit
velocity step of rhothetaphi_model.joint_dynamics, against closed-form single-joint motion."""

import importlib.metadata
import math

import numpy as np
import pytest
from rhothetaphi_model.integration import INTEGRATORS, integrate_step
from rhothetaphi_model.joint_dynamics import JointDynamics

from rhothetaphi_model import RhothetaphiClosedForm, load_robot, robot_from_urdf

XARM7 = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/xarm_description/urdf/xarm7.urdf"
)
DT = 1e-3


def wheel(damping=0.0, friction=0.0, effort=100.0):
    """One revolute joint about the vertical axis (gravity does no work on it): I = izz + m r^2."""
    dynamics = f'<dynamics damping="{damping}" friction="{friction}"/>'
    text = f"""<robot name="wheel">
  <link name="base"/>
  <link name="disc">
    <inertial><origin xyz="0.1 0 0"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="disc"/><axis xyz="0 0 1"/>
    <limit effort="{effort}" velocity="100"/>{dynamics}
  </joint>
</robot>"""
    return robot_from_urdf(text, source="wheel.urdf")


def run(robot, steps, tau, qd0=0.0, method="rk4", joint_dynamics=True):
    dynamics = JointDynamics.of(robot) if joint_dynamics else None
    q, qd = np.zeros(1), np.array([qd0])
    qs, qds = [], []
    for _ in range(steps):
        q, qd = integrate_step(robot, q, qd, [tau], DT, method, joint_dynamics=dynamics)
        qs.append(q[0])
        qds.append(qd[0])
    return np.array(qs), np.array(qds)


def inertia(robot):
    value = robot.inertia(np.zeros(1))[0, 0]
    assert value == pytest.approx(0.03 + 2.0 * 0.1**2)
    return value


@pytest.mark.parametrize("method", INTEGRATORS)
def test_free_decay_follows_the_exponential_to_the_implicit_steps_accuracy(method):
    d = 0.1
    robot = wheel(damping=d)
    rate = d / inertia(robot)  # 1/s
    steps = 2000
    _, qd = run(robot, steps, 0.0, qd0=2.0, method=method)
    k = np.arange(1, steps + 1)
    # the discrete solution of the implicit damping step, to rounding
    np.testing.assert_allclose(qd, 2.0 * (1.0 + DT * rate) ** -k.astype(float), rtol=1e-11)
    # and the continuous one, exp(-d t / I), to the step's first-order error k (dt d/I)^2 / 2
    exact = 2.0 * np.exp(-rate * k * DT)
    bound = k * (DT * rate) ** 2 / 2 * 1.05 + 1e-12
    assert (np.abs(qd / exact - 1.0) <= bound).all()
    assert qd[-1] == pytest.approx(2.0 * math.exp(-rate * steps * DT), rel=4.5e-3)


def test_terminal_velocity_is_exactly_tau_over_d():
    robot = wheel(damping=2.0)
    _, qd = run(robot, 4000, 1.0)
    assert qd[-1] == pytest.approx(0.5, rel=1e-12)


def test_torque_below_friction_leaves_the_joint_exactly_at_rest():
    robot = wheel(friction=1.5)
    for tau in (1.4, -1.4, 0.0, 1.5):
        q, qd = run(robot, 500, tau)
        assert (qd == 0.0).all() and (q == 0.0).all(), tau  # no creep, no chatter


def test_torque_above_friction_accelerates_at_tau_minus_f_over_inertia():
    robot = wheel(friction=1.5)
    acceleration = (4.0 - 1.5) / inertia(robot)
    for method in INTEGRATORS:
        q, qd = run(robot, 300, 4.0, method=method)
        t = DT * np.arange(1, 301)
        np.testing.assert_allclose(qd, acceleration * t, rtol=1e-12)
        if method == "rk4":  # semi-implicit Euler's position is its own first-order one
            np.testing.assert_allclose(q, 0.5 * acceleration * t**2, rtol=1e-9)
    q, qd = run(robot, 300, -4.0)
    np.testing.assert_allclose(qd, -acceleration * t, rtol=1e-12)


def test_sliding_joint_stops_under_friction_and_stays_stopped():
    robot = wheel(friction=0.5)
    i = inertia(robot)
    _, qd = run(robot, 400, 0.0, qd0=3.0)
    stop = 3.0 * i / 0.5  # s
    k_stop = math.ceil(stop / DT)
    moving = qd[: k_stop - 1]
    np.testing.assert_allclose(moving, 3.0 - 0.5 / i * DT * np.arange(1, k_stop), rtol=1e-12)
    assert (qd[k_stop:] == 0.0).all()


def test_off_gives_the_undamped_motion_bit_for_bit():
    damped = wheel(damping=0.5, friction=0.2)
    bare = wheel()
    for method in INTEGRATORS:
        q_off, qd_off = run(damped, 200, 0.7, qd0=1.0, method=method, joint_dynamics=False)
        q_bare, qd_bare = run(bare, 200, 0.7, qd0=1.0, method=method, joint_dynamics=True)
        assert (q_off == q_bare).all() and (qd_off == qd_bare).all()
        _, qd_on = run(damped, 200, 0.7, qd0=1.0, method=method)
        assert (qd_on < qd_off).all()


def test_the_effort_clamp_applies_to_the_command_only():
    robot = wheel(friction=1.0, effort=3.0)
    acceleration = (3.0 - 1.0) / inertia(robot)  # the command 10 clamped to 3, then friction
    _, qd = run(robot, 10, 10.0)
    np.testing.assert_allclose(qd, acceleration * DT * np.arange(1, 11), rtol=1e-12)


def test_closed_form_has_no_joint_dynamics_and_steps_unchanged():
    robot = RhothetaphiClosedForm()
    dynamics = JointDynamics.of(robot)
    assert not dynamics.active and dynamics.damping.shape == (3,)
    q, qd, tau = np.array([-1.0, 0.2, 0.5]), np.array([0.3, -0.2, 0.1]), np.ones(3)
    a = integrate_step(robot, q, qd, tau, DT, joint_dynamics=dynamics)
    b = integrate_step(robot, q, qd, tau, DT)
    assert all((x == y).all() for x, y in zip(a, b, strict=True))


def test_negative_damping_is_refused_naming_the_joint():
    robot = wheel()

    class Bad:
        n, joint_names = 1, robot.joint_names
        joint_damping = np.array([-1.0])

    with pytest.raises(ValueError, match="joint 'spin': damping = -1.0"):
        JointDynamics.of(Bad())


def xarm7():
    return load_robot(XARM7)


def test_xarm7_damping_and_friction_come_from_its_urdf_per_joint():
    robot = xarm7()
    dynamics = JointDynamics.of(robot)
    assert robot.joint_names == tuple(f"joint{i}" for i in range(1, 8))
    assert dynamics.damping.tolist() == [10, 10, 5, 5, 5, 2, 2]
    assert dynamics.friction.tolist() == [1.0] * 7


def test_xarm7_steps_satisfy_the_joint_force_law_on_every_joint():
    """A (v+ - v_f) = dt (-d v+ - f sign v+) on sliding joints, |.| <= dt f on held ones,
    with each joint's own d and f; stable at dt = 1 ms although dt d / A_77 ~ 14."""
    robot = xarm7()
    dynamics = JointDynamics.of(robot)
    rng = np.random.default_rng(7)
    q = np.clip(rng.uniform(-1.0, 1.0, 7), robot.lower_limits, robot.upper_limits)
    qd = np.array([1.0, -0.5, 0.0, 0.3, 0.0, -2.0, 0.001])
    tau = robot.gravity(q) + np.array([0.5, -0.5, 3.0, 0.0, 0.9, 0.0, -2.0])
    sliding_seen = held_seen = 0
    for _ in range(300):
        q_free, v_free = integrate_step(robot, q, qd, tau, DT, enforce_limits=False)
        q_next, v = integrate_step(
            robot, q, qd, tau, DT, enforce_limits=False, joint_dynamics=dynamics
        )
        impulse = robot.inertia(q_free) @ (v - v_free)
        sliding = v != 0.0
        expected = -DT * (dynamics.damping * v + dynamics.friction * np.sign(v))
        np.testing.assert_allclose(impulse[sliding], expected[sliding], rtol=1e-8, atol=1e-12)
        assert (np.abs(impulse[~sliding]) <= DT * dynamics.friction[~sliding] * (1 + 1e-9)).all()
        sliding_seen += int(sliding.sum())
        held_seen += int((~sliding).sum())
        q, qd = q_next, v
        assert np.isfinite(q).all() and np.abs(qd).max() < 10.0
    assert sliding_seen and held_seen  # both regimes exercised


def test_xarm7_falls_slower_with_its_joint_damping_and_comes_to_rest_where_friction_holds():
    robot = xarm7()
    dynamics = JointDynamics.of(robot)
    q0 = np.zeros(7)
    q0[1] = 0.3
    zero = np.zeros(7)
    q, qd = q0, zero
    q_bare, qd_bare = q0, zero
    for _ in range(500):
        q, qd = integrate_step(robot, q, qd, zero, DT, joint_dynamics=dynamics)
        q_bare, qd_bare = integrate_step(robot, q_bare, qd_bare, zero, DT)
    assert np.abs(qd).max() < np.abs(qd_bare).max()
    assert np.abs(q - q0).max() < np.abs(q_bare - q0).max()


def kkt_error(hessian, rhs, limit, v):
    """Largest violation of the optimality conditions of the friction step, relative."""
    r = rhs - hessian @ v
    sliding = v != 0.0
    scale = np.abs(rhs).max() + limit.max() + 1e-300
    slide = np.abs(r[sliding] - limit[sliding] * np.sign(v[sliding])).max(initial=0.0)
    stick = (np.abs(r[~sliding]) - limit[~sliding]).max(initial=0.0)
    return max(slide, stick) / scale


def random_problems(count, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(1, 9))
        m = rng.normal(size=(n, n))
        hessian = m @ m.T + 10 ** rng.uniform(-4, 0) * np.eye(n)
        rhs = rng.normal(size=n) * 10 ** rng.uniform(-3, 1)
        limit = np.abs(rng.normal(size=n)) * rng.uniform(0, 2)
        limit[rng.random(n) < 0.2] = 0.0
        yield hessian, rhs, limit


def test_coupled_friction_step_meets_its_optimality_conditions():
    from rhothetaphi_model.joint_dynamics import _coulomb_velocity

    for hessian, rhs, limit in random_problems(400):
        assert kkt_error(hessian, rhs, limit, _coulomb_velocity(hessian, rhs, limit)) < 1e-10


def test_coordinate_descent_fallback_finds_the_same_optimum(monkeypatch):
    """An active-set start that does not settle: coordinate descent finds the pattern, the
    active set from it finishes exactly."""
    from rhothetaphi_model import joint_dynamics

    problems = list(random_problems(60, seed=1))
    direct = [joint_dynamics._coulomb_velocity(*p) for p in problems]
    real, calls = joint_dynamics._active_set, []

    def unsettled_first(*args):
        calls.append(1)
        return None if len(calls) % 2 else real(*args)

    monkeypatch.setattr(joint_dynamics, "_active_set", unsettled_first)
    for problem, expected in zip(problems, direct, strict=True):
        v = joint_dynamics._coulomb_velocity(*problem)
        assert kkt_error(*problem, v) < 1e-10
        np.testing.assert_allclose(v, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    assert len(calls) == 2 * len(problems)
