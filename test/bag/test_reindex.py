"""The recorder's writer and `recorder --reindex`, without ROS: a bag copied while its writer is
still open is exactly what a SIGKILL leaves on disk."""

import shutil
import sqlite3

import pytest
import yaml
from rhothetaphi_recording.bag_reader import BagError, read_topics
from rhothetaphi_recording.bag_reindex import ReindexError, bag_damage, reindex, scan_mcap
from rhothetaphi_recording.bag_types import builtin_typestore
from rhothetaphi_recording.bag_writer import RecordingWriter
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin

TYPE = "std_msgs/msg/String"
STORE = builtin_typestore()
INFINITE = QosTime(9223372036, 854775807)
RELIABLE = Qos(
    QosHistory.UNKNOWN,
    0,
    QosReliability.RELIABLE,
    QosDurability.VOLATILE,
    INFINITE,
    INFINITE,
    QosLiveliness.AUTOMATIC,
    INFINITE,
    False,
)
STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


def payload(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types[TYPE](data=f"message {i:05d} " * 20), TYPE))


def open_writer(bag, storage):
    writer = RecordingWriter(bag, STORAGES[storage])
    writer.open()
    msgdef, _ = STORE.generate_msgdef(TYPE, ros_version=2)
    connections = [
        writer.add_connection(
            topic,
            TYPE,
            msgdef=msgdef,
            rihs01=STORE.hash_rihs01(TYPE),
            offered_qos_profiles=[RELIABLE],
        )
        for topic in ("/a", "/b")
    ]
    return writer, connections


def write(writer, connections, start: int, count: int) -> None:
    for i in range(start, start + count):
        writer.write(connections[i % 2], 1_000_000_000 + i * 1_000_000, payload(i))


def killed_copy(tmp_path, storage, checkpointed: int, after: int):
    """A bag as SIGKILL leaves it: `checkpointed` messages before the last checkpoint and
    `after` more written since.  Returns (the copy, the writer's own closed bag)."""
    bag = tmp_path / "bag"
    writer, connections = open_writer(bag, storage)
    for batch in range(0, checkpointed, 100):
        write(writer, connections, batch, min(100, checkpointed - batch))
        writer.checkpoint()
    write(writer, connections, checkpointed, after)
    copy = tmp_path / "killed" / "bag"
    shutil.copytree(bag, copy)
    writer.close()
    return copy, bag


def messages_read(bag) -> list[tuple[str, int, str]]:
    with AnyReader([bag], default_typestore=STORE) as reader:
        return [
            (c.topic, t, reader.deserialize(raw, c.msgtype).data) for c, t, raw in reader.messages()
        ]


def metadata(bag) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_reindex_recovers_every_checkpointed_message(tmp_path, storage):
    killed, closed = killed_copy(tmp_path, storage, checkpointed=300, after=57)
    assert bag_damage(killed) is not None
    report = reindex(killed)
    assert report[-1].startswith(f"reindexed {killed} ({storage}): 300 messages on 2 topics")
    recovered = messages_read(killed)
    assert recovered == messages_read(closed)[:300]
    info = metadata(killed)
    assert info["message_count"] == 300
    assert {
        e["topic_metadata"]["name"]: e["message_count"] for e in info["topics_with_message_count"]
    } == {"/a": 150, "/b": 150}
    assert bag_damage(killed) is None
    if storage == "mcap":
        assert (killed / "bag.mcap.damaged").exists()
        assert "recovered 300 messages" in report[0]


def test_sqlite3_bag_reads_without_reindex_after_a_kill(tmp_path):
    """Commits every checkpoint, no dirty page between them, metadata.yaml rewritten: the bag
    a killed recorder leaves reads as it is, up to the last checkpoint."""
    killed, closed = killed_copy(tmp_path, "sqlite3", checkpointed=200, after=31)
    assert messages_read(killed) == messages_read(closed)[:200]
    assert metadata(killed)["message_count"] == 200


def test_mcap_cut_inside_a_chunk_keeps_the_complete_chunks(tmp_path):
    killed, closed = killed_copy(tmp_path, "mcap", checkpointed=300, after=0)
    mcap = killed / "bag.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-2000])  # the last chunk (100 messages) is cut
    report = reindex(killed)
    assert "recovered 200 messages" in report[0] and "bytes after them lost" in report[0]
    assert messages_read(killed) == messages_read(closed)[:200]


def test_reindex_of_an_intact_bag_rebuilds_the_same_metadata(tmp_path):
    for storage in STORAGES:
        _, closed = killed_copy(tmp_path / storage, storage, checkpointed=200, after=10)
        written = (closed / "metadata.yaml").read_text()
        files = sorted(p.name for p in closed.iterdir())
        reindex(closed)
        assert (closed / "metadata.yaml").read_text() == written
        assert sorted(p.name for p in closed.iterdir()) == files  # nothing rewritten


def test_reindex_twice_is_harmless(tmp_path):
    killed, _ = killed_copy(tmp_path, "mcap", checkpointed=100, after=5)
    reindex(killed)
    first = (killed / "metadata.yaml").read_text()
    reindex(killed)
    assert (killed / "metadata.yaml").read_text() == first
    assert sorted(p.name for p in killed.iterdir()) == [
        "bag.mcap",
        "bag.mcap.damaged",
        "metadata.yaml",
    ]


def test_a_bag_without_metadata_names_the_repair_and_reindex_rebuilds_it(tmp_path):
    killed, _ = killed_copy(tmp_path, "sqlite3", checkpointed=100, after=0)
    (killed / "metadata.yaml").unlink()
    with pytest.raises(BagError, match=r"no metadata.yaml.*run `recorder --reindex "):
        list(read_topics(killed, ["/a"]))
    reindex(killed)
    assert len(list(read_topics(killed, ["/a"]))) == 50


def test_reindex_refuses_what_is_not_a_bag(tmp_path):
    with pytest.raises(ReindexError, match="is not a directory"):
        reindex(tmp_path / "missing")
    with pytest.raises(ReindexError, match=r"no \.mcap or \.db3 file"):
        reindex(tmp_path)
    (tmp_path / "x.mcap").write_bytes(b"not an mcap file")
    with pytest.raises(ReindexError, match="not an MCAP file"):
        reindex(tmp_path)


# -- what rosbag2 writes and rosbags did not (issue 11) ----------------------------------------


def test_mcap_channels_carry_topic_type_hash_beside_the_qos(tmp_path):
    _, closed = killed_copy(tmp_path, "mcap", checkpointed=10, after=0)
    scan = scan_mcap(closed / "bag.mcap")
    assert scan.intact
    for channel in scan.channels.values():
        assert list(channel.metadata) == ["offered_qos_profiles", "topic_type_hash"]
        assert channel.metadata["topic_type_hash"] == STORE.hash_rihs01(TYPE)
    with AnyReader([closed]) as reader:  # rosbags still parses the QoS entry
        assert all(c.ext.offered_qos_profiles == [RELIABLE] for c in reader.connections)


@pytest.mark.parametrize("distro, expected", [("kilted", "kilted"), ("", "jazzy")])
def test_ros_distro_is_the_sourced_one_everywhere(tmp_path, monkeypatch, distro, expected):
    monkeypatch.setenv("ROS_DISTRO", distro)
    for storage in STORAGES:
        _, closed = killed_copy(tmp_path / storage, storage, checkpointed=10, after=0)
        assert metadata(closed)["ros_distro"] == expected
        if storage == "sqlite3":
            with sqlite3.connect(closed / "bag.db3") as db:
                assert db.execute("SELECT ros_distro FROM schema").fetchone() == (expected,)
                (embedded,) = db.execute("SELECT metadata FROM metadata").fetchone()
        else:
            data = (closed / "bag.mcap").read_bytes()
            embedded = data[data.index(b"serialized_metadata") :].decode(errors="replace")
        assert f"ros_distro: {expected}\n" in embedded and "rosbags" not in embedded
