"""Which model the simulator integrates (plant_model and model_backend), and its check.

ROS-free.  plant_model 'description': the robot description's equations, evaluated by the
engine model_backend picks (rhothetaphi_model.backends.build_model: 'auto' = 'pinocchio'
where Pinocchio is installed, else 'native'; 'closed_form' = the paper's eqs. (12)-(13) where
the description is RHOTHETAPHI); plant_model 'closed_form': the paper's eqs. (12)-(13)
(RhothetaphiClosedForm), accepted only when the description is the paper's RHOTHETAPHI
(rhothetaphi_model.closed_form.closed_form_difference), model_backend 'auto' or 'closed_form';
plant_model 'mujoco': the MuJoCo engine on the description's MJCF model or on the mujoco_scene
file (rhothetaphi_sim.mujoco_plant.MujocoRobot), refused with the fix when mujoco is not
installed.  The offline loop chooses here too, so a lockstep run and it integrate the same model.
"""

from __future__ import annotations

from typing import NamedTuple

from .parameters import PLANT_MODELS, SimulatorParameterError


class PlantBackend(NamedTuple):
    """What the simulator integrates: ``name``, the engine (model_backend's choice,
    'closed_form' or 'mujoco'), and ``model``, the robot model the Plant steps."""

    name: str
    model: object


def load_plant_backend(
    robot_description_file: str,
    plant_model: str,
    robot_description: str = "",
    mujoco_scene: str = "",
    model_backend: str = "auto",
):
    """The PlantBackend (name, model) the simulator integrates (plant_model, model_backend)
    for the robot of robot_description (URDF text) or robot_description_file
    (rhothetaphi_ros.robot_description) (plant_model 'mujoco': in the MJCF scene mujoco_scene
    when given): ``plant_backend`` on the loaded description.  The model alone:
    ``load_plant_backend(...).model``."""
    from rhothetaphi_ros.robot_description import load_robot_description

    from rhothetaphi_model import default_robot_file

    robot = load_robot_description(robot_description, robot_description_file)
    source = robot_description_file or default_robot_file()
    source = "robot_description (URDF text)" if robot_description.strip() else source
    return plant_backend(robot, plant_model, model_backend, source, mujoco_scene)


def resolve_scene_file(scene: str) -> str:
    """The path of a mujoco_scene value (a path, or package:// resolved as
    robot_description_file is); SimulatorParameterError naming mujoco_scene if no such file."""
    from pathlib import Path

    from rhothetaphi_ros.parameter_schema import ParameterError
    from rhothetaphi_ros.robot_description import resolve_robot_file

    try:
        path = resolve_robot_file(scene)
    except ParameterError as error:
        raise SimulatorParameterError("mujoco_scene", error.reason) from None
    if not Path(path).is_file():
        raise SimulatorParameterError("mujoco_scene", f"no such file {scene!r}")
    return path


def plant_backend(
    robot, plant_model: str, model_backend="auto", source="the description", mujoco_scene=""
):
    """The PlantBackend (name, model) for `robot` (its native model): plant_model 'description' by
    model_backend (auto: never the closed form, which plant_model 'closed_form' asks for),
    the closed form standing in for it ('closed_form'), which it must then be
    (SimulatorParameterError naming plant_model and `source` if not, or model_backend when
    it asks for another engine or cannot be built), or the MuJoCo plant of it ('mujoco', in
    the MJCF file mujoco_scene when given; model_backend does not apply)."""
    from rhothetaphi_model.backends import ModelBackendError, build_model
    from rhothetaphi_model.closed_form import closed_form_difference

    from rhothetaphi_model import RhothetaphiClosedForm

    from .parameters import mujoco_scene as checked_scene

    if plant_model not in PLANT_MODELS:
        raise SimulatorParameterError(
            "plant_model",
            f"unknown value {plant_model!r} (expected one of {', '.join(PLANT_MODELS)})",
        )
    scene = checked_scene(plant_model, mujoco_scene)
    if plant_model == "mujoco":
        from .mujoco_plant import MujocoRobot

        return PlantBackend(
            "mujoco", MujocoRobot(robot, resolve_scene_file(scene) if scene else "")
        )
    if plant_model == "description":
        try:
            return PlantBackend(*build_model(robot, model_backend, closed_form=False))
        except ModelBackendError as error:
            raise SimulatorParameterError("model_backend", str(error)) from None
    if model_backend not in ("auto", "closed_form"):
        raise SimulatorParameterError(
            "model_backend",
            f"{model_backend!r} with plant_model 'closed_form' (the closed form is its own "
            f"engine); use model_backend 'auto', or plant_model 'description'",
        )
    if isinstance(robot, RhothetaphiClosedForm):
        return PlantBackend("closed_form", robot)
    closed_form = RhothetaphiClosedForm()
    if tuple(robot.joint_names) != tuple(closed_form.joint_names):
        raise SimulatorParameterError(
            "plant_model",
            f"'closed_form' is the RHOTHETAPHI model (joints "
            f"{', '.join(closed_form.joint_names)}); this description has "
            f"{', '.join(robot.joint_names)}",
        )
    difference = closed_form_difference(robot, closed_form)
    if difference:
        raise SimulatorParameterError(
            "plant_model",
            f"'closed_form' is the paper's RHOTHETAPHI, but "
            f"{source} is another robot with the same joints ({difference}); use "
            f"plant_model 'description'",
        )
    return PlantBackend("closed_form", closed_form)
