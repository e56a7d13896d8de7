"""MuJoCo as the plant (plant_model 'mujoco'): a second physics engine under the same node.

ROS-free.  The robot of robot_description / robot_description_file is parsed by our loader
(names, joint order, ``package://`` resolved by us, fixed joints merged, meshes never read) and
written as an MJCF model (``mjcf_from_description``): one body per moving body of the
description with its joint (hinge / slide), the joint range as a MuJoCo limit, the inertial
(mass, centre of mass, full inertia tensor about it), the joints' damping and Coulomb friction
(``damping``, ``frictionloss``), a mimic joint as a joint equality, and the description's
gravity.  No geoms: nothing collides.  Or the model is the user's MJCF scene
(``mujoco_scene``), which must contain a joint of the same name and type for every joint of
the description (obstacles, a table, a payload may be added there); its own options
(gravity, contacts, solver) stay, but the step ``dt`` and the integrator are ours.

The step (``MujocoStepper.integrate_step``, the Plant's seam): the command clamped to the
effort limits as generalised forces ``qfrc_applied`` on our joints, one ``mj_step`` of ``dt``
with MuJoCo's integrator for ours ('rk4' -> mjINT_RK4; 'semi_implicit_euler' -> mjINT_EULER,
which is semi-implicit and takes the joints' damping implicitly, as ours does), the state read
back in our joint order.  MuJoCo owns the full state (mimic joints, the scene's free bodies);
it is written from the Plant's only when the Plant set one itself (start, reset, brake, a
refused step); a reset also returns the whole MuJoCo world (mj_resetData) to its start.
Differences from our plant, measured in docs/NODES.md:

- joint limits are MuJoCo's soft constraints (the arm may pass a stop by a little and is
  pushed back), not our perfectly inelastic hard stops;
- a mimic joint is a soft equality constraint, not an exact elimination;
- a body with an inertia tensor below ``MIN_INERTIA`` (the paper's point-mass telescope:
  zero) gets ``MIN_INERTIA`` on each principal axis, since MuJoCo refuses "mass and inertia
  of moving bodies must be larger than mjMINVAL".
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from .parameters import SimulatorParameterError

#: kg m^2, added to each principal moment of a body whose inertia is below it: the smallest
#: value MuJoCo's compiler accepts is above mjMINVAL = 1e-15; 1e-12 changes the paper's
#: RHOTHETAPHI trajectory by ~1e-12 (docs/NODES.md, measured).
MIN_INERTIA = 1e-12
#: mjMINVAL: the smallest mass MuJoCo accepts for a moving body (kg); a lighter body gets it.
MIN_MASS = 1e-12
#: joint equality solref (time constant s, damping ratio) of a mimic joint: MuJoCo clamps the
#: time constant to 2 dt, so this asks for the stiffest coupling the step allows.
MIMIC_SOLREF = (1e-9, 1.0)
#: its solimp: MuJoCo's largest impedance 0.9999 at every violation (the constraint force is
#: 0.9999 of the exact one; 1000 times closer to exact coupling than MuJoCo's default 0.9)
MIMIC_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
INTEGRATOR_NAMES = {"rk4": "RK4", "semi_implicit_euler": "Euler"}


#: Where MuJoCo's warnings go (forward_mujoco_warning).
LOGGER = logging.getLogger("rhothetaphi_sim.mujoco")


def forward_mujoco_warning(text: str) -> None:
    """MuJoCo's user warning handler: its warning as one line on LOGGER.

    Without a handler, MuJoCo prints each warning to stdout and appends it to MUJOCO_LOG.TXT
    in the current directory: a file in the user's folder after every unstable step.  The
    step's own check (MujocoStepper.integrate_step) still makes a divergence a plant fault."""
    LOGGER.warning("MuJoCo: %s", " ".join(str(text).split()))


def import_mujoco():
    """The mujoco module, or SimulatorParameterError naming plant_model and the fix; MuJoCo's
    warnings go to LOGGER, never to MUJOCO_LOG.TXT in the current directory (unless the
    process set a warning handler of its own first)."""
    try:
        import mujoco
    except ImportError as error:
        raise SimulatorParameterError(
            "plant_model",
            f"'mujoco' needs the mujoco Python package ({error}); install it "
            "(pip install mujoco==4.2.0, as requirements.txt pins it), or choose plant_model "
            "'description'",
        ) from None
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(forward_mujoco_warning)
    return mujoco


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _quaternion(rotation) -> np.ndarray:
    mujoco = import_mujoco()
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).reshape(9))
    return quat


def _inertia_attributes(body) -> str:
    """pos, mass and fullinertia of a body, the inertia raised to MIN_INERTIA where needed."""
    inertia = np.array(body.inertia, dtype=float)
    if np.linalg.eigvalsh(inertia).min() < MIN_INERTIA:
        inertia = inertia + MIN_INERTIA * np.eye(3)
    full = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2])
    full = (*full, inertia[1, 2])
    mass = max(float(body.mass), MIN_MASS)
    return f'pos="{_numbers(body.com)}" mass="{mass!r}" fullinertia="{_numbers(full)}"'


def mjcf_from_description(description) -> str:
    """The MJCF model of a RobotDescription (module docstring): bodies, joints, inertials,
    limits, damping, friction, mimic equalities, gravity; no geoms, no actuators."""
    bodies = description.bodies
    children: dict[int, list[int]] = {}
    for index, body in enumerate(bodies):
        children.setdefault(body.parent, []).append(index)
    lines = [
        f"<mujoco model={quoteattr(description.name)}>",
        '  <compiler angle="radian" autolimits="true" balanceinertia="false"/>',
        f'  <option gravity="{_numbers(description.gravity)}"/>',
        "  <worldbody>",
    ]

    def write(index: int, depth: int) -> None:
        body = bodies[index]
        pad = "  " * depth
        quat = _quaternion(body.rotation)
        lines.append(
            f'{pad}<body name={quoteattr(body.name)} pos="{_numbers(body.origin)}" '
            f'quat="{_numbers(quat)}">'
        )
        scale = body.length if body.joint_type == "prismatic" else 1.0
        kind = "slide" if body.joint_type == "prismatic" else "hinge"
        limits = ""
        if math.isfinite(body.lower) and math.isfinite(body.upper):
            limits = f' range="{_numbers((scale * body.lower, scale * body.upper))}"'
        lines.append(
            f'{pad}  <joint name={quoteattr(body.joint_name)} type="{kind}" '
            f'axis="{_numbers(body.axis)}"{limits} '
            f'damping="{float(body.damping) / scale**2!r}" '
            f'frictionloss="{float(body.friction) / scale!r}"/>'
        )
        lines.append(f"{pad}  <inertial {_inertia_attributes(body)}/>")
        for child in children.get(index, ()):
            write(child, depth + 1)
        lines.append(f"{pad}</body>")

    for root in children.get(-1, ()):
        write(root, 2)
    lines.append("  </worldbody>")
    mimics = [b for b in bodies if b.mimic is not None]
    if mimics:
        lengths = {b.joint_name: (b.length if b.joint_type == "prismatic" else 1.0) for b in bodies}
        lines.append("  <equality>")
        for body in mimics:
            leader, multiplier, offset = body.mimic
            ratio = lengths[body.joint_name] / lengths[leader]
            coefficients = (offset * lengths[body.joint_name], multiplier * ratio, 0, 0, 0)
            lines.append(
                f"    <joint joint1={quoteattr(body.joint_name)} joint2={quoteattr(leader)} "
                f'polycoef="{_numbers(coefficients)}" solref="{_numbers(MIMIC_SOLREF)}" '
                f'solimp="{_numbers(MIMIC_SOLIMP)}"/>'
            )
        lines.append("  </equality>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _compile(mujoco, text=None, path=None, where="the MJCF model"):
    try:
        if path is not None:
            return mujoco.MjModel.from_xml_path(path)
        return mujoco.MjModel.from_xml_string(text)
    except ValueError as error:
        message = " ".join(str(error).split())
        parameter = "mujoco_scene" if path is not None else "plant_model"
        raise SimulatorParameterError(parameter, f"MuJoCo refuses {where}: {message}") from None


class MujocoRobot:
    """The description's robot (names, limits, effort limits, model functions: every
    attribute is the description model's) whose plant is a MuJoCo model.

    ``bind_plant(settings)`` gives the Plant its stepper (rhothetaphi_sim.plant.Plant)."""

    def __init__(self, robot, scene: str = ""):
        description = getattr(robot, "description", None)
        if description is None or not hasattr(description, "bodies"):
            raise SimulatorParameterError(
                "plant_model", f"'mujoco' needs a robot description; {robot!r} has none"
            )
        mujoco = import_mujoco()
        self.robot = robot
        self.scene = scene
        self.mjcf = "" if scene else mjcf_from_description(description)
        if scene:
            model = _compile(mujoco, path=scene, where=f"mujoco_scene {scene!r}")
        else:
            model = _compile(mujoco, text=self.mjcf, where=f"the model of {description.source}")
        self.model = model
        self.source = scene or description.source
        full = getattr(robot, "full", robot)  # the whole tree, mimic joints included
        self._full_robot = full
        kinds = {"revolute": mujoco.mjtJoint.mjJNT_HINGE, "prismatic": mujoco.mjtJoint.mjJNT_SLIDE}
        by_name = {b.joint_name: b for b in description.bodies}
        qpos, dof, scale = [], [], []
        for name in full.joint_names:
            joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if joint < 0:
                raise SimulatorParameterError(
                    "mujoco_scene",
                    f"{self.source!r} has no joint {name!r} (the description's joints: "
                    f"{', '.join(full.joint_names)})",
                )
            body = by_name[name]
            if model.jnt_type[joint] != kinds[body.joint_type]:
                raise SimulatorParameterError(
                    "mujoco_scene",
                    f"{self.source!r}: joint {name!r} is a "
                    f"{mujoco.mjtJoint(model.jnt_type[joint]).name} joint, the description's "
                    f"is {body.joint_type}",
                )
            scaled = (body.length if body.joint_type == "prismatic" else 1.0) * np.array(
                [body.lower, body.upper]
            )
            limited = bool(np.isfinite(scaled).all())
            found = model.jnt_range[joint] if model.jnt_limited[joint] else None
            if limited != (found is not None) or (
                limited and np.abs(found - scaled).max() > 1e-9 * max(1.0, np.abs(scaled).max())
            ):
                raise SimulatorParameterError(
                    "mujoco_scene",
                    f"{self.source!r}: joint {name!r} has the range "
                    f"{'none' if found is None else found.tolist()}, the description's is "
                    f"{scaled.tolist() if limited else 'none'} (MJCF reads angles in degrees "
                    f'unless <compiler angle="radian"/>)',
                )
            qpos.append(model.jnt_qposadr[joint])
            dof.append(model.jnt_dofadr[joint])
            scale.append(body.length if body.joint_type == "prismatic" else 1.0)
        self._qpos_full = np.array(qpos)
        self._dof_full = np.array(dof)
        self._scale_full = np.array(scale, dtype=float)
        index = [full.joint_names.index(name) for name in robot.joint_names]
        self._qpos = self._qpos_full[index]
        self._dof = self._dof_full[index]
        self._scale = self._scale_full[index]

    def __getattr__(self, name):
        if name == "robot":  # not yet set (copy, pickle): no recursion
            raise AttributeError(name)
        return getattr(self.robot, name)

    def __repr__(self) -> str:
        return f"MujocoRobot({self.robot!r}, scene={self.scene!r})"

    def bind_plant(self, settings) -> MujocoStepper:
        """A stepper over a copy of the model with the settings' dt and integrator (and the
        joints' damping and friction removed when joint_dynamics is off)."""
        return MujocoStepper(self, settings)


@dataclass(eq=False)
class _Written:
    q: object = None
    qd: object = None


class MujocoStepper:
    """One MuJoCo model and data stepping the Plant (see the module docstring)."""

    def __init__(self, robot: MujocoRobot, settings):
        from rhothetaphi_model.integration import NonFiniteStateError, clamp_effort

        mujoco = import_mujoco()
        self._mujoco = mujoco
        self.robot = robot
        model = robot.model.__copy__()
        model.opt.timestep = settings.dt
        model.opt.integrator = getattr(
            mujoco.mjtIntegrator, f"mjINT_{INTEGRATOR_NAMES[settings.integrator].upper()}"
        )
        if not settings.joint_dynamics:
            model.dof_damping[robot._dof_full] = 0.0
            model.dof_frictionloss[robot._dof_full] = 0.0
        self.model = model
        self.data = mujoco.MjData(model)
        self._error = NonFiniteStateError
        self._clamp = clamp_effort
        self._last = _Written()
        self._bad = int(mujoco.mjtWarning.mjWARN_BADQACC)

    def reset(self) -> None:
        """The whole MuJoCo world back to its start (mj_resetData: the scene's other bodies,
        the solver's warm start); the Plant then writes its initial state (Plant.reset)."""
        self._mujoco.mj_resetData(self.model, self.data)
        self._last = _Written()

    def write_state(self, q, qd) -> None:
        """Our state (q, qd) into MuJoCo's robot joints, mimic joints from it (the scene's other
        bodies keep theirs)."""
        robot, data = self.robot, self.data
        full = robot._full_robot
        if full is robot.robot:
            q_full, qd_full = np.asarray(q), np.asarray(qd)
        else:
            q_full, qd_full = robot.robot.full_state(q, qd)
        data.qpos[robot._qpos_full] = robot._scale_full * q_full
        data.qvel[robot._dof_full] = robot._scale_full * qd_full
        self._mujoco.mj_forward(self.model, data)

    def integrate_step(self, _robot, q, qd, tau, dt, method, joint_dynamics=None):
        """(q, qd) after one mj_step of dt under the clamped effort tau (the Plant's seam,
        integrate_step's signature: dt, method and joint_dynamics are the bound settings')."""
        robot, data, last = self.robot, self.data, self._last
        if q is not last.q or qd is not last.qd:
            self.write_state(q, qd)
        effort = self._clamp(robot, np.asarray(tau, dtype=float))
        data.qfrc_applied[robot._dof] = effort / robot._scale
        bad = data.warning[self._bad].number
        self._mujoco.mj_step(self.model, data)
        q_next = data.qpos[robot._qpos] / robot._scale
        qd_next = data.qvel[robot._dof] / robot._scale
        if data.warning[self._bad].number != bad or not (
            np.isfinite(q_next).all() and np.isfinite(qd_next).all()
        ):
            self._last = _Written()  # MuJoCo reset its data: write ours again next step
            raise self._error(
                f"MuJoCo step (dt={dt}) diverged from q={np.asarray(q).tolist()}, "
                f"qd={np.asarray(qd).tolist()}, tau={effort.tolist()}"
            )
        last.q, last.qd = q_next, qd_next
        return q_next, qd_next


def main(argv=None) -> int:
    """``python -m rhothetaphi_sim.mujoco_plant [--robot FILE] [-o scene.xml]``: the MJCF model
    the MuJoCo plant builds from a robot description, to start a mujoco_scene from."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(
        prog="python -m rhothetaphi_sim.mujoco_plant", description=main.__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--robot",
        default="",
        help="robot_description_file: our YAML, a .urdf or package://... (default RHOTHETAPHI)",
    )
    parser.add_argument("-o", "--output", default="", help="write here (default: stdout)")
    args = parser.parse_args(argv)
    from .plant_model import load_plant_backend

    try:
        text = load_plant_backend(args.robot, "mujoco").model.mjcf
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.output:
        with open(args.output, "w") as handle:
            handle.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
