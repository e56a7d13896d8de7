"""ROS 2 parameter files (`<node>: ros__parameters: ...`) and where the packaged ones are.

The same YAML files configure the nodes and the offline loop.  Nested dictionaries are
flattened to dotted names, as rclpy does (`damping: {mode: critical}` -> "damping.mode").
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from pathlib import Path

from rhothetaphi_model.paths import package_file

from rhothetaphi_model import yaml_loading


class ParameterFileError(ValueError):
    """A parameter file that cannot be read; names the file (and the parameter if any)."""

    def __init__(self, path, message: str, parameter: str | None = None):
        where = f"{path}" + (f": parameter {parameter!r}" if parameter else "")
        super().__init__(f"{where}: {message}")
        self.path = str(path)
        self.parameter = parameter


#: The package that installs the nodes' parameter files (share/rhothetaphi_bringup/config).
CONFIG_PACKAGE = "rhothetaphi_bringup"


def packaged_config_file(name: str) -> Path:
    """`config/<name>` of rhothetaphi_bringup (source tree first, then its share folder).

    What the commands use when no parameter file is given, wherever they are started from;
    found by rhothetaphi_model.paths.package_file (the one search for shipped files: no
    import of rhothetaphi_bringup).
    """
    return package_file(CONFIG_PACKAGE, Path("config") / name)


def flatten(params: Mapping, prefix: str = "") -> dict:
    """{'damping': {'mode': 'x'}} -> {'damping.mode': 'x'}."""
    flat = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def read_ros_parameters(path, node_name: str) -> dict:
    """Flat ros__parameters of node_name (or of the file's only node).

    As rcl does, every section that applies to the node ('/**', '<node>', '/<node>') is used,
    merged in file order (a later section overrides an earlier one).
    """
    path = Path(path)
    try:
        document = yaml_loading.safe_load(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise ParameterFileError(path, f"cannot read: {error.strerror}") from error
    except UnicodeDecodeError as error:
        raise ParameterFileError(path, f"not UTF-8 text: {error}") from error
    except yaml_loading.YAMLError as error:
        raise ParameterFileError(
            path, f"not valid YAML: {yaml_loading.error_line(error)}"
        ) from error
    if not isinstance(document, Mapping) or not document:
        raise ParameterFileError(path, "expected '<node>: ros__parameters: {...}'")
    applies = {node_name, f"/{node_name}", "/**"}
    keys = [k for k in document if k in applies]
    if not keys:
        if len(document) != 1:
            raise ParameterFileError(
                path, f"no section for node {node_name!r} (found {', '.join(map(str, document))})"
            )
        keys = list(document)
    merged = {}
    for key in keys:
        section = document[key]
        if not isinstance(section, Mapping) or not isinstance(
            section.get("ros__parameters"), Mapping
        ):
            raise ParameterFileError(path, f"section {key!r} has no 'ros__parameters' mapping")
        merged.update(flatten(section["ros__parameters"]))
    return merged


# ---- the ROS arguments of a node process, checked before rcl parses them ---------------------

#: ROS arguments (between --ros-args and --) that take a value (rcl_arguments.c).
_VALUED_ROS_ARGUMENTS = frozenset(
    {
        "-r",
        "--remap",
        "-p",
        "--param",
        "--params-file",
        "-e",
        "--enclave",
        "--log-level",
        "--log-file-name",
        "--log-config-file",
    }
)
#: Largest parameter file read (a URDF given as a parameter file is a few hundred KB).
MAX_PARAMETER_FILE_BYTES = 64 * 1024 * 1024

#: The plain scalars rcl reads as bools (rcl_yaml_param_parser: YAML 1.1 spellings).
_BOOLEANS = frozenset(
    (
        *("Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"),
        *("N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"),
    )
)


def _rcl_scalar_type(node) -> str:
    """The type rcl's parameter parser gives a YAML scalar (rcl_yaml_param_parser get_value):
    quoted -> string; else bool, integer (strtol), double (strtod, .inf, .nan) or string."""
    if node.style in ("'", '"'):
        return "string"
    text = node.value
    if text in _BOOLEANS:
        return "bool"
    try:
        if -(2**63) <= int(text, 10) < 2**63:  # beyond: strtol's ERANGE, then strtod
            return "integer"
    except ValueError:
        pass
    if text.lower() in (".inf", "-.inf", "+.inf", ".nan"):
        return "double"
    try:
        value = abs(float(text))
    except ValueError:
        return "string"
    # strtod's ERANGE (overflow, or underflow to a subnormal or zero): rcl takes the text
    underflow = value < sys.float_info.min and any(c in "123456789" for c in text.split("e")[0])
    return "string" if math.isinf(value) or underflow else "double"


def _check_yaml_features(text: str, where) -> None:
    """Refuse anchors and aliases (rcl's parser has none) with the line, as ParameterFileError."""
    import yaml

    try:
        for event in yaml.parse(text):
            anchor = getattr(event, "anchor", None)
            if anchor is not None:
                kind = "alias *" if isinstance(event, yaml.AliasEvent) else "anchor &"
                raise ParameterFileError(
                    where,
                    f"YAML {kind}{anchor} at line {event.start_mark.line + 1}: rcl's parameter "
                    f"parser does not support anchors or aliases; write the values out",
                )
    except yaml.YAMLError as error:
        raise ParameterFileError(
            where, f"not valid YAML: {yaml_loading.error_line(error)}"
        ) from error


def _check_value(node, name: str, where) -> None:
    """A parameter value rcl can take: a scalar, or a sequence of scalars of one type."""
    import yaml

    if isinstance(node, yaml.ScalarNode):
        return
    if isinstance(node, yaml.MappingNode):
        raise ParameterFileError(where, "a mapping is not a parameter value", name)
    types = []
    for item in node.value:
        if not isinstance(item, yaml.ScalarNode):
            raise ParameterFileError(
                where,
                f"an array of arrays or mappings (line {item.start_mark.line + 1}): parameter "
                f"arrays hold bool, integer, double or string values",
                name,
            )
        types.append(_rcl_scalar_type(item))
    if len(set(types)) > 1:
        first = types[0]
        i = next(k for k, t in enumerate(types) if t != first)
        raise ParameterFileError(
            where,
            f"mixed-type array (line {node.start_mark.line + 1}): entry 0 is {_article(first)}, "
            f"entry {i} {_article(types[i])} ({node.value[i].value!r}); rcl needs one type, e.g. "
            f"write 10.0 rather than 10 in a double array",
            name,
        )


def _article(kind: str) -> str:
    return ("an " if kind[0] in "aeiou" else "a ") + kind


def _value_type(node) -> str:
    """rcl's type of a checked parameter value: 'double', 'array of string', ..."""
    import yaml

    if isinstance(node, yaml.ScalarNode):
        return _rcl_scalar_type(node)
    return f"array of {_rcl_scalar_type(node.value[0])}" if node.value else "empty array"


def _parameters(node, prefix: str, where, types: dict | None = None) -> None:
    import yaml

    if not isinstance(node, yaml.MappingNode):
        raise ParameterFileError(
            where, f"'ros__parameters' of {prefix or 'a section'} is not a mapping"
        )
    for key, value in node.value:
        name = f"{prefix}.{key.value}" if prefix else str(key.value)
        if isinstance(value, yaml.MappingNode):
            _parameters(value, name, where, types)
        else:
            _check_value(value, name, where)
            if types is not None:
                types[name] = (_value_type(value), value)


def _sections(node, path: tuple, where, found: list, types: dict | None = None) -> None:
    """Walk '<namespace>: <node>: ros__parameters:' levels; append each node path found."""
    import yaml

    if not isinstance(node, yaml.MappingNode):
        raise ParameterFileError(
            where, f"section {'/'.join(path)!r} is not a mapping (expected 'ros__parameters:')"
        )
    for key, value in node.value:
        if key.value == "ros__parameters":
            if not path:
                raise ParameterFileError(
                    where, "'ros__parameters' at the top level: put it under a node name"
                )
            found.append("/".join(path))
            section_types = None if types is None else types.setdefault("/".join(path), {})
            _parameters(value, "", where, section_types)
        else:
            _sections(value, (*path, str(key.value)), where, found, types)


def check_parameter_file(path, cwd=None, types: dict | None = None) -> list[str]:
    """Refuse, as ParameterFileError naming the file and the problem, what rcl's parameter
    parser would refuse with a traceback: a missing file (a relative path is resolved against
    the working directory, as rcl does), a directory or other non-regular file (a FIFO would
    hang), a file over MAX_PARAMETER_FILE_BYTES, text that is not UTF-8 or not YAML, YAML
    anchors or aliases, a top level that is not a mapping of node sections, a section without
    'ros__parameters', arrays of mixed types or of arrays.  Returns the node paths of the
    sections (e.g. 'simulator', '/**', 'ns/controller'); `types`, when given, gets
    {section: {parameter: (rcl's type, YAML node)}}."""
    import os

    import yaml

    given = Path(path)
    base = Path(cwd or os.getcwd())
    full = given if given.is_absolute() else base / given
    where = str(path)
    relative = "" if given.is_absolute() else f" (relative to the working directory {base})"
    try:
        status = full.stat()
    except FileNotFoundError:
        raise ParameterFileError(where, f"no such file{relative}") from None
    except OSError as error:
        raise ParameterFileError(where, f"cannot read: {error.strerror}") from error
    import stat

    if stat.S_ISDIR(status.st_mode):
        raise ParameterFileError(where, "is a directory, not a parameter file")
    if not stat.S_ISREG(status.st_mode):
        raise ParameterFileError(where, "not a regular file (a FIFO, device or socket)")
    if status.st_size > MAX_PARAMETER_FILE_BYTES:
        raise ParameterFileError(
            where, f"{status.st_size} bytes: larger than {MAX_PARAMETER_FILE_BYTES} bytes"
        )
    try:
        text = full.read_bytes().decode("utf-8")
    except OSError as error:
        raise ParameterFileError(where, f"cannot read: {error.strerror}") from error
    except UnicodeDecodeError as error:
        raise ParameterFileError(where, f"not UTF-8 text (byte {error.start})") from error
    _check_yaml_features(text, where)
    try:
        document = yaml.compose(text)
    except yaml.YAMLError as error:
        raise ParameterFileError(
            where, f"not valid YAML: {yaml_loading.error_line(error)}"
        ) from error
    if document is None:
        raise ParameterFileError(where, "empty: expected '<node>: ros__parameters: {...}'")
    if not isinstance(document, yaml.MappingNode):
        kind = "a list" if isinstance(document, yaml.SequenceNode) else "a single value"
        raise ParameterFileError(
            where, f"the top level is {kind}: expected '<node>: ros__parameters: {{...}}'"
        )
    found: list[str] = []
    _sections(document, (), where, found, types)
    return found


def _refuse_type_changes(files: list, cwd) -> None:
    """A parameter one file gives as one type and a later file (same section) as another:
    rcl merges both into one value of several types and the node takes one of them without
    a word (`publish_rate: 1e999` after the shipped `publish_rate: 500.0`: strtod overflows,
    so rcl reads a string, and the node ran at 500 Hz).  ParameterFileError naming both."""
    seen: dict = {}  # (section, parameter) -> (type, file)
    for path in files:
        types: dict = {}
        check_parameter_file(path, cwd, types)
        for section, parameters in types.items():
            key = "/" + section.strip("/")
            for name, (kind, node) in parameters.items():
                earlier = seen.get((key, name))
                if earlier is not None and earlier[0] != kind:
                    raise ParameterFileError(
                        path,
                        f"{section}: {name}: {_article(kind)} ({node.value!r} at line "
                        f"{node.start_mark.line + 1}) where {earlier[1]} gives "
                        f"{_article(earlier[0])}: rcl would keep one of the two without a "
                        f"word; write the same type (a number beyond a double's range, e.g. "
                        f"1e999, is a string to rcl)",
                        name,
                    )
                seen[(key, name)] = (kind, path)


def section_matches(section: str, node_name: str) -> bool:
    """True if a parameter-file section applies to a node named `node_name` (any namespace):
    '/**', a wildcard, '<node>', '/<node>' or '<namespace>/<node>'."""
    if "*" in section:
        return True
    return section.strip("/").split("/")[-1] == node_name


def _split_rule(text: str):
    name, separator, value = text.partition(":=")
    return (name, value) if separator else (None, None)


def check_ros_arguments(args, node_names, cwd=None) -> list[str]:
    """Check the ROS arguments of a process before rclpy.init parses them.

    Every --params-file (check_parameter_file) and every -p/--param NAME:=VALUE (the value
    must be YAML rcl can read) is checked; a problem raises ParameterFileError (one line
    naming the file or the rule and the problem).  Returns warnings: a file section that
    applies to none of `node_names` (after any ``-r __node:=NAME``), which rcl ignores.
    """
    import yaml

    names = list(node_names)
    files, rules, inside = [], [], False
    items = list(args or [])[1:]
    i = 0
    while i < len(items):
        item = items[i]
        if item == "--ros-args":
            inside = True
        elif item == "--":
            inside = False
        elif inside and item in _VALUED_ROS_ARGUMENTS:
            if i + 1 >= len(items):
                raise ParameterFileError(item, "no value follows it")
            value = items[i + 1]
            if item == "--params-file":
                files.append(value)
            elif item in ("-p", "--param"):
                rules.append(value)
            elif item in ("-r", "--remap"):
                target, new = _split_rule(value)
                if target == "__node":  # every node of the process renamed
                    names = [new for _ in names]
                elif target is not None and target.endswith(":__node"):  # one node renamed
                    old = target.removesuffix(":__node")
                    names = [new if name == old else name for name in names]
            i += 1
        i += 1
    for rule in rules:
        name, value = _split_rule(rule)
        where = f"-p {rule!r}"
        if name is None or not name:
            raise ParameterFileError(where, "expected NAME:=VALUE")
        _check_yaml_features(value, where)
        try:
            node = yaml.compose(value)
        except yaml.YAMLError as error:
            raise ParameterFileError(
                where, f"the value is not valid YAML: {yaml_loading.error_line(error)}"
            ) from error
        if node is not None:
            _check_value(node, name.split(":")[-1], where)
    _refuse_type_changes(files, cwd)
    warnings = []
    for path in files:
        for section in check_parameter_file(path, cwd):
            if not any(section_matches(section, name) for name in names):
                warnings.append(
                    f"{path}: section {section!r} matches no node of this process "
                    f"({', '.join(names)}): its parameters are ignored (a typo?)"
                )
    return warnings
