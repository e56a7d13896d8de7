"""Robot description: parsing and full validation of the YAML tree-of-rigid-bodies schema.

The schema is documented at the top of config/robots/rhothetaphi.yaml and in docs/MODEL.md.
``parse_robot_description`` checks everything before building anything and raises
RobotDescriptionError (a ValueError) naming the file, the body and the field.  Magnitudes are
bounded to usable ranges (MAX_*: larger values overflow the dynamics' products); load_robot
(tree_robot.py) also refuses a description whose inertia matrix is singular at the reference
configuration.
"""

import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import yaml_loading
from .validation import bounded_line

JOINT_TYPES = ("revolute", "prismatic")
_TOP_FIELDS = {"name", "gravity", "bodies"}
_TOP_OPTIONAL = {"frames"}
_FRAME_FIELDS = {"name", "parent", "origin"}
_FRAME_OPTIONAL = {"rpy"}
_ROOT_FIELDS = {"name", "parent"}
_BODY_FIELDS = {"name", "parent", "joint", "mass", "com", "inertia"}
_JOINT_REQUIRED = {"name", "type", "axis", "origin", "lower", "upper", "velocity", "effort"}
_JOINT_OPTIONAL = {"rpy", "length", "damping", "friction", "mimic"}
_MIMIC_FIELDS = {"joint"}
_MIMIC_OPTIONAL = {"multiplier", "offset"}
_INERTIA_REQUIRED = ("ixx", "iyy", "izz")
_INERTIA_OPTIONAL = ("ixy", "ixz", "iyz")

#: Usable magnitudes (inclusive); anything larger overflows A(q), the gravity forces or the
#: integrator long before it means anything physical.
MAX_LENGTH = 1e4  # m: joint origins, centres of mass, prismatic lengths
MAX_MASS = 1e6  # kg
MAX_INERTIA = 1e9  # kg m^2, every inertia tensor entry
MAX_GRAVITY = 1e3  # m/s^2, every component
MAX_POSITION = 1e6  # finite joint limits (rad, or units of x for prismatic joints)
MAX_LIMIT_RATE = 1e12  # finite velocity and effort limits (.inf = unlimited)
MAX_AXIS = 1e6  # joint axis components (a direction: larger ones overflow its norm)

#: Limits on a description document (YAML or URDF; file, parameter or topic), checked before
#: or while parsing so that no input costs more than a bounded time and memory.  The largest
#: URDF of example-robot-data (tiago_dual: 211 KB, 3,851 elements, depth 7) is 50x, 25x and
#: 4x inside them.
MAX_DESCRIPTION_BYTES = 10_000_000  # bytes of the document (UTF-8)
MAX_DESCRIPTION_ELEMENTS = 100_000  # XML elements of a URDF
MAX_DESCRIPTION_DEPTH = 32  # nesting levels (XML elements, YAML collections)


class RobotDescriptionError(ValueError):
    """Invalid robot description; the message names the file, body and field.  Always one
    line of at most MAX_ERROR_LINE characters (validation.bounded_line)."""

    def __init__(self, message: str):
        super().__init__(bounded_line(message))


def check_description_size(text: str, source) -> None:
    """RobotDescriptionError if `text` is larger than MAX_DESCRIPTION_BYTES (checked before
    any parsing: a 50 MB document is refused by its length alone)."""
    size = len(text) if text.isascii() else len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(
            f"{source}: the robot description is larger than {MAX_DESCRIPTION_BYTES} bytes "
            f"({size} bytes)"
        )


def read_description_text(path) -> str:
    """The text of a description file: a regular file only (a FIFO, a device such as
    /dev/zero or a folder is refused without waiting on or reading it), at most
    MAX_DESCRIPTION_BYTES read, UTF-8; RobotDescriptionError naming the file otherwise."""
    path = Path(path)
    try:
        kind = os.stat(path).st_mode
        if not stat.S_ISREG(kind):
            raise RobotDescriptionError(
                f"{path}: cannot read robot description: not a regular file ({_file_kind(kind)})"
            )
        # O_NONBLOCK: should the path become a FIFO after the stat, open() does not wait
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(descriptor, "rb") as stream:
            if not stat.S_ISREG(os.fstat(stream.fileno()).st_mode):
                raise RobotDescriptionError(
                    f"{path}: cannot read robot description: not a regular file"
                )
            data = stream.read(MAX_DESCRIPTION_BYTES + 1)
    except OSError as error:
        raise RobotDescriptionError(f"{path}: cannot read robot description: {error}") from None
    if len(data) > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(
            f"{path}: the robot description is larger than {MAX_DESCRIPTION_BYTES} bytes"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise RobotDescriptionError(f"{path}: cannot read robot description: {error}") from None


def _file_kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a file"


def check_nesting(data, source) -> None:
    """RobotDescriptionError if parsed YAML nests lists / mappings deeper than
    MAX_DESCRIPTION_DEPTH (iterative: no recursion however deep the input)."""
    stack = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            children = list(value.values())
        elif isinstance(value, list):
            children = value
        else:
            continue
        if depth > MAX_DESCRIPTION_DEPTH:
            raise RobotDescriptionError(
                f"{source}: invalid description: nested deeper than {MAX_DESCRIPTION_DEPTH} levels"
            )
        stack.extend((child, depth + 1) for child in children)


@dataclass(frozen=True)
class BodyDescription:
    """One moving body i and the joint i that connects it to its parent (all validated).

    parent: index of the parent body among the moving bodies, -1 for the root E_0.
    axis: unit joint axis in the body frame; rotation/origin: the body frame in the parent
    frame at q_i = 0; length: the prismatic normalisation l (1.0 for revolute joints).
    """

    name: str
    parent: int
    joint_name: str
    joint_type: str
    axis: np.ndarray
    origin: np.ndarray
    rotation: np.ndarray
    length: float
    lower: float
    upper: float
    velocity: float
    effort: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    # the joint's own forces, not in the model's equations; the simulated plant applies them
    # (rhothetaphi_model.joint_dynamics)
    damping: float = 0.0  # viscous joint damping (N m s/rad or N s/m per unit q/s)
    friction: float = 0.0  # Coulomb joint friction (N m or N)
    # (leader joint name, multiplier, offset): q_i = multiplier q_leader + offset, or None
    mimic: tuple | None = None


@dataclass(frozen=True)
class FrameDescription:
    """A named frame fixed on a body (e.g. a URDF link merged through fixed joints).

    parent: index of the body among the moving bodies, -1 for the root E_0; origin, rotation:
    the frame in that body's frame.
    """

    name: str
    parent: int
    parent_name: str
    origin: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class RobotDescription:
    """A validated tree: gravity in the root frame, root name, moving bodies in joint order,
    and the named frames fixed on bodies (optional)."""

    name: str
    gravity: np.ndarray
    root_name: str
    bodies: tuple
    source: str = "<memory>"
    frames: tuple = ()


def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_rpy(rotation) -> np.ndarray:
    """(roll, pitch, yaw) with rpy_matrix(rpy) = rotation (a proper rotation matrix).

    pitch in [-pi/2, pi/2]; at gimbal lock (cos pitch = 0) yaw = 0 and roll takes the rest.
    """
    r = np.asarray(rotation, dtype=float)
    cos_pitch = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cos_pitch)
    if cos_pitch > 1e-10:
        return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])
    # R = Ry(+-pi/2) Rx(roll): r[0, 1] = sin(pitch) sin(roll), r[1, 1] = cos(roll)
    return np.array([math.atan2(math.copysign(1.0, pitch) * r[0, 1], r[1, 1]), pitch, 0.0])


class _Context:
    """Formats errors as '<file>: body <name>: field <field>: <problem>'."""

    def __init__(self, source: str):
        self.source = source

    def error(self, problem: str, body=None, field=None) -> RobotDescriptionError:
        where = [self.source]
        if body is not None:
            # a body name, or (kind, name) for other named elements ("frame", "joint", ...)
            kind, name = body if isinstance(body, tuple) else ("body", body)
            where.append(f"{kind} {name!r}")
        if field is not None:
            where.append(f"field {field!r}")
        return RobotDescriptionError(": ".join(where) + ": " + problem)

    def number(self, value, body, field, allow_inf=False, maximum=None) -> float:
        """A float; finite (or +-inf if allow_inf) and |value| <= maximum when finite."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(f"must be a number, got {value!r}", body, field)
        try:
            value = float(value)
        except OverflowError:
            raise self.error(
                f"number too large ({len(str(abs(value)))} digits)", body, field
            ) from None
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            raise self.error(f"must be finite, got {value}", body, field)
        if maximum is not None and math.isfinite(value) and abs(value) > maximum:
            unlimited = " or .inf" if allow_inf else ""
            raise self.error(
                f"must be <= {maximum:g} in magnitude{unlimited}, got {value}", body, field
            )
        return value

    def vector3(self, value, body, field, maximum=None) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.error(f"must be a list of 3 numbers, got {value!r}", body, field)
        return np.array(
            [self.number(v, body, f"{field}[{i}]", maximum=maximum) for i, v in enumerate(value)]
        )

    def fields(self, mapping, required, optional, body, field=None):
        what = "body" if field is None else field
        if not isinstance(mapping, dict):
            raise self.error(f"{what} must be a mapping, got {mapping!r}", body, field)
        prefix = "" if field is None else f"{field}."
        for key in sorted(required - mapping.keys()):
            raise self.error("missing field", body, prefix + key)
        for key in sorted(mapping.keys() - required - optional, key=str):
            raise self.error("unknown field", body, prefix + str(key))


def _inertia(context: _Context, value, body) -> np.ndarray:
    field = "inertia"
    if isinstance(value, dict):
        context.fields(value, set(_INERTIA_REQUIRED), set(_INERTIA_OPTIONAL), body, field)
        get = {
            key: context.number(value.get(key, 0.0), body, f"{field}.{key}", maximum=MAX_INERTIA)
            for key in _INERTIA_REQUIRED + _INERTIA_OPTIONAL
        }
        matrix = np.array(
            [
                [get["ixx"], get["ixy"], get["ixz"]],
                [get["ixy"], get["iyy"], get["iyz"]],
                [get["ixz"], get["iyz"], get["izz"]],
            ]
        )
    elif isinstance(value, (list, tuple)) and len(value) == 3:
        rows = []
        for r, row in enumerate(value):
            if not isinstance(row, (list, tuple)) or len(row) != 3:
                raise context.error(f"row {r} must be 3 numbers, got {row!r}", body, field)
            rows.append(
                [
                    context.number(v, body, f"{field}[{r}][{c}]", maximum=MAX_INERTIA)
                    for c, v in enumerate(row)
                ]
            )
        matrix = np.array(rows)
    else:
        raise context.error(
            "must be a mapping {ixx, iyy, izz, ixy, ixz, iyz} or a 3x3 list", body, field
        )
    scale = max(1.0, float(np.abs(matrix).max()))
    tolerance = 1e-12 * scale
    if np.abs(matrix - matrix.T).max() > tolerance:
        raise context.error(f"inertia tensor is not symmetric: {matrix.tolist()}", body, field)
    matrix = 0.5 * (matrix + matrix.T)
    moments = np.linalg.eigvalsh(matrix)
    if moments.min() < -tolerance:
        raise context.error(
            f"inertia tensor is not positive semi-definite (principal moments {moments.tolist()})",
            body,
            field,
        )
    total = moments.sum()
    for moment in moments:
        if moment > total - moment + tolerance:
            raise context.error(
                f"principal moments {moments.tolist()} violate the triangle inequality "
                f"(each must be <= the sum of the other two)",
                body,
                field,
            )
    return matrix


def _joint(context: _Context, joint, body) -> dict:
    context.fields(joint, _JOINT_REQUIRED, _JOINT_OPTIONAL, body, "joint")
    name = joint["name"]
    if not isinstance(name, str) or not name:
        raise context.error(f"must be a non-empty string, got {name!r}", body, "joint.name")
    joint_type = joint["type"]
    if joint_type not in JOINT_TYPES:
        raise context.error(
            f"unknown joint type {joint_type!r} (expected one of {JOINT_TYPES})",
            body,
            "joint.type",
        )
    axis = context.vector3(joint["axis"], body, "joint.axis")
    if np.abs(axis).max() > MAX_AXIS:
        raise context.error(
            f"components must be <= {MAX_AXIS:g} in magnitude (a direction; larger ones "
            f"overflow its norm), got {axis.tolist()}",
            body,
            "joint.axis",
        )
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise context.error("zero joint axis", body, "joint.axis")
    origin = context.vector3(joint["origin"], body, "joint.origin", maximum=MAX_LENGTH)
    rpy = context.vector3(joint.get("rpy", [0.0, 0.0, 0.0]), body, "joint.rpy")
    if joint_type == "prismatic":
        if "length" not in joint:
            raise context.error("missing field (prismatic normalisation l)", body, "joint.length")
        length = context.number(joint["length"], body, "joint.length", maximum=MAX_LENGTH)
        if length <= 0.0:
            raise context.error(f"must be > 0, got {length}", body, "joint.length")
    else:
        if "length" in joint:
            raise context.error("only prismatic joints have a length", body, "joint.length")
        length = 1.0
    lower = context.number(
        joint["lower"], body, "joint.lower", allow_inf=True, maximum=MAX_POSITION
    )
    upper = context.number(
        joint["upper"], body, "joint.upper", allow_inf=True, maximum=MAX_POSITION
    )
    if lower > upper:
        raise context.error(f"lower limit {lower} > upper limit {upper}", body, "joint.lower")
    if lower == math.inf or upper == -math.inf:
        raise context.error("empty joint range", body, "joint.lower")
    limits = {}
    for key in ("velocity", "effort"):
        limits[key] = context.number(
            joint[key], body, f"joint.{key}", allow_inf=True, maximum=MAX_LIMIT_RATE
        )
        if limits[key] <= 0.0:
            raise context.error(f"must be > 0, got {limits[key]}", body, f"joint.{key}")
    for key in ("damping", "friction"):
        limits[key] = context.number(joint.get(key, 0.0), body, f"joint.{key}")
        if limits[key] < 0.0:
            raise context.error(f"must be >= 0, got {limits[key]}", body, f"joint.{key}")
    if "mimic" in joint:
        mimic = joint["mimic"]
        context.fields(mimic, _MIMIC_FIELDS, _MIMIC_OPTIONAL, body, "joint.mimic")
        leader = mimic["joint"]
        if not isinstance(leader, str) or not leader:
            raise context.error(f"must be a joint name, got {leader!r}", body, "joint.mimic.joint")
        limits["mimic"] = (
            leader,
            context.number(mimic.get("multiplier", 1.0), body, "joint.mimic.multiplier"),
            context.number(mimic.get("offset", 0.0), body, "joint.mimic.offset"),
        )
    return dict(
        joint_name=name,
        joint_type=joint_type,
        axis=axis / norm,
        origin=origin,
        rotation=rpy_matrix(rpy),
        length=length,
        lower=lower,
        upper=upper,
        **limits,
    )


def parse_robot_description(data, source: str = "<memory>") -> RobotDescription:
    """Validate a parsed YAML mapping and return a RobotDescription (or raise)."""
    context = _Context(str(source))
    if not isinstance(data, dict):
        raise context.error(f"top level must be a mapping, got {type(data).__name__}")
    context.fields(data, _TOP_FIELDS, _TOP_OPTIONAL, None, None)
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise context.error(f"must be a non-empty string, got {name!r}", field="name")
    gravity = context.vector3(data["gravity"], None, "gravity", maximum=MAX_GRAVITY)
    bodies = data["bodies"]
    if not isinstance(bodies, list) or not bodies:
        raise context.error("must be a non-empty list of bodies", field="bodies")

    names = []
    for index, body in enumerate(bodies):
        if not isinstance(body, dict):
            raise context.error(f"bodies[{index}] must be a mapping, got {body!r}")
        if "name" not in body:
            raise context.error(f"bodies[{index}]: missing field", field="name")
        body_name = body["name"]
        if not isinstance(body_name, str) or not body_name:
            raise context.error(f"bodies[{index}]: must be a non-empty string", field="name")
        if body_name in names:
            raise context.error("duplicate body name", body_name, "name")
        if "parent" not in body:
            raise context.error("missing field (null for the root)", body_name, "parent")
        names.append(body_name)

    roots = [body["name"] for body in bodies if body["parent"] is None]
    if not roots:
        raise context.error("no root body (exactly one body must have parent: null)")
    if len(roots) > 1:
        raise context.error(
            f"two roots: {roots} all have parent: null (exactly one root allowed)",
            roots[1],
            "parent",
        )
    root_name = roots[0]
    parents = {}
    for body in bodies:
        parent = body["parent"]
        if parent is None:
            continue
        if not isinstance(parent, str) or parent not in names:
            raise context.error(f"unknown parent {parent!r}", body["name"], "parent")
        if parent == body["name"]:
            raise context.error("cycle: a body cannot be its own parent", body["name"], "parent")
        parents[body["name"]] = parent
    for body_name in parents:
        chain = [body_name]
        while chain[-1] != root_name:
            chain.append(parents[chain[-1]])
            if chain[-1] in chain[:-1]:
                cycle = " -> ".join(chain[chain.index(chain[-1]) :])
                raise context.error(f"cycle in the tree: {cycle}", body_name, "parent")

    moving = [body for body in bodies if body["parent"] is not None]
    moving_names = [body["name"] for body in moving]
    joint_names = set()
    parsed = []
    for body in bodies:
        body_name = body["name"]
        if body["parent"] is None:
            context.fields(body, _ROOT_FIELDS, set(), body_name)
            continue
        context.fields(body, _BODY_FIELDS, set(), body_name)
        joint = _joint(context, body["joint"], body_name)
        if joint["joint_name"] in joint_names:
            raise context.error(
                f"duplicate joint name {joint['joint_name']!r}", body_name, "joint.name"
            )
        joint_names.add(joint["joint_name"])
        mass = context.number(body["mass"], body_name, "mass", maximum=MAX_MASS)
        if mass < 0.0:
            raise context.error(f"negative mass {mass}", body_name, "mass")
        parent = body["parent"]
        parsed.append(
            BodyDescription(
                name=body_name,
                parent=-1 if parent == root_name else moving_names.index(parent),
                mass=mass,
                com=context.vector3(body["com"], body_name, "com", maximum=MAX_LENGTH),
                inertia=_inertia(context, body["inertia"], body_name),
                **joint,
            )
        )
    if not parsed:
        raise context.error("no moving body (the tree has only its root)", field="bodies")
    _check_mimics(context, parsed)
    frames = _frames(context, data.get("frames", []), names, root_name, moving_names)
    return RobotDescription(
        name=name,
        gravity=gravity,
        root_name=root_name,
        bodies=tuple(parsed),
        source=str(source),
        frames=frames,
    )


def _check_mimics(context: _Context, bodies) -> None:
    """Every mimic leader is another joint; chains of mimics end at an independent joint."""
    leaders = {b.joint_name: (b.mimic[0] if b.mimic else None) for b in bodies}
    for b in bodies:
        if b.mimic is None:
            continue
        if b.mimic[0] not in leaders:
            raise context.error(f"unknown joint {b.mimic[0]!r}", b.name, "joint.mimic.joint")
        chain = [b.joint_name]
        while leaders[chain[-1]] is not None:
            chain.append(leaders[chain[-1]])
            if chain[-1] in chain[:-1]:
                raise context.error(
                    f"mimic cycle: {' -> '.join(chain)}", b.name, "joint.mimic.joint"
                )


def _frames(context: _Context, frames, body_names, root_name, moving_names) -> tuple:
    """Validate the optional ``frames`` list: {name, parent (a body), origin, rpy}."""
    if not isinstance(frames, list):
        raise context.error(f"must be a list of frames, got {frames!r}", field="frames")
    parsed, names = [], set(body_names)
    for index, frame in enumerate(frames):
        where = f"frames[{index}]"
        if not isinstance(frame, dict):
            raise context.error(f"{where} must be a mapping, got {frame!r}", field="frames")
        name = frame.get("name")
        if not isinstance(name, str) or not name:
            raise context.error(f"{where}: must be a non-empty string", field="frames.name")
        label = ("frame", name)
        if name in names:
            raise context.error("duplicate name (bodies and frames share names)", label, "name")
        names.add(name)
        context.fields(frame, _FRAME_FIELDS, _FRAME_OPTIONAL, label, None)
        parent = frame["parent"]
        if not isinstance(parent, str) or parent not in body_names:
            raise context.error(f"unknown body {parent!r}", label, "parent")
        parsed.append(
            FrameDescription(
                name=name,
                parent=-1 if parent == root_name else moving_names.index(parent),
                parent_name=parent,
                origin=context.vector3(frame["origin"], label, "origin"),
                rotation=rpy_matrix(context.vector3(frame.get("rpy", [0.0] * 3), label, "rpy")),
            )
        )
    return tuple(parsed)


def read_robot_description(path) -> RobotDescription:
    """Read and validate a YAML robot description file."""
    path = Path(path)
    text = read_description_text(path)
    try:
        data = yaml_loading.safe_load(text)
    except yaml_loading.YAMLError as error:
        raise RobotDescriptionError(
            f"{path}: invalid YAML: {yaml_loading.error_line(error)}"
        ) from None
    except RecursionError:
        raise RobotDescriptionError(f"{path}: invalid YAML: nested too deeply") from None
    except ValueError as error:  # e.g. an integer of more than 4300 digits
        raise RobotDescriptionError(f"{path}: invalid YAML: {error}") from None
    check_nesting(data, path)
    return parse_robot_description(data, source=str(path))
