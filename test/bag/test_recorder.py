"""The recorder as a separate process: no loss at 500 Hz, clean close on SIGINT/SIGTERM, a
bag that reads with nothing but its own definitions (rosbags, no ROS, no rhothetaphi_msgs)."""

import os
import re
import signal
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

import yaml  # noqa: E402
from procutil import python_process  # noqa: E402
from rhothetaphi_recording.bag_reindex import scan_mcap  # noqa: E402
from rhothetaphi_recording.plot import main as plot_main  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

HERE = Path(__file__).resolve().parent
SOURCES = ":".join(
    str(HERE.parents[1] / "src" / p)
    for p in ("rhothetaphi_recording", "rhothetaphi_ros", "rhothetaphi_model")
)
TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/controller/state": "rhothetaphi_msgs/msg/ControllerState",
}
RATE = 500.0


def start_recorder(bag: Path, *args: str):
    env = {"PYTHONPATH": SOURCES + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return python_process(
        ["-m", "rhothetaphi_recording.recorder", *args, "-o", str(bag)], env=env, name="recorder"
    )


def start_publisher(count: int):
    return python_process(
        [str(HERE / "publisher.py"), "--count", str(count), "--rate", str(RATE)], name="publisher"
    )


def printed_counts(process, verb: str) -> dict[str, int]:
    pattern = re.compile(rf"^{verb} (\d+) (?:messages on )?(/\S+)$")
    return {m[2]: int(m[1]) for m in map(pattern.match, process.lines) if m}


def read_with_bag_definitions_only(bag: Path):
    """Every message, deserialised by a typestore built from the bag's definitions alone."""
    messages: dict[str, list] = {}
    with AnyReader([bag]) as reader:  # no default typestore: the bag must define its types
        assert {c.topic: c.msgtype for c in reader.connections if c.topic in TOPICS} == TOPICS
        for connection in reader.connections:
            assert (
                "MSG: std_msgs/Header" in connection.msgdef.data or connection.topic not in TOPICS
            )
        for connection, _, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(
                reader.deserialize(raw, connection.msgtype)
            )
    return messages


def stamps(messages) -> list[int]:
    return [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in messages]


def test_full_run_loses_nothing_and_closes_on_sigterm(tmp_path):
    bag = tmp_path / "bag"
    recorder = start_recorder(bag, *TOPICS)
    publisher = start_publisher(count=1500)  # 3 s at 500 Hz on each topic
    try:
        publisher.wait_for_line(
            lambda line: line.startswith("published 1500 /controller"), timeout=60
        )
        assert publisher.proc.wait(timeout=20) == 0
    finally:
        publisher.stop()
        assert recorder.stop(signal.SIGTERM, timeout=20) == 0, recorder.output()
    published = printed_counts(publisher, "published")
    assert published == dict.fromkeys(TOPICS, 1500)
    assert printed_counts(recorder, "recorded") == published

    messages = read_with_bag_definitions_only(bag)
    assert {t: len(m) for t, m in messages.items()} == published
    # Nothing lost, nothing reordered: stamps are exactly i / rate, i = 0 .. N-1.
    expected = [round(i / RATE * 1e9) for i in range(1500)]
    assert stamps(messages["/joint_states"]) == expected
    assert stamps(messages["/controller/state"]) == expected
    last = messages["/controller/state"][-1]
    assert list(last.joint_names) == ["alpha1", "alpha2", "x3"] and list(last.z_goal)[1] == 0.634

    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"
    # As rosbag2 Jazzy writes it: the sourced distro, and each MCAP channel's type hash.
    assert metadata["ros_distro"] == (os.environ.get("ROS_DISTRO") or "jazzy")
    hashes = {
        e["topic_metadata"]["name"]: e["topic_metadata"]["type_description_hash"]
        for e in metadata["topics_with_message_count"]
    }
    channels = scan_mcap(bag / "bag.mcap").channels.values()
    assert {c.topic: c.metadata["topic_type_hash"] for c in channels} == hashes
    for entry in metadata["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        if topic["name"] in TOPICS:
            assert entry["message_count"] == 1500
            (offered,) = topic["offered_qos_profiles"]
            assert offered["reliability"] == "reliable" and offered["durability"] == "volatile"
            assert topic["type_description_hash"].startswith("RIHS01_")


@pytest.mark.parametrize(
    "stop_signal, storage", [(signal.SIGINT, "sqlite3"), (signal.SIGTERM, "mcap")]
)
def test_bag_cut_mid_run_is_complete_and_plots(tmp_path, stop_signal, storage):
    bag = tmp_path / "bag"
    recorder = start_recorder(bag, "--all", "--storage", storage)
    publisher = start_publisher(count=20000)  # 40 s: far longer than the test runs
    try:
        # --all discovers both topics, though they appear after the recorder started.
        recorder.wait_for_line(
            lambda _: all(
                any(f"recording {t} " in line for line in recorder.lines) for t in TOPICS
            ),
            timeout=30,
        )
        time.sleep(2.0)
        assert recorder.stop(stop_signal, timeout=20) == 0, recorder.output()
    finally:
        publisher.stop(signal.SIGTERM)
        recorder.stop(signal.SIGTERM, timeout=20)  # no-op when already stopped above
    recorded = printed_counts(recorder, "recorded")
    messages = read_with_bag_definitions_only(bag)
    for topic in TOPICS:
        assert 0 < recorded[topic] < 20000
        assert len(messages[topic]) == recorded[topic]
        # A contiguous run of the publisher's sequence: no gap inside the recording.
        got = stamps(messages[topic])
        first = round(got[0] * RATE / 1e9)
        assert got == [round(i / RATE * 1e9) for i in range(first, first + len(got))]
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == storage
    assert plot_main([str(bag), "-o", str(tmp_path / "transient.png")]) == 0
    assert (tmp_path / "transient.png").stat().st_size > 50_000
