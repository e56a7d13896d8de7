"""Message definitions for rosbag2 bags, without ROS: find, register and render them.

A rosbag2 bag is readable by anyone only when every connection carries the full text of its
message type (``ros2msg`` encoding: the type's own fields followed by every nested type, e.g.
``std_msgs/Header`` and ``builtin_interfaces/Time``).  This module builds that text for any
type name:

1. types rosbags already knows (the standard ROS 2 Jazzy interfaces),
2. else the ``.msg`` file installed by the type's package (``share/<pkg>/msg/<Name>.msg`` under
   ``AMENT_PREFIX_PATH`` or this Python prefix), parsed with ``rosbags.typesys``,
3. else the field table of the generated Python class (``_fields_and_field_types``), so even a
   type whose ``.msg`` file is not installed is recorded with a usable definition.

Nested types are resolved the same way, recursively.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

#: Message-type names look like ``pkg/msg/Name`` (ROS 2) or ``pkg/Name`` (short form).
_TYPE_NAME = re.compile(
    r"^(?P<pkg>[A-Za-z][A-Za-z0-9_]*)/(?:msg/)?(?P<name>[A-Za-z][A-Za-z0-9_]*)$"
)

#: IDL base type names used by rosidl's Python field tables, with their .msg spelling.
_IDL_TO_MSG = {
    "boolean": "bool",
    "octet": "byte",
    "char": "char",
    "float": "float32",
    "double": "float64",
    "long double": "float64",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "string": "string",
    "wstring": "wstring",
}


class TypeDefinitionError(LookupError):
    """A message type's definition could not be found or parsed (the message names the type)."""


def normalise_type_name(msgtype: str) -> str:
    """Return ``pkg/msg/Name`` for ``pkg/msg/Name`` or ``pkg/Name``; raise on anything else."""
    match = _TYPE_NAME.match(msgtype)
    if not match:
        raise TypeDefinitionError(f"message type {msgtype!r} is not of the form pkg/msg/Name")
    return f"{match['pkg']}/msg/{match['name']}"


def builtin_typestore() -> Typestore:
    """A typestore holding rosbags' copy of the standard ROS 2 Jazzy message types."""
    return get_typestore(Stores.ROS2_JAZZY)


def share_prefixes() -> list[Path]:
    """Install prefixes whose ``share/`` may hold ``.msg`` files, most specific first."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix))
    unique: list[Path] = []
    for prefix in prefixes:
        if prefix not in unique:
            unique.append(prefix)
    return unique


def find_msg_file(msgtype: str, prefixes: list[Path] | None = None) -> Path | None:
    """Path of the installed ``.msg`` file of ``msgtype``, or None when no prefix has it."""
    pkg, _, name = normalise_type_name(msgtype).split("/")
    for prefix in share_prefixes() if prefixes is None else prefixes:
        candidate = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    return None


def _idl_field_to_msg(idl_type: str) -> str:
    """Translate one rosidl Python field type (``sequence<double, 3>``, ...) to .msg syntax."""
    idl_type = idl_type.strip()
    match = re.fullmatch(r"sequence<(.+?)(?:,\s*(\d+))?>", idl_type)
    if match:
        inner = _idl_field_to_msg(match[1])
        return f"{inner}[<={match[2]}]" if match[2] else f"{inner}[]"
    match = re.fullmatch(r"(.+)\[(\d+)\]", idl_type)
    if match:
        return f"{_idl_field_to_msg(match[1])}[{match[2]}]"
    match = re.fullmatch(r"(w?string)<(\d+)>", idl_type)
    if match:
        return f"{match[1]}<={match[2]}"
    if idl_type in _IDL_TO_MSG:
        return _IDL_TO_MSG[idl_type]
    if "/" in idl_type:
        return idl_type
    raise TypeDefinitionError(f"unknown field type {idl_type!r} in a generated message class")


def msg_text_from_python_class(msgtype: str) -> str | None:
    """Rebuild ``.msg`` text from the generated Python class, or None when it is not importable.

    Constants are not in the class's field table, so they are missing from the text; they do
    not affect the serialised form, so a bag written with this text still deserialises.
    """
    pkg, _, name = normalise_type_name(msgtype).split("/")
    try:
        module = importlib.import_module(f"{pkg}.msg")
        cls = getattr(module, name)
        fields = cls.get_fields_and_field_types()
    except (ImportError, AttributeError):
        return None
    return "".join(f"{_idl_field_to_msg(kind)} {field}\n" for field, kind in fields.items())


def _referenced_types(fielddefs: tuple) -> set[str]:
    """Names of the complex types a parsed field list refers to (rosbags Nodetype tree)."""
    names: set[str] = set()

    def visit(desc: tuple) -> None:
        nodetype, detail = desc
        if nodetype.name == "NAME":
            names.add(detail)
        elif nodetype.name in {"ARRAY", "SEQUENCE"}:
            visit(detail[0])

    for _field, desc in fielddefs[1]:
        visit(desc)
    return names


class DefinitionResolver:
    """Resolves message types to full ``ros2msg`` definitions and RIHS01 hashes.

    One resolver keeps one typestore: the built-in types plus every type it registered, so a
    type is looked up once.  ``prefixes`` overrides where ``.msg`` files are searched.
    """

    def __init__(self, prefixes: list[Path] | None = None) -> None:
        self.typestore = builtin_typestore()
        self.prefixes = prefixes
        #: Where each registered non-built-in type came from (file path or 'python class').
        self.sources: dict[str, str] = {}

    def _register(self, msgtype: str, chain: tuple[str, ...]) -> None:
        if msgtype in self.typestore.fielddefs:
            return
        if msgtype in chain:
            raise TypeDefinitionError(f"message type {msgtype} contains itself")
        path = find_msg_file(msgtype, self.prefixes)
        if path is not None:
            text, source = path.read_text(encoding="utf-8"), str(path)
        else:
            text, source = msg_text_from_python_class(msgtype), "generated Python class"
        if text is None:
            raise TypeDefinitionError(
                f"no definition found for message type {msgtype}: not a standard type, no "
                f"share/{msgtype.split('/')[0]}/msg/{msgtype.split('/')[-1]}.msg under "
                f"{[str(p) for p in (self.prefixes or share_prefixes())]}, and its Python "
                "module is not importable (source the workspace that builds it)"
            )
        try:
            types = get_types_from_msg(text, msgtype)
        except Exception as err:  # rosbags raises several parser error types
            raise TypeDefinitionError(f"cannot parse {source} for {msgtype}: {err}") from err
        for nested in sorted(_referenced_types(types[msgtype])):
            self._register(normalise_type_name(nested), (*chain, msgtype))
        self.typestore.register(types)
        self.sources[msgtype] = source

    def definition(self, msgtype: str) -> tuple[str, str]:
        """Return ``(msgdef, rihs01)`` for ``msgtype``: the full ros2msg text and its hash."""
        msgtype = normalise_type_name(msgtype)
        self._register(msgtype, ())
        msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        return msgdef, self.typestore.hash_rihs01(msgtype)
