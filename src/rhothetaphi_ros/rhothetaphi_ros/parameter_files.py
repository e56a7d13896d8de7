"""ROS 2 parameter files (`<node>: ros__parameters: ...`) and where the packaged ones are.

The same YAML files configure the nodes and the offline loop.  Nested dictionaries are
flattened to dotted names, as rclpy does (`damping: {mode: critical}` -> "damping.mode").
"""

from __future__ import annotations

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
        raise ParameterFileError(path, f"not valid YAML: {error}") from error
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
