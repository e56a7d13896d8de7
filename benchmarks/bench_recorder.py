"""Recorder cost: rosbags Writer.write per message (MCAP, sqlite3) against a plain file write.

    python benchmarks/bench_recorder.py [--messages N] [--quick]

The messages are real CDR of the demo's topics (JointState of 3 joints, ControllerState of
1 goal and 2 secondary variables), serialised once; the loop then writes them the way the
recorder's callback does (one Writer.write per message, receive time from time.time_ns).
The reference, measured in the same run, is the floor any recorder pays: appending the same
bytes to a buffered file.  The budget line is the demo's rate: 3 topics at 500 Hz plus the
clock at 1 kHz = 2.5 kHz, i.e. 400 us per message for 100 % of one core.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [
    str(REPO / "src" / "rhothetaphi_recording"),
    str(REPO / "src" / "rhothetaphi_ros"),
    str(REPO / "test" / "bag"),
]

from bag_synthetic import STATE_TYPE, typestore_with_controller_state  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402

DEMO_RATE = 3 * 500 + 1000  # messages per second the demo's recorder receives


def demo_messages():
    store = typestore_with_controller_state()
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    header = Header(stamp=Time(sec=12, nanosec=345), frame_id="")
    names = ["alpha1", "alpha2", "x3"]
    joint = store.types["sensor_msgs/msg/JointState"](
        header=header, name=names, position=np.ones(3), velocity=np.ones(3), effort=np.ones(3)
    )
    state = store.types[STATE_TYPE](
        header=header,
        joint_names=names,
        y=np.ones(1),
        y_goal=np.ones(1),
        z=np.ones(2),
        z_goal=np.ones(2),
        potential=1.0,
        kinetic_energy=1.0,
        effort=np.ones(3),
        effort_potential=np.ones(3),
        effort_damping=np.ones(3),
        effort_gravity=np.ones(3),
        converged=False,
    )
    return store, [
        ("/joint_states", "sensor_msgs/msg/JointState", joint),
        ("/controller/state", STATE_TYPE, state),
    ]


def time_writer(storage: StoragePlugin, count: int, folder: Path) -> float:
    store, topics = demo_messages()
    with Writer(folder / storage.name.lower(), version=9, storage_plugin=storage) as writer:
        items = [
            (
                writer.add_connection(topic, msgtype, typestore=store),
                store.serialize_cdr(msg, msgtype),
            )
            for topic, msgtype, msg in topics
        ]
        write, now = writer.write, time.time_ns
        start = time.perf_counter()
        for i in range(count):
            connection, data = items[i % 2]
            write(connection, now(), data)
        elapsed = time.perf_counter() - start
    return elapsed / count * 1e6


def time_plain_file(count: int, folder: Path) -> float:
    store, topics = demo_messages()
    blobs = [bytes(store.serialize_cdr(msg, msgtype)) for _, msgtype, msg in topics]
    with open(folder / "plain.bin", "wb") as out:
        write, now = out.write, time.time_ns
        start = time.perf_counter()
        for i in range(count):
            now()
            write(blobs[i % 2])
        elapsed = time.perf_counter() - start
    return elapsed / count * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--messages", type=int, default=200_000)
    parser.add_argument("--quick", action="store_true", help="20 000 messages")
    args = parser.parse_args()
    count = 20_000 if args.quick else args.messages
    budget = 1e6 / DEMO_RATE
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rows = [
            ("plain file write (reference)", time_plain_file(count, folder)),
            ("rosbags Writer, MCAP", time_writer(StoragePlugin.MCAP, count, folder)),
            ("rosbags Writer, sqlite3", time_writer(StoragePlugin.SQLITE3, count, folder)),
        ]
    print(f"Recorder write cost, {count} messages (JointState / ControllerState alternating)\n")
    print("| writer | us per message | CPU share at the demo rate (2.5 kHz) |")
    print("| --- | ---: | ---: |")
    for name, us in rows:
        print(f"| {name} | {us:.2f} | {us / budget:.1%} |")
    print(f"\nBudget: {budget:.0f} us per message = one full core at {DEMO_RATE} msg/s.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
