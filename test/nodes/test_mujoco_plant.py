"""plant_model 'mujoco': the MuJoCo engine under the simulator's Plant (mujoco_plant.py).

Oracle: our own plant (integrate_step of the description's model) under the same open-loop
effort sequence, MuJoCo's RK4 at the same dt, limits out of reach.  Invariants: lockstep-style
runs bit-identical, reset and brake as on our plant, effort clamp, joint damping on/off.
"""

import contextlib
import importlib.metadata
import math
import sys

import numpy as np
import pytest
from rhothetaphi_sim.parameters import SimulatorParameterError, SimulatorSettings
from rhothetaphi_sim.plant import Plant
from rhothetaphi_sim.plant_model import load_plant_backend

pytest.importorskip("mujoco")

PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
PANDA_FILE = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
)
PAPER_START = [-math.pi / 2, 0.0, 0.5]
PANDA_READY = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398, 0.02]


def plants(file, start, dt, integrator="rk4", joint_dynamics=False, **extra):
    """(our Plant, MuJoCo's Plant) of the same description and settings."""
    out = []
    for plant_model in ("description", "mujoco"):
        robot = load_plant_backend(
            file, plant_model, **(extra if plant_model == "mujoco" else {})
        ).model
        settings = SimulatorSettings.from_dict(
            robot,
            {
                "dt": dt,
                "integrator": integrator,
                "joint_dynamics": joint_dynamics,
                "initial_positions": start,
                "plant_model": plant_model,
                "publish_rate": 1.0 / dt,
            },
        )
        out.append(Plant(robot, settings))
    return out


def reference_efforts(robot, start, amplitude, seconds, dt, frequency=0.7):
    """An open-loop effort sequence: inverse dynamics of q0 + a (1 - cos w t) / 2 (starting at
    rest, as the plants do) at mid-step."""
    start = np.asarray(start, dtype=float)
    w = 2 * math.pi * frequency
    half = 0.5 * np.asarray(amplitude, dtype=float)
    efforts = []
    for k in range(round(seconds / dt)):
        t = (k + 0.5) * dt
        efforts.append(
            robot.inverse_dynamics(
                start + half * (1.0 - math.cos(w * t)),
                half * w * math.sin(w * t),
                half * w * w * math.cos(w * t),
            )
        )
    return efforts


def open_loop_difference(ours, theirs, efforts):
    """Largest |q| and |qd| difference over the sequence (one hold per step)."""
    worst = 0.0
    for effort in efforts:
        for plant in (ours, theirs):
            plant.hold(np.array(effort))
            plant.advance(1)
        worst = max(worst, np.abs(ours.q - theirs.q).max(), np.abs(ours.qd - theirs.qd).max())
    return worst


def test_the_paper_robot_point_mass_is_accepted_and_agrees_to_1e8_over_2_s():
    """Our RHOTHETAPHI was refused by MuJoCo (zero-inertia telescope): now MIN_INERTIA."""
    ours, theirs = plants("", PAPER_START, 0.001)
    assert "mujoco" in repr(theirs.robot).lower()
    amplitude = np.array([0.6, 0.4, 0.2])
    efforts = reference_efforts(ours.robot, PAPER_START, amplitude, 2.0, 0.001)
    assert open_loop_difference(ours, theirs, efforts) < 1e-8
    assert np.abs(ours.q - PAPER_START).max() > 0.1  # it did move


def panda_without_fingers(tmp_path):
    """The Panda URDF with its finger joints fixed (no mimic joint: MuJoCo has no exact one)."""
    text = PANDA_FILE.read_text()
    for name in ("panda_finger_joint1", "panda_finger_joint2"):
        head = f'<joint name="{name}" type="prismatic">'
        assert head in text
        text = text.replace(head, f'<joint name="{name}" type="fixed">')
    path = tmp_path / "panda_fixed_fingers.urdf"
    path.write_text(text)
    return str(path)


def test_the_panda_arm_agrees_to_1e8_over_2_s(tmp_path):
    file = panda_without_fingers(tmp_path)
    ours, theirs = plants(file, PANDA_READY[:7], 0.002)
    efforts = reference_efforts(ours.robot, PANDA_READY[:7], np.full(7, 0.3), 2.0, 0.002)
    assert open_loop_difference(ours, theirs, efforts) < 1e-8


def test_the_panda_with_its_mimic_fingers_agrees_within_the_soft_coupling():
    """The finger mimic joint is a MuJoCo joint equality (soft, impedance 0.9999): measured
    3.6e-7 over the first 0.1 s, 5.0e-5 (a velocity) over 2 s of this open-loop motion."""
    ours, theirs = plants(PANDA, PANDA_READY, 0.002)
    amplitude = np.array([0.3] * 7 + [0.005])
    efforts = reference_efforts(ours.robot, PANDA_READY, amplitude, 2.0, 0.002)
    assert open_loop_difference(ours, theirs, efforts[:50]) < 1e-6
    assert open_loop_difference(ours, theirs, efforts[50:]) < 1e-4


def test_runs_are_bit_identical_and_reset_starts_over_exactly():
    _, first = plants(PANDA, PANDA_READY, 0.002)
    _, second = plants(PANDA, PANDA_READY, 0.002)
    efforts = reference_efforts(first.robot, PANDA_READY, np.full(8, 0.1), 0.4, 0.002)
    rows = []
    for plant in (first, second):
        for effort in efforts:
            plant.hold(np.array(effort))
            plant.advance(1)
        rows.append(np.concatenate([plant.q, plant.qd]))
    np.testing.assert_array_equal(rows[0], rows[1])
    first.reset()
    np.testing.assert_array_equal(first.q, PANDA_READY)
    for effort in efforts:
        first.hold(np.array(effort))
        first.advance(1)
    np.testing.assert_array_equal(np.concatenate([first.q, first.qd]), rows[1])


def test_the_brake_holds_the_arm_at_rest_and_it_moves_on_from_there():
    ours, theirs = plants("", PAPER_START, 0.001)
    theirs.hold(np.array([5.0, 5.0, 5.0]))
    theirs.advance(100)
    theirs.brake()
    held = theirs.q.copy()
    theirs.advance(100)
    np.testing.assert_array_equal(theirs.q, held)
    assert not theirs.qd.any()
    ours.q, ours.qd = held.copy(), np.zeros(3)  # our plant from the same braked state
    for plant in (ours, theirs):
        plant.hold(np.array([0.0, 1.0, -1.0]))
        plant.advance(200)
    assert np.abs(ours.q - theirs.q).max() < 1e-9


def test_efforts_are_clamped_to_the_limits_as_on_our_plant():
    ours, theirs = plants(PANDA, PANDA_READY, 0.002)
    huge = np.array([1e4, -1e4, 1e4, -1e4, 1e4, -1e4, 1e4, 0.0])
    for plant in (ours, theirs):
        plant.hold(huge)
        plant.advance(5)
    np.testing.assert_array_equal(theirs.applied_effort[:7], [87, -87, 87, -87, 12, -12, 12])
    np.testing.assert_array_equal(theirs.applied_effort, ours.applied_effort)
    assert np.abs(ours.q - theirs.q)[:7].max() < 1e-6


def test_joint_damping_is_mujocos_and_off_with_joint_dynamics_false():
    """Euler with implicit damping (MuJoCo's) against our semi-implicit Euler with implicit
    damping: two first-order schemes, apart by O(dt); without damping both are undamped."""
    differences = {}
    for dt in (0.002, 0.001):
        ours, theirs = plants(PANDA, PANDA_READY, dt, "semi_implicit_euler", True)
        assert theirs.robot.model.dof_damping.tolist() == [0.003] * 7 + [0.3, 0.3]
        efforts = reference_efforts(ours.robot, PANDA_READY, np.full(8, 0.0), 1.0, dt)
        differences[dt] = open_loop_difference(ours, theirs, efforts)
    assert differences[0.001] < 1e-3
    _, undamped = plants(PANDA, PANDA_READY, 0.002, joint_dynamics=False)
    stepper_model = undamped._integrate_step.__self__.model
    assert not stepper_model.dof_damping.any() and not stepper_model.dof_frictionloss.any()


def test_mujoco_joint_limits_are_soft_and_ours_hard():
    """Pushed into its stop at 10 N, our telescope stops exactly at x3 = 0; MuJoCo's limit
    constraint lets it in by a little and pushes it back (measured: docs/NODES.md)."""
    ours, theirs = plants("", [0.0, 0.0, 0.05], 0.001)
    deepest = 0.0
    for _ in range(1000):
        for plant in (ours, theirs):
            plant.hold(np.array([0.0, 0.0, -10.0]))
            plant.advance(1)
        assert ours.q[2] >= 0.0
        deepest = min(deepest, theirs.q[2])
    assert ours.q[2] == 0.0 and ours.qd[2] == 0.0
    assert -1e-2 < deepest < 0.0  # into the stop, by less than 1 cm
    assert abs(theirs.q[2]) < 2e-3  # resting close to it


def test_without_mujoco_the_choice_is_refused_with_the_fix(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(SimulatorParameterError, match="pip install mujoco") as error:
        load_plant_backend("", "mujoco")
    assert error.value.parameter == "plant_model"


TABLE_SCENE = """<mujoco model="table">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="table" type="box" size="1 1 0.01" pos="0 0 -0.3"/>
    {robot}
  </worldbody>
</mujoco>
"""


def robot_bodies(file=""):
    """The worldbody content of the MJCF model our description writes."""
    robot = load_plant_backend(file, "mujoco").model
    text = robot.mjcf
    return text[text.index("<worldbody>") + len("<worldbody>") : text.index("</worldbody>")]


def test_a_scene_file_holds_the_robot_and_a_table(tmp_path):
    scene = tmp_path / "scene.xml"
    scene.write_text(TABLE_SCENE.format(robot=robot_bodies()))
    robot = load_plant_backend("", "mujoco", mujoco_scene=str(scene)).model
    assert robot.model.ngeom == 1 and robot.source == str(scene)
    ours, theirs = plants("", PAPER_START, 0.001, mujoco_scene=str(scene))
    efforts = reference_efforts(ours.robot, PAPER_START, np.array([0.6, 0.4, 0.2]), 0.5, 0.001)
    assert open_loop_difference(ours, theirs, efforts) < 1e-8  # no robot geom: no contact


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda t: t.replace('name="x3"', 'name="x4"'), "has no joint 'x3'"),
        (lambda t: t.replace('type="slide"', 'type="hinge"'), "'x3' is a mjJNT_HINGE joint"),
        (lambda t: t.replace("<worldbody>", "<worldbody><bad/>"), "MuJoCo refuses"),
        (lambda t: t.replace('<compiler angle="radian"/>', ""), "angle=.radian"),
    ],
)
def test_a_scene_that_does_not_hold_the_robot_is_refused_naming_file_and_joint(
    tmp_path, edit, words
):
    scene = tmp_path / "scene.xml"
    scene.write_text(edit(TABLE_SCENE.format(robot=robot_bodies())))
    with pytest.raises(SimulatorParameterError, match=words) as error:
        load_plant_backend("", "mujoco", mujoco_scene=str(scene))
    assert error.value.parameter == "mujoco_scene"
    assert "scene.xml" in str(error.value)


def test_mujoco_scene_is_for_the_mujoco_plant_only(tmp_path):
    with pytest.raises(SimulatorParameterError, match="plant_model 'mujoco' only"):
        load_plant_backend("", "description", mujoco_scene="scene.xml")
    with pytest.raises(SimulatorParameterError, match="no such file") as error:
        load_plant_backend("", "mujoco", mujoco_scene=str(tmp_path / "missing.xml"))
    assert error.value.parameter == "mujoco_scene"


def test_the_mjcf_writer_gives_a_scene_to_start_from(tmp_path, capsys):
    from rhothetaphi_sim.mujoco_plant import main

    scene = tmp_path / "panda.xml"
    assert main(["--robot", PANDA, "-o", str(scene)]) == 0
    robot = load_plant_backend(PANDA, "mujoco", mujoco_scene=str(scene)).model
    assert robot.model.njnt == 9  # the fingers' mimic joint too, coupled by an equality
    assert main(["--robot", "no_such.urdf"]) == 2
    assert "no_such.urdf" in capsys.readouterr().err


def test_a_brake_keeps_the_scenes_other_bodies_and_a_reset_returns_them(tmp_path):
    scene = tmp_path / "ball.xml"
    ball = '<body name="ball" pos="2 0 1"><freejoint/><geom type="sphere" size="0.05"/></body>'
    scene.write_text(TABLE_SCENE.format(robot=robot_bodies() + ball))
    _, plant = plants("", PAPER_START, 0.001, mujoco_scene=str(scene))
    data = plant._integrate_step.__self__.data
    plant.hold(np.zeros(3))
    plant.advance(200)
    fallen = float(data.qpos[-5])  # the ball's z (free joint: x y z, then a quaternion)
    assert fallen < 1.0
    plant.brake()
    plant.hold(np.zeros(3))
    plant.advance(1)
    assert fallen - 0.01 < float(data.qpos[-5]) < fallen  # falls on from where it was
    plant.reset()
    plant.advance(1)
    assert float(data.qpos[-5]) > 0.999  # the whole world back to its start


def test_an_unstable_mujoco_step_leaves_no_file_in_the_cwd_and_warns_on_our_logger(
    tmp_path, monkeypatch, caplog
):
    """MuJoCo appends each warning to MUJOCO_LOG.TXT in the current directory when no warning
    handler is set: on main one unstable step of a MuJoCo plant left that file in the user's
    folder (and one was committed at the repository root).  Now the plant forwards it to the
    'rhothetaphi_sim.mujoco' logger."""
    from rhothetaphi_model.paths import default_robot_file

    monkeypatch.chdir(tmp_path)
    _, theirs = plants(str(default_robot_file()), PAPER_START, 0.002)
    stepper = theirs._integrate_step.__self__
    with (
        caplog.at_level("WARNING", logger="rhothetaphi_sim.mujoco"),
        contextlib.suppress(Exception),
    ):  # whether the step is refused is the plant's own check, tested above
        stepper.integrate_step(
            None, np.array(PAPER_START), np.array([1e300, 0.0, 0.0]), np.zeros(3), 0.002, "rk4"
        )
    assert list(tmp_path.iterdir()) == []
    warned = [r.getMessage() for r in caplog.records if r.name == "rhothetaphi_sim.mujoco"]
    assert warned and "unstable" in warned[0] and "\n" not in warned[0], warned
