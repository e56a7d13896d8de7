"""``recorder --reindex BAG``: make a bag whose recorder died readable again (no ROS needed).

In the spirit of ``ros2 bag reindex``: metadata.yaml is rebuilt from the storage files
themselves.  rosbag2's reindex stops there because its MCAP reader can scan a file without a
summary; rosbags (and so ``plot``) cannot, so an MCAP file that has no footer is also
rewritten: every complete record up to the damage is recovered (schemas, channels, whole
chunks and the messages in them), written anew with a summary and footer, and the damaged
original is kept beside it as ``<name>.mcap.damaged``.  A sqlite3 file is opened read-write
once, which rolls back a transaction interrupted by the kill (SQLite's own hot-journal
recovery); its committed messages are then counted.

:func:`bag_damage` tells a reader (``plot``) why a bag needs reindexing.
"""

from __future__ import annotations

import mmap
import shutil
import sqlite3
import struct
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinition
from rosbags.interfaces import MessageDefinitionFormat as Format
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import DECOMPRESSORS
from rosbags.typesys import Stores, get_typestore

from rhothetaphi_recording.bag_writer import RecordingWriter, bagfile_information, write_metadata

MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x02, 0x03, 0x04, 0x05, 0x06
_IDL_SEPARATOR = "=" * 80 + "\n"


class ReindexError(RuntimeError):
    """The bag cannot be reindexed; the message names the bag and the reason."""


def storage_files(bag: Path) -> tuple[str, list[Path]]:
    """(storage identifier, the bag's storage files in name order)."""
    mcap = sorted(bag.glob("*.mcap"))
    db3 = sorted(bag.glob("*.db3"))
    if mcap and db3:
        raise ReindexError(f"bag {bag} holds both .mcap and .db3 files; which one is the bag?")
    if not mcap and not db3:
        raise ReindexError(f"bag {bag} has no .mcap or .db3 file")
    return ("mcap", mcap) if mcap else ("sqlite3", db3)


def bag_damage(bag: Path) -> str | None:
    """Why ``bag`` is not readable as it is and ``recorder --reindex`` would help, or None."""
    try:
        storage, files = storage_files(bag)
    except ReindexError:
        return None
    if not (bag / "metadata.yaml").exists():
        return "it has no metadata.yaml"
    if storage == "mcap":
        for path in files:
            with path.open("rb") as stream:
                stream.seek(0, 2)
                size = stream.tell()
                stream.seek(max(0, size - len(MCAP_MAGIC)))
                if size < 2 * len(MCAP_MAGIC) or stream.read() != MCAP_MAGIC:
                    return f"{path.name} ends without an MCAP footer (its writer did not close it)"
    else:
        for path in files:
            if path.with_name(path.name + "-journal").exists():
                return f"{path.name} has an interrupted transaction (its writer did not close it)"
    return None


# -- MCAP --------------------------------------------------------------------------------------


@dataclass
class _Channel:
    topic: str
    schema_id: int
    encoding: str
    metadata: dict[str, str]


@dataclass
class McapScan:
    """What a linear scan of an MCAP file found, up to its first incomplete record."""

    schemas: dict[int, tuple[str, str, str]] = field(default_factory=dict)  # name, enc, data
    channels: dict[int, _Channel] = field(default_factory=dict)
    #: (channel id, log time, payload) in file order
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    intact: bool = False
    valid_bytes: int = 0
    lost_bytes: int = 0


class _Cursor:
    def __init__(self, data, pos: int = 0) -> None:
        self.data, self.pos = data, pos

    def u16(self) -> int:
        self.pos += 2
        return struct.unpack_from("<H", self.data, self.pos - 2)[0]

    def u32(self) -> int:
        self.pos += 4
        return struct.unpack_from("<I", self.data, self.pos - 4)[0]

    def u64(self) -> int:
        self.pos += 8
        return struct.unpack_from("<Q", self.data, self.pos - 8)[0]

    def raw(self, size: int) -> bytes:
        self.pos += size
        if self.pos > len(self.data):
            raise ValueError("record overruns its container")
        return bytes(self.data[self.pos - size : self.pos])

    def string(self) -> str:
        return self.raw(self.u32()).decode()


def _records(data, pos: int, end: int):
    """(opcode, body start, body end) of each complete record in data[pos:end]."""
    while pos + 9 <= end:
        op = data[pos]
        length = struct.unpack_from("<Q", data, pos + 1)[0]
        body = pos + 9
        if body + length > end:
            return
        yield op, body, body + length
        pos = body + length


def _scan_record(data, op: int, body: int, body_end: int, scan: McapScan, top_level: bool):
    cursor = _Cursor(data, body)
    if op == _OP_SCHEMA:
        schema_id = cursor.u16()
        name, encoding = cursor.string(), cursor.string()
        scan.schemas[schema_id] = (name, encoding, cursor.raw(cursor.u32()).decode())
    elif op == _OP_CHANNEL:
        channel_id, schema_id = cursor.u16(), cursor.u16()
        topic, encoding = cursor.string(), cursor.string()
        metadata_end = cursor.u32() + cursor.pos
        metadata = {}
        while cursor.pos < metadata_end:
            key = cursor.string()
            metadata[key] = cursor.string()
        scan.channels[channel_id] = _Channel(topic, schema_id, encoding, metadata)
    elif op == _OP_MESSAGE:
        channel_id = cursor.u16()
        cursor.u32()  # sequence
        log_time = cursor.u64()
        cursor.u64()  # publish time
        scan.messages.append((channel_id, log_time, bytes(data[cursor.pos : body_end])))
    elif op == _OP_CHUNK and top_level:
        cursor.u64(), cursor.u64()  # message start and end time
        size = cursor.u64()
        cursor.u32()  # CRC of the uncompressed records (rosbags writes 0): not checked
        compression = cursor.string()
        payload = cursor.raw(cursor.u64())
        if compression not in DECOMPRESSORS:
            raise ReindexError(f"chunk compression {compression!r} is not supported")
        inner = DECOMPRESSORS[compression](payload, size)
        # A chunk is recovered whole or not at all (its records are parsed first).
        part = McapScan()
        if _scan_records(inner, 0, len(inner), part, top_level=False) != len(inner):
            raise ValueError("chunk records overrun the chunk")
        scan.schemas.update(part.schemas)
        scan.channels.update(part.channels)
        scan.messages.extend(part.messages)
    elif op == _OP_FOOTER and top_level:
        scan.intact = bytes(data[body_end : body_end + len(MCAP_MAGIC)]) == MCAP_MAGIC


def _scan_records(data, start: int, end: int, scan: McapScan, top_level: bool) -> int:
    """Collect schemas, channels and messages; return where the readable records end (at
    the first incomplete or malformed one)."""
    valid = start
    for op, body, body_end in _records(data, start, end):
        try:
            _scan_record(data, op, body, body_end, scan, top_level)
        except ReindexError:
            raise
        except Exception:  # struct.error, ValueError, UnicodeDecodeError, decompression
            return valid
        valid = body_end
    return valid


def scan_mcap(path: Path) -> McapScan:
    """Read every complete record of an MCAP file, stopping at the first damaged one."""
    scan = McapScan()
    with path.open("rb") as stream:
        size = stream.seek(0, 2)
        if size < len(MCAP_MAGIC):
            scan.lost_bytes = size
            return scan
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
            if data[: len(MCAP_MAGIC)] != MCAP_MAGIC:
                raise ReindexError(f"{path} is not an MCAP file (no MCAP magic)")
            scan.valid_bytes = _scan_records(data, len(MCAP_MAGIC), size, scan, top_level=True)
            scan.lost_bytes = size - scan.valid_bytes - (len(MCAP_MAGIC) if scan.intact else 0)
    return scan


def _rihs01(msgtype: str, msgdef: MessageDefinition) -> str:
    """The RIHS01 hash of ``msgtype`` computed from the definition a schema carries."""
    from rhothetaphi_recording.bag_reader import types_defined_in_bag

    probe = Connection(0, "", msgtype, msgdef, "", 0, ConnectionExtRosbag2("cdr", []), None)
    store = get_typestore(Stores.EMPTY)
    store.register(types_defined_in_bag([probe]))
    return store.hash_rihs01(msgtype)


def _mcap_connections(scan: McapScan, path: Path) -> dict[int, Connection]:
    connections = {}
    for channel_id, channel in sorted(scan.channels.items()):
        if channel.schema_id not in scan.schemas:
            raise ReindexError(f"{path}: channel {channel.topic} has no schema record")
        msgtype, encoding, text = scan.schemas[channel.schema_id]
        msgdef = MessageDefinition(Format.MSG if encoding == "ros2msg" else Format.IDL, text)
        digest = channel.metadata.get("topic_type_hash") or _rihs01(msgtype, msgdef)
        connections[channel_id] = Connection(
            id=channel_id,
            topic=channel.topic,
            msgtype=msgtype,
            msgdef=msgdef,
            digest=digest,
            msgcount=0,
            ext=ConnectionExtRosbag2(
                channel.encoding, parse_qos(channel.metadata.get("offered_qos_profiles", ""))
            ),
            owner=None,
        )
    return connections


def _rewrite_mcap(path: Path, scan: McapScan, connections: dict[int, Connection]) -> Path:
    """Write the recovered records as a closed MCAP file in place of ``path``; keep the
    original as ``<name>.damaged``.  Returns where the original went."""
    work = path.parent / ".reindex"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    writer = RecordingWriter(work / path.stem, StoragePlugin.MCAP)
    writer.open()
    added = {}
    for channel_id, c in connections.items():
        added[channel_id] = writer.add_connection(
            c.topic,
            c.msgtype,
            msgdef=c.msgdef.data,
            rihs01=c.digest,
            serialization_format=c.ext.serialization_format,
            offered_qos_profiles=c.ext.offered_qos_profiles,
        )
    for channel_id, timestamp, data in scan.messages:
        if channel_id in added:
            writer.write(added[channel_id], timestamp, data)
    writer.close()
    kept = path.with_name(path.name + ".damaged")
    number = 1
    while kept.exists():
        number += 1
        kept = path.with_name(f"{path.name}.damaged-{number}")
    path.rename(kept)
    (work / path.stem / path.name).rename(path)
    shutil.rmtree(work)
    return kept


def _reindex_mcap(path: Path, report: list[str]):
    scan = scan_mcap(path)
    connections = _mcap_connections(scan, path)
    if not scan.intact:
        kept = _rewrite_mcap(path, scan, connections)
        report.append(
            f"{path.name}: no footer; recovered {len(scan.messages)} messages from its "
            f"complete records, {scan.lost_bytes} bytes after them lost; original kept as "
            f"{kept.name}"
        )
    counts = dict.fromkeys(connections, 0)
    first, last = 2**63 - 1, 0
    for channel_id, timestamp, _ in scan.messages:
        if channel_id in counts:
            counts[channel_id] += 1
            first, last = min(first, timestamp), max(last, timestamp)
    total = sum(counts.values())
    return (path.name, total, first, last), [(c, counts[i]) for i, c in connections.items()]


# -- sqlite3 -----------------------------------------------------------------------------------


def _reindex_sqlite3(path: Path, report: list[str]):
    journal = path.with_name(path.name + "-journal")
    interrupted = journal.exists()
    try:
        connection = sqlite3.connect(path, timeout=0.0, isolation_level=None)
        try:
            # The exclusive lock makes SQLite roll back a hot journal first, and fails while
            # a writer still holds the database (a bag being recorded is not reindexed).
            connection.execute("BEGIN EXCLUSIVE")
            columns = {row[1] for row in connection.execute("PRAGMA table_info(topics)")}
            qos = "offered_qos_profiles" if "offered_qos_profiles" in columns else "''"
            digest = "type_description_hash" if "type_description_hash" in columns else "''"
            topics = connection.execute(
                f"SELECT id, name, type, serialization_format, {qos}, {digest} "
                "FROM topics ORDER BY id"
            ).fetchall()
            stats = {
                row[0]: row[1:]
                for row in connection.execute(
                    "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) "
                    "FROM messages GROUP BY topic_id"
                )
            }
            # A journal left now holds nothing to roll back (SQLite would have): drop it.
            journal.unlink(missing_ok=True)
            connection.execute("COMMIT")
        finally:
            connection.close()
    except sqlite3.OperationalError as err:
        if "locked" in str(err):
            raise ReindexError(f"{path} is still open in another process: {err}") from err
        raise ReindexError(f"{path} is not a readable sqlite3 bag: {err}") from err
    except sqlite3.DatabaseError as err:
        raise ReindexError(f"{path} is not a readable sqlite3 bag: {err}") from err
    if interrupted:
        report.append(f"{path.name}: discarded the transaction the writer left open (uncommitted)")
    connections = []
    for topic_id, name, msgtype, serialization, offered, type_hash in topics:
        connection = Connection(
            id=topic_id,
            topic=name,
            msgtype=msgtype,
            msgdef=MessageDefinition(Format.NONE, ""),
            digest=type_hash or "",
            msgcount=0,
            ext=ConnectionExtRosbag2(serialization, parse_qos(offered) if offered else []),
            owner=None,
        )
        connections.append((connection, stats.get(topic_id, (0,))[0]))
    total = sum(s[0] for s in stats.values())
    first = min((s[1] for s in stats.values()), default=0)
    last = max((s[2] for s in stats.values()), default=0)
    return (path.name, total, first, last), connections


def reindex(bag: Path | str) -> list[str]:
    """Rebuild ``bag``'s metadata.yaml (and, for MCAP, a readable file); return a report."""
    bag = Path(bag)
    if not bag.is_dir():
        raise ReindexError(f"bag {bag} is not a directory")
    storage, paths = storage_files(bag)
    report: list[str] = []
    files, topics = [], []
    for path in paths:
        entry, file_topics = (_reindex_mcap if storage == "mcap" else _reindex_sqlite3)(
            path, report
        )
        files.append(entry)
        for connection, count in file_topics:
            key = (connection.topic, connection.msgtype)
            known = next(
                (i for i, (c, _) in enumerate(topics) if (c.topic, c.msgtype) == key), None
            )
            if known is None:
                topics.append((connection, count))
            else:
                topics[known] = (topics[known][0], topics[known][1] + count)
    write_metadata(bag, bagfile_information(storage, files, topics))
    total = sum(f[1] for f in files)
    report.append(
        f"reindexed {bag} ({storage}): {total} messages on {len(topics)} topics in "
        f"{len(files)} file(s); metadata.yaml rebuilt"
    )
    return report
