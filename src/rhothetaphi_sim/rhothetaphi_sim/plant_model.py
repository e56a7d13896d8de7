"""Which model the simulator integrates (the plant_model parameter), and its check.

ROS-free.  'description': the generic model of the robot description; 'closed_form': the
paper's eqs. (12)-(13) (RhothetaphiClosedForm), accepted only when the description is the
paper's RHOTHETAPHI (rhothetaphi_model.closed_form.closed_form_difference).
"""

from __future__ import annotations

from .parameters import SimulatorParameterError


def load_plant_model(robot_description_file: str, plant_model: str):
    """The model the simulator integrates (see the plant_model parameter)."""
    from rhothetaphi_model.closed_form import closed_form_difference

    from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file, load_robot

    robot = load_robot(robot_description_file or default_robot_file())
    if plant_model == "closed_form":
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
                f"'closed_form' is the paper's RHOTHETAPHI, but the description "
                f"{robot_description_file or default_robot_file()} is another robot with "
                f"the same joints ({difference}); use plant_model 'description'",
            )
        return closed_form
    return robot
