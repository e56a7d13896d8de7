"""The demo end to end, in short form: processes, live re-targeting, bag, summary, plot."""

import json
import signal

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from procutil import python_process  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

PUBLISH_RATE = 500.0  # config/simulator.yaml
TOPICS = {
    "/joint_states",
    "/controller/state",
    "/effort_controller/commands",
    "/clock",
    "/simulator/status",
}


def run_demo(tmp_path, *args, timeout=240.0):
    process = python_process(
        ["-m", "rhothetaphi_bringup.demo", "--out", str(tmp_path), *args], name="demo"
    )
    try:
        process.proc.wait(timeout=timeout)
    finally:
        process.stop()
    runs = sorted(p for p in tmp_path.iterdir() if p.is_dir())
    assert len(runs) == 1, process.output()
    return process, runs[0]


def bag_counts(bag):
    with AnyReader([bag]) as reader:  # the bag's own definitions, no default typestore
        counts = {c.topic: 0 for c in reader.connections}
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] += 1
    return counts


def test_lockstep_demo_writes_bag_summary_and_plot(tmp_path):
    process, run = run_demo(tmp_path, "--lockstep", "--duration", "3", "--retarget-time", "1.5")
    assert process.proc.returncode == 0, process.output()

    counts = bag_counts(run / "bag")
    assert set(counts) == TOPICS
    states = round(3.0 * PUBLISH_RATE) + 1  # t = 0 .. 3 s: the simulator stops at 3 s
    assert counts["/joint_states"] >= states  # a state published again counts twice here
    assert counts["/controller/state"] == states
    assert counts["/effort_controller/commands"] >= states

    summary = json.loads((run / "summary.json").read_text())
    assert summary["mode"] == "lockstep"
    assert summary["time_source"] == "header"
    assert summary["recorded_states"]["/joint_states"] == states
    assert summary["published_states"] == summary["recorded_states"]
    # two goal segments: Y^f = 0.5 from t = 0, Y^f = 0.6 from the re-targeting time
    assert [s["y_goal"] for s in summary["segments"]] == [[0.5], [0.6]]
    assert summary["segments"][1]["start_time"] == pytest.approx(1.5, abs=1.5 / PUBLISH_RATE)
    final = summary["final"]
    assert final["y_goal"] == [0.6]
    assert final["z_goal"] == pytest.approx([0.7853981633974483, 0.634])
    # after 1.5 s towards the new goal the end point has moved most of the way
    assert abs(final["y_error"][0]) < 0.05
    assert all(0.0 < peak < 60.0 for peak in summary["peak_effort"].values())

    png = (run / "transient.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 50_000
    assert "t =" in process.output() and "settling" in process.output()


def test_realtime_demo_runs_and_retargets(tmp_path):
    process, run = run_demo(tmp_path, "--duration", "2", "--retarget-time", "1")
    assert process.proc.returncode == 0, process.output()
    summary = json.loads((run / "summary.json").read_text())
    assert summary["mode"] == "realtime"
    assert summary["final"]["y_goal"] == [0.6]
    assert summary["duration"] == pytest.approx(2.0, abs=0.05)
    assert summary["recorded_states"]["/joint_states"] >= 0.9 * 2.0 * PUBLISH_RATE
    assert summary["published_states"] == summary["recorded_states"]  # nothing lost
    assert summary["loop"]["scheduling"]["simulator"].startswith("SCHED_FIFO priority 50")
    assert "ticks missed" in process.output()


def test_sigterm_mid_run_leaves_a_readable_bag(tmp_path):
    process = python_process(
        ["-m", "rhothetaphi_bringup.demo", "--out", str(tmp_path), "--duration", "30"], name="demo"
    )
    try:
        process.wait_for_line(lambda line: line.startswith("t =   1."), timeout=90)
        process.stop(signal.SIGTERM, timeout=60)
    finally:
        process.stop()
    assert process.proc.returncode == 130, process.output()
    (run,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    counts = bag_counts(run / "bag")
    assert counts["/joint_states"] > 0.5 * PUBLISH_RATE
    assert counts["/controller/state"] > 0.5 * PUBLISH_RATE


def test_bad_arguments_fail_before_anything_starts(tmp_path):
    process = python_process(
        [
            "-m",
            "rhothetaphi_bringup.demo",
            "--out",
            str(tmp_path),
            "--duration",
            "5",
            "--retarget-time",
            "7",
        ],
        name="demo",
    )
    process.proc.wait(timeout=60)
    process.stop()
    assert process.proc.returncode == 2
    assert "--retarget-time 7.0 s is not before the end of the run" in process.output()
    assert not any(tmp_path.iterdir())
