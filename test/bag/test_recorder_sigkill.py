"""The recorder survives its own death: SIGKILL mid-run, then `recorder --reindex BAG`, and the
bag reads with rosbags and `plot`, holding everything but (at most) the last second."""

import signal
import time

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

import yaml  # noqa: E402
from procutil import python_process  # noqa: E402
from rhothetaphi_recording.plot import main as plot_main  # noqa: E402
from test_recorder import (  # noqa: E402
    HERE,
    RATE,
    TOPICS,
    read_with_bag_definitions_only,
    stamps,
    start_recorder,
)

#: What SIGKILL may cost at most: the messages received in the last second.
LOSS_WINDOW_NS = 1_000_000_000


def start_publisher_with_progress(count: int):
    return python_process(
        [str(HERE / "publisher.py"), "--count", str(count), "--rate", str(RATE), "--progress"],
        name="publisher",
    )


def progress(publisher) -> list[tuple[int, int]]:
    """(messages published per topic, wall time ns) from the publisher's progress lines."""
    return [
        (int(parts[1]), int(parts[2]))
        for parts in (line.split() for line in publisher.lines)
        if len(parts) == 3 and parts[0] == "progress"
    ]


def recorder_cli(*args: str):
    process = start_recorder_cli(*args)
    process.proc.wait(timeout=60)
    process.stop()
    return process


def start_recorder_cli(*args: str):
    return python_process(["-m", "rhothetaphi_recording.recorder", *args], name="recorder-cli")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_sigkilled_recorder_loses_at_most_the_last_second(tmp_path, storage, capsys):
    bag = tmp_path / "bag"
    recorder = start_recorder(bag, *TOPICS, "--storage", storage)
    publisher = start_publisher_with_progress(count=20000)  # 40 s: longer than the test
    try:
        publisher.wait_for_line(lambda line: line.startswith("progress "), timeout=60)
        time.sleep(3.5)
        killed_at = time.time_ns()
        recorder.proc.send_signal(signal.SIGKILL)
        assert recorder.proc.wait(timeout=10) == -signal.SIGKILL
    finally:
        publisher.stop(signal.SIGTERM)
        recorder.stop(signal.SIGKILL)
    # What the publisher had sent one second before the kill: the bag must hold all of it.
    must_have = max(n for n, t in progress(publisher) if t <= killed_at - LOSS_WINDOW_NS)
    at_kill = max(n for n, t in progress(publisher) if t <= killed_at)
    assert must_have > 2 * RATE

    # Before the repair: plot refuses with the command to run, not a traceback.
    if storage == "mcap":
        assert plot_main([str(bag), "-o", str(tmp_path / "refused.png")]) == 1
        assert f"run `recorder --reindex {bag}`" in capsys.readouterr().err

    reindex = recorder_cli("--reindex", str(bag))
    assert reindex.proc.returncode == 0, reindex.output()
    assert any(line.startswith("reindexed ") for line in reindex.lines), reindex.output()

    messages = read_with_bag_definitions_only(bag)
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == storage
    counts = {
        e["topic_metadata"]["name"]: e["message_count"]
        for e in metadata["topics_with_message_count"]
    }
    for topic in TOPICS:
        got = stamps(messages[topic])
        # From the first message on, contiguous: nothing missing inside the recording.
        assert got == [round(i / RATE * 1e9) for i in range(len(got))]
        assert len(got) >= must_have, (topic, len(got), must_have)
        assert counts[topic] == len(got)
        print(
            f"{storage} {topic}: {at_kill} published by the kill, {must_have} one second "
            f"before it; the reindexed bag holds {len(got)} (lost {at_kill - len(got)})"
        )
    print("\n".join(reindex.lines))
    assert plot_main([str(bag), "-o", str(tmp_path / "transient.png")]) == 0
    assert (tmp_path / "transient.png").stat().st_size > 50_000
