"""Which model the simulator integrates (the plant_model parameter), and its check.

ROS-free.  'description': the generic model of the robot description; 'closed_form': the
paper's eqs. (12)-(13) (RhothetaphiClosedForm), accepted only when the description is the
paper's RHOTHETAPHI (rhothetaphi_model.closed_form.closed_form_difference).
"""

from __future__ import annotations

from .parameters import PLANT_MODELS, SimulatorParameterError


def load_plant_model(robot_description_file: str, plant_model: str, robot_description: str = ""):
    """The model the simulator integrates (see the plant_model parameter) of the robot of
    robot_description (URDF text) or robot_description_file (rhothetaphi_ros.robot_description)."""
    from rhothetaphi_ros.robot_description import load_robot_description

    from rhothetaphi_model import default_robot_file

    robot = load_robot_description(robot_description, robot_description_file)
    source = robot_description_file or default_robot_file()
    source = "robot_description (URDF text)" if robot_description.strip() else source
    return select_plant_model(robot, plant_model, source)


def select_plant_model(robot, plant_model: str, source="the description"):
    """`robot` itself ('description'), or the closed form standing in for it ('closed_form'),
    which it must then be (SimulatorParameterError naming plant_model and `source` if not)."""
    from rhothetaphi_model.closed_form import closed_form_difference

    from rhothetaphi_model import RhothetaphiClosedForm

    if plant_model not in PLANT_MODELS:
        raise SimulatorParameterError(
            "plant_model",
            f"unknown value {plant_model!r} (expected one of {', '.join(PLANT_MODELS)})",
        )
    if plant_model == "description" or isinstance(robot, RhothetaphiClosedForm):
        return robot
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
    return closed_form
