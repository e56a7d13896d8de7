"""Read any rosbag2 bag (MCAP or sqlite3) without ROS, typing messages from the bag itself.

Types come first from the definitions the bag carries (each connection's ``ros2msg`` or
``ros2idl`` text, as written by this project's recorder and by ``ros2 bag record`` since
Iron); a type the bag does not define falls back to rosbags' standard Jazzy types, then to an
installed ``.msg`` file (:class:`~rhothetaphi_recording.bag_types.DefinitionResolver`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from rhothetaphi_recording.bag_types import (
    DefinitionResolver,
    TypeDefinitionError,
    builtin_typestore,
)

_IDL_SEPARATOR = "=" * 80 + "\n"


class BagError(RuntimeError):
    """A bag cannot be opened or lacks what was asked of it (the message names bag and topic)."""


def types_defined_in_bag(connections: list[Connection]) -> dict:
    """Parse trees of every type whose definition the bag's connections carry."""
    types: dict = {}
    for connection in connections:
        msgdef = connection.msgdef
        if msgdef.format == MessageDefinitionFormat.MSG and msgdef.data:
            types.update(get_types_from_msg(msgdef.data, connection.msgtype))
        elif msgdef.format == MessageDefinitionFormat.IDL and msgdef.data:
            if msgdef.data.startswith(f"{_IDL_SEPARATOR}IDL: "):
                for part in msgdef.data.split(_IDL_SEPARATOR)[1:]:
                    types.update(get_types_from_idl(part.split("\n", 1)[1]))
            else:
                types.update(get_types_from_idl(msgdef.data))
    return types


def typestore_for_bag(connections: list[Connection]) -> Typestore:
    """A typestore able to deserialise every connection: bag definitions first, then fallbacks.

    Raises :class:`BagError` naming the type when no source defines it.
    """
    types = types_defined_in_bag(connections)
    for name, fielddefs in builtin_typestore().fielddefs.items():
        types.setdefault(name, fielddefs)
    missing = sorted({c.msgtype for c in connections} - types.keys())
    if missing:
        resolver = DefinitionResolver()
        for msgtype in missing:
            try:
                resolver.definition(msgtype)
            except TypeDefinitionError as err:
                raise BagError(f"the bag does not define {msgtype} and {err}") from err
        for name, fielddefs in resolver.typestore.fielddefs.items():
            types.setdefault(name, fielddefs)
    store = get_typestore(Stores.EMPTY)
    store.register(types)
    return store


def read_topics(
    bag_path: Path | str, topics: list[str], optional: tuple[str, ...] = ()
) -> Iterator[tuple[str, int, object]]:
    """Yield ``(topic, log_time_ns, message)`` for the named topics, in log-time order, and
    for those of `optional` that the bag has.

    Raises :class:`BagError` when the bag cannot be opened or a topic of `topics` is absent.
    """
    bag_path = Path(bag_path)
    if not bag_path.exists():
        raise BagError(f"bag {bag_path} does not exist")
    try:
        reader = Reader(bag_path)
        reader.open()
    except Exception as err:  # rosbags raises ReaderError and friends
        from rhothetaphi_recording.bag_reindex import bag_damage

        damage = bag_damage(bag_path)
        if damage is not None:
            raise BagError(
                f"cannot open bag {bag_path}: {damage}; its recorder was probably killed: "
                f"run `recorder --reindex {bag_path}` to make it readable"
            ) from err
        raise BagError(f"cannot open bag {bag_path}: {err}") from err
    try:
        present = {c.topic for c in reader.connections}
        absent = [t for t in topics if t not in present]
        if absent:
            raise BagError(
                f"bag {bag_path} has no topic {', '.join(absent)} "
                f"(it has {', '.join(sorted(present)) or 'no topics'})"
            )
        wanted = set(topics) | set(optional)
        connections = [c for c in reader.connections if c.topic in wanted]
        store = typestore_for_bag(connections)
        for connection, timestamp, rawdata in reader.messages(connections=connections):
            yield connection.topic, timestamp, store.deserialize_cdr(rawdata, connection.msgtype)
    finally:
        reader.close()
