"""What ros2_control's URDF parser accepts, in Python, for tests without a ros2_control install.

A reading of hardware_interface/src/component_parser.cpp (ros-controls/ros2_control, branch
jazzy): ``parse_control_resources_from_urdf`` and ``parse_resource_from_xml``.  It refuses
what they refuse (the message says which rule) and returns, per ``<ros2_control>`` tag, the
HardwareInfo fields our tests compare.  Rules kept:

- the root element is ``<robot>``; at least one ``<ros2_control>`` child;
- ``<ros2_control>`` has ``name`` and ``type`` attributes; the resource manager loads the types
  ``system``, ``actuator`` and ``sensor``; hardware names are unique;
- its children are only ``hardware``, ``properties``, ``joint``, ``sensor``, ``gpio`` and
  ``transmission`` ("invalid tag name" otherwise); ``<hardware>`` has a ``<plugin>`` with text;
- every ``<joint>``, ``<command_interface>`` and ``<state_interface>`` has a ``name``;
- every listed joint exists in the URDF and is not ``fixed`` ("Fixed joints do not make sense
  in ros2_control"); a mimic joint (mimic not false) has no command interface.

Plus one rule of the resource manager: an interface ``<joint>/<interface>`` is declared once.
"""

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field

CHILD_TAGS = ("hardware", "properties", "joint", "sensor", "gpio", "transmission")
HARDWARE_TYPES = ("system", "actuator", "sensor")


class Ros2ControlParseError(ValueError):
    pass


@dataclass
class Interface:
    name: str
    parameters: dict


@dataclass
class Joint:
    name: str
    command_interfaces: list = field(default_factory=list)
    state_interfaces: list = field(default_factory=list)


@dataclass
class HardwareInfo:
    name: str
    type: str
    plugin: str
    parameters: dict
    joints: list


def _name(element, tag):
    name = (element.get("name") or "").strip()
    if not name:
        raise Ros2ControlParseError(f"no attribute 'name' in '{tag}' tag")
    return name


def _params(element):
    return {_name(p, "param"): (p.text or "").strip() for p in element.findall("param")}


def parse_control_resources_from_urdf(urdf: str) -> list[HardwareInfo]:
    if not urdf:
        raise Ros2ControlParseError("empty URDF passed to robot")
    try:
        robot = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as error:
        raise Ros2ControlParseError(f"invalid URDF passed in to robot parser: {error}") from None
    if robot.tag != "robot":
        raise Ros2ControlParseError("the robot tag is not root element in URDF")
    blocks = robot.findall("ros2_control")
    if not blocks:
        raise Ros2ControlParseError("no 'ros2_control' tag found in the URDF")
    urdf_joints = {joint.get("name"): joint for joint in robot.findall("joint")}
    infos, seen_interfaces = [], set()
    for block in blocks:
        name = _name(block, "ros2_control")
        kind = (block.get("type") or "").strip()
        if not kind:
            raise Ros2ControlParseError("no attribute 'type' in 'ros2_control' tag")
        if kind not in HARDWARE_TYPES:
            raise Ros2ControlParseError(f"hardware {name!r}: unknown type {kind!r}")
        if any(info.name == name for info in infos):
            raise Ros2ControlParseError(f"Hardware name {name} is duplicated")
        plugin, parameters, joints = None, {}, []
        for child in block:
            if child.tag not in CHILD_TAGS:
                raise Ros2ControlParseError(f"invalid tag name '{child.tag}'")
            if child.tag == "hardware":
                element = child.find("plugin")
                if element is None:
                    raise Ros2ControlParseError(
                        f"Missing <plugin> tag of <hardware> element for '{name}' in your URDF."
                    )
                plugin = (element.text or "").strip()
                if not plugin:
                    raise Ros2ControlParseError("text not specified in the hardware plugin tag")
                parameters = _params(child)
            elif child.tag == "joint":
                joint = Joint(_name(child, "joint"))
                for tag, interfaces in (
                    ("command_interface", joint.command_interfaces),
                    ("state_interface", joint.state_interfaces),
                ):
                    for element in child.findall(tag):
                        interface = Interface(_name(element, tag), _params(element))
                        key = (tag, joint.name, interface.name)
                        if key in seen_interfaces:
                            raise Ros2ControlParseError(
                                f"{tag} {joint.name}/{interface.name} declared twice"
                            )
                        seen_interfaces.add(key)
                        interfaces.append(interface)
                joints.append(joint)
        if plugin is None:  # the resource manager then has no plugin to load
            raise Ros2ControlParseError(f"hardware {name!r}: no <hardware> element")
        for joint, element in ((j, child_joint(block, j.name)) for j in joints):
            urdf_joint = urdf_joints.get(joint.name)
            if urdf_joint is None:
                raise Ros2ControlParseError(f"Joint '{joint.name}' not found in URDF")
            if urdf_joint.get("type") == "fixed":
                raise Ros2ControlParseError(
                    f"Joint '{joint.name}' is of type 'fixed'. Fixed joints do not make sense "
                    "in ros2_control."
                )
            mimic = element.get("mimic", "").strip().lower()
            active_mimic = urdf_joint.find("mimic") is not None and mimic != "false"
            if active_mimic and joint.command_interfaces:
                raise Ros2ControlParseError(
                    f"Joint '{joint.name}' has mimic attribute not set to false: Activated "
                    "mimic joints cannot have command interfaces."
                )
        infos.append(HardwareInfo(name, kind, plugin, parameters, joints))
    return infos


def child_joint(block, name):
    return next(j for j in block.findall("joint") if j.get("name") == name)
