"""The recorder's bag writer: rosbags' Writer made durable and closer to what rosbag2 writes.

``RecordingWriter`` is a ``rosbags.rosbag2.Writer`` (rosbags pinned 0.11.9: this module uses
its storage classes, so check it when the pin moves) with three additions:

- :meth:`RecordingWriter.checkpoint` puts everything written so far on disk in a form that
  survives the death of the process: MCAP closes the pending chunk (complete chunks are
  what ``recorder --reindex`` recovers) and flushes the file; sqlite3 commits.  Then
  metadata.yaml is rewritten with the counts of what is on disk, so the bag directory
  always has one.  The recorder calls it every :data:`CHECKPOINT_PERIOD` seconds.
- MCAP channels carry ``topic_type_hash`` (the RIHS01 hash) beside
  ``offered_qos_profiles`` in their metadata, as rosbag2 Jazzy writes them.
- ``ros_distro`` is the sourced distribution ($ROS_DISTRO, else ``jazzy``) instead of
  ``rosbags``: in metadata.yaml, in the metadata embedded in the MCAP file and in the
  sqlite3 ``schema`` and ``metadata`` tables.

:func:`bagfile_information` is the metadata.yaml content, shared with the reindexer.
"""

from __future__ import annotations

import os
import re
from io import BytesIO
from pathlib import Path

import yaml
from rosbags.interfaces import Connection, ConnectionExtRosbag2
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.rosbag2.storage_mcap import Channel, McapWriter, write_channel, write_string
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

#: Seconds between two checkpoints: what a SIGKILL may cost, at most (plus one loop pass).
CHECKPOINT_PERIOD = 0.5
#: The metadata.yaml version written (rosbag2 Jazzy).
BAG_VERSION = 9

_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
_ROSBAGS_DISTRO = re.compile(r"^ros_distro: rosbags$", re.MULTILINE)


def ros_distro() -> str:
    """The ROS distribution written into bags: $ROS_DISTRO, else ``jazzy`` (the wheels')."""
    return os.environ.get("ROS_DISTRO") or "jazzy"


def bagfile_information(
    storage_identifier: str,
    files: list[tuple[str, int, int, int]],
    topics: list[tuple[Connection, int]],
) -> dict:
    """metadata.yaml (version 9) as rosbag2 writes it.

    ``files``: (file name, message count, first timestamp, last timestamp) of each storage
    file; ``topics``: each connection with its message count.
    """
    counted = [f for f in files if f[1] > 0]
    start = min((f[2] for f in counted), default=0)
    end = max((f[3] for f in counted), default=0)
    return {
        "rosbag2_bagfile_information": {
            "version": BAG_VERSION,
            "storage_identifier": storage_identifier,
            "relative_file_paths": [name for name, *_ in files],
            "duration": {"nanoseconds": max(0, end - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f[1] for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": c.topic,
                        "type": c.msgtype,
                        "serialization_format": c.ext.serialization_format,
                        "offered_qos_profiles": dump_qos_v9(list(c.ext.offered_qos_profiles)),
                        "type_description_hash": c.digest,
                    },
                    "message_count": count,
                }
                for c, count in topics
                if isinstance(c.ext, ConnectionExtRosbag2)
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": name,
                    "starting_time": {"nanoseconds_since_epoch": first if count else 0},
                    "duration": {"nanoseconds": max(0, last - first) if count else 0},
                    "message_count": count,
                }
                for name, count, first, last in files
            ],
            "custom_data": None,
            "ros_distro": ros_distro(),
        }
    }


def write_metadata(bag: Path, information: dict) -> None:
    """Write ``bag/metadata.yaml`` atomically (a reader never sees half a file)."""
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(
        yaml.dump(information, Dumper=_DUMPER, sort_keys=False, default_flow_style=False),
        encoding="utf-8",
    )
    tmp.replace(bag / "metadata.yaml")


def _with_distro(metadata: str) -> str:
    return _ROSBAGS_DISTRO.sub(f"ros_distro: {ros_distro()}", metadata)


class _McapStorage(McapWriter):
    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        # As McapWriter.add_connection, with rosbag2 Jazzy's second metadata entry.
        metadata = BytesIO()
        for key, value in (
            ("offered_qos_profiles", offered_qos_profiles),
            ("topic_type_hash", connection.digest),
        ):
            write_string(metadata, key)
            write_string(metadata, value)
        self.channels.append(
            Channel(
                connection.id,
                connection.msgtype,
                connection.topic,
                connection.ext.serialization_format,
                metadata.getvalue(),
            )
        )
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    def checkpoint(self) -> None:
        if self.chunk.msgs:
            self.close_chunk()
        self.bio.flush()

    def close(self, version: int, metadata: str) -> None:
        super().close(version, _with_distro(metadata))


class _Sqlite3Storage(Sqlite3Writer):
    def __init__(self, path: Path, compression) -> None:
        super().__init__(path, compression)
        # Between commits no dirty page reaches the file, so a killed recorder leaves the
        # database exactly as at its last commit (readable even with rosbags' immutable=1).
        self.conn.execute("PRAGMA cache_spill = OFF")
        self.conn.execute("UPDATE schema SET ros_distro = ?", (ros_distro(),))
        self.conn.commit()

    def checkpoint(self) -> None:
        self.conn.commit()

    def close(self, version: int, metadata: str) -> None:
        super().close(version, _with_distro(metadata))


class RecordingWriter(Writer):
    """rosbags' Writer with checkpoints, MCAP ``topic_type_hash`` and the real ``ros_distro``."""

    STORAGE_PLUGINS = {StoragePlugin.SQLITE3: _Sqlite3Storage, StoragePlugin.MCAP: _McapStorage}

    def __init__(self, path: Path | str, storage_plugin: StoragePlugin) -> None:
        super().__init__(path, version=BAG_VERSION, storage_plugin=storage_plugin)
        self._file_name = ""

    def open(self) -> None:
        super().open()
        self._file_name = self.storage.path.name
        self.checkpoint()

    def _information(self) -> dict:
        count = sum(self.counts.values())
        files = [(self._file_name, count, self.min_timestamp, self.max_timestamp)]
        topics = [(c, self.counts[c.id]) for c in self.connections]
        return bagfile_information(self.storage_plugin.name.lower(), files, topics)

    def checkpoint(self) -> None:
        """Everything written so far survives a SIGKILL from now on; metadata.yaml matches."""
        self.storage.checkpoint()
        write_metadata(self.path, self._information())

    def close(self) -> None:
        information = self._information()
        super().close()
        write_metadata(self.path, information)
