"""Test process for param_set: a node `param_target` with one parameter of every type.

`count` refuses negative values with a reason; `fixed` is read-only.  Every accepted change is
printed as one JSON line {"set": {name: value}}.  First argument `hidden`: the node is
`_param_target`; `noservices`: `param_target_mute`, without parameter services; `reasons`:
`param_target_reasons`, whose own ~/set_parameters accepts everything with the reason "noted"
(rclpy drops the reason of a successful set; a C++ node may give one).
"""

import json
import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node

DEFAULTS = {
    "flag": False,
    "count": 1,
    "ratio": 0.5,
    "label": "start",
    "flags": [True],
    "ids": [1, 2],
    "gains": [1.0, 2.0],
    "names": ["a"],
}


class Target(Node):
    def __init__(self, name: str, parameter_services: bool = True):
        super().__init__(name, start_parameter_services=parameter_services)
        for key, value in DEFAULTS.items():
            self.declare_parameter(key, value)
        self.declare_parameter("fixed", 3.0, ParameterDescriptor(read_only=True))
        self.add_on_set_parameters_callback(self.check)
        self.add_post_set_parameters_callback(self.report)

    def check(self, parameters):
        for parameter in parameters:
            if parameter.name == "count" and parameter.value < 0:
                return SetParametersResult(successful=False, reason="count must be >= 0")
        return SetParametersResult(successful=True)

    def report(self, parameters):
        values = {}
        for parameter in parameters:
            value = parameter.value
            scalar = isinstance(value, bool | int | float | str)
            values[parameter.name] = value if scalar else list(value)
        print(json.dumps({"set": values}), flush=True)


def answer_noted(request, response):
    response.results = [
        SetParametersResult(successful=True, reason="noted") for _ in request.parameters
    ]
    return response


def main():
    rclpy.init()
    mode = sys.argv[1] if len(sys.argv) > 1 else ""
    if mode == "noservices":
        node = Target("param_target_mute", parameter_services=False)
    elif mode == "reasons":
        node = Target("param_target_reasons", parameter_services=False)
        node.create_service(SetParameters, "~/set_parameters", answer_noted)
    else:
        node = Target("_param_target" if mode == "hidden" else "param_target")
    print(json.dumps({"ready": node.get_fully_qualified_name()}), flush=True)
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
