"""rhothetaphi_control: ROS-free control synthesis of the paper's §4 (and the controller node).

Public API (ROS-free):
    ControllerParameters, ParameterError, PARAMETER_DESCRIPTIONS   (parameters.py)
    Controller, ControlOutput                                       (controller.py)
    default_parameters, ParameterDescription                        (parameters.py)
    controller_model                                                (controller.py)
and, imported from their modules: rhothetaphi_control.tasks, .potential, .damping,
.prioritized, .control_loop (metrics: rhothetaphi_model.metrics).  The offline closed loop
(controller + the simulator's plant) is rhothetaphi_bringup.offline.
"""

from .controller import Controller, ControlOutput
from .parameters import (
    PARAMETER_DESCRIPTIONS,
    ControllerParameters,
    ParameterDescription,
    ParameterError,
    default_parameters,
)

__all__ = [
    "PARAMETER_DESCRIPTIONS",
    "ControlOutput",
    "Controller",
    "ControllerParameters",
    "ParameterDescription",
    "ParameterError",
    "default_parameters",
]
